#include "nightsky/capture/capture_record.hpp"
#include "nightsky/core/errno_text.hpp"

#include <cstring>

namespace nightsky {

std::string_view to_string(CaptureRecord::Dir d) noexcept {
  switch (d) {
    case CaptureRecord::Dir::tx:
      return "tx";
    case CaptureRecord::Dir::rx:
      return "rx";
    case CaptureRecord::Dir::ev:
      return "ev";
    case CaptureRecord::Dir::other:
      return "other";
  }
  return "other";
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
