#include "nightsky/capture/capture_record.hpp"
#include "nightsky/core/errno_text.hpp"

#include <array>
#include <cstring>

namespace nightsky {

std::string_view to_string(CaptureRecord::Dir d) noexcept {
  // Indexed by the enumerator, in capture_record.hpp's order (`other` is the last).
  static constexpr std::array<std::string_view, 4> kNames = {"tx", "rx", "ev", "other"};
  static_assert(static_cast<std::size_t>(CaptureRecord::Dir::other) + 1 == kNames.size());
  const auto i = static_cast<std::size_t>(d);
  return i < kNames.size() ? kNames[i] : kNames.back();
}

std::string CaptureError::to_string() const {
  // The one place where a capture's errno becomes text (style.md "Errors have three channels").
  std::string s = path;
  if (line != 0) s.append(":").append(std::to_string(line));
  s += ": " + message;
  if (errno_value != 0) {
    s += ": ";
    s += errno_description(errno_value);
  }
  return s;
}

}  // namespace nightsky
