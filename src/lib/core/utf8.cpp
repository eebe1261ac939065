#include "nightsky/core/utf8.hpp"

#include <cstddef>
#include <cstdint>

namespace nightsky {

namespace {

/// Length of the well-formed sequence at s[i], or of its maximal subpart when it is ill-formed
/// (then `ok` is false). Table 3-7 of the Unicode standard: the second byte's range depends on
/// the lead byte (that excludes overlongs, surrogates and code points above U+10FFFF).
std::size_t sequence_at(std::string_view s, std::size_t i, bool& ok) {
  const auto b0 = static_cast<std::uint8_t>(s[i]);
  ok = true;
  if (b0 < 0x80) return 1;
  std::size_t need = 0;
  std::uint8_t lo = 0x80, hi = 0xBF;
  if (b0 >= 0xC2 && b0 <= 0xDF) {
    need = 1;
  } else if (b0 >= 0xE0 && b0 <= 0xEF) {
    need = 2;
    if (b0 == 0xE0) lo = 0xA0;
    if (b0 == 0xED) hi = 0x9F;
  } else if (b0 >= 0xF0 && b0 <= 0xF4) {
    need = 3;
    if (b0 == 0xF0) lo = 0x90;
    if (b0 == 0xF4) hi = 0x8F;
  } else {
    ok = false;  // a continuation byte, C0/C1 (always overlong) or F5..FF
    return 1;
  }
  std::size_t n = 1;
  for (std::size_t k = 0; k < need; ++k, lo = 0x80, hi = 0xBF) {
    if (i + n >= s.size()) {
      ok = false;
      return n;
    }
    const auto b = static_cast<std::uint8_t>(s[i + n]);
    if (b < lo || b > hi) {
      ok = false;
      return n;
    }
    ++n;
  }
  return n;
}

}  // namespace

bool is_valid_utf8(std::string_view s) {
  bool ok = true;
  for (std::size_t i = 0; i < s.size();) {
    i += sequence_at(s, i, ok);
    if (!ok) return false;
  }
  return true;
}

std::string sanitize_utf8(std::string_view s) {
  std::string out;
  out.reserve(s.size());
  bool ok = true;
  for (std::size_t i = 0; i < s.size();) {
    const std::size_t n = sequence_at(s, i, ok);
    if (ok)
      out.append(s.substr(i, n));
    else
      out.append(kUtf8Replacement);
    i += n;
  }
  return out;
}

}  // namespace nightsky
