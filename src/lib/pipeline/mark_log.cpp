#include "nightsky/pipeline/mark_log.hpp"

#include <algorithm>

#include "nightsky/core/utf8.hpp"

namespace nightsky {

std::string bounded_mark_text(std::string_view text, bool* cut_out) {
  if (cut_out != nullptr) *cut_out = false;
  static constexpr std::string_view kEllipsis = "...";
  // Ill-formed bytes become U+FFFD by the one rule of core/utf8.hpp; what is left is well-formed,
  // so a lead byte gives its sequence's length.
  const std::string clean = sanitize_utf8(text);
  const std::string_view in(clean);
  std::string out;
  out.reserve(std::min(in.size(), kMaxMarkTextBytes));
  std::size_t cut = 0;  // out's length at the last character that leaves room for the ellipsis
  for (std::size_t i = 0; i < in.size();) {
    const auto c = static_cast<unsigned char>(in[i]);
    const std::size_t n = c < 0x80 ? 1 : c < 0xE0 ? 2 : c < 0xF0 ? 3 : 4;
    const std::string_view ch =
        (n == 1 && (c < 0x20 || c == 0x7F)) ? std::string_view(" ") : in.substr(i, n);
    i += n;
    if (out.size() + ch.size() > kMaxMarkTextBytes) {
      out.resize(cut);
      out += kEllipsis;
      if (cut_out != nullptr) *cut_out = true;
      return out;
    }
    out += ch;
    if (out.size() + kEllipsis.size() <= kMaxMarkTextBytes) cut = out.size();
  }
  return out;
}

void MarkLog::add(UtcNs t, std::string_view text) {
  ++total_;
  bool cut = false;
  std::string kept = bounded_mark_text(text, &cut);
  if (cut) ++truncated_;
  kept_.push_back({t, std::move(kept)});
  if (kept_.size() > kMaxMarks) {
    const UtcNs oldest = kept_.front().t;
    if (!dropped_first_) dropped_first_ = oldest;
    dropped_last_ = oldest;
    kept_.pop_front();
  }
}

}  // namespace nightsky
