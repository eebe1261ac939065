#include "nightsky/pipeline/mark_log.hpp"

#include <algorithm>

namespace nightsky {

namespace {

/// Length of the valid UTF-8 sequence at s[i], 0 if there is none (overlong forms, surrogates
/// and code points above U+10FFFF are invalid).
std::size_t utf8_sequence(std::string_view s, std::size_t i) {
  const auto b = [&](std::size_t k) { return static_cast<unsigned char>(s[k]); };
  const unsigned char c = b(i);
  if (c < 0x80) return 1;
  std::size_t n = 0;
  unsigned lo = 0x80, hi = 0xBF;  // bounds of the second byte
  if (c >= 0xC2 && c <= 0xDF) {
    n = 2;
  } else if (c >= 0xE0 && c <= 0xEF) {
    n = 3;
    if (c == 0xE0) lo = 0xA0;
    if (c == 0xED) hi = 0x9F;
  } else if (c >= 0xF0 && c <= 0xF4) {
    n = 4;
    if (c == 0xF0) lo = 0x90;
    if (c == 0xF4) hi = 0x8F;
  } else {
    return 0;
  }
  if (i + n > s.size()) return 0;
  if (b(i + 1) < lo || b(i + 1) > hi) return 0;
  for (std::size_t k = 2; k < n; ++k)
    if (b(i + k) < 0x80 || b(i + k) > 0xBF) return 0;
  return n;
}

}  // namespace

std::string bounded_mark_text(std::string_view text, bool* cut_out) {
  if (cut_out != nullptr) *cut_out = false;
  static constexpr std::string_view kReplacement = "\xEF\xBF\xBD";  // U+FFFD
  static constexpr std::string_view kEllipsis = "...";
  std::string out;
  out.reserve(std::min(text.size(), kMaxMarkTextBytes));
  std::size_t cut = 0;  // out's length at the last character that leaves room for the ellipsis
  for (std::size_t i = 0; i < text.size();) {
    const std::size_t n = utf8_sequence(text, i);
    std::string_view ch;
    if (n == 0) {
      ch = kReplacement;
      i += 1;
    } else {
      const unsigned char c = static_cast<unsigned char>(text[i]);
      ch = (n == 1 && (c < 0x20 || c == 0x7F)) ? std::string_view(" ") : text.substr(i, n);
      i += n;
    }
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
