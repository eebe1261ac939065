// The error type of the daemon layer (serial port, event loop, sockets, clock, PPS, systemd):
// an expected failure as a value (style.md, "Errors have three channels"), carried in the
// project's Expected (core/result.hpp). Build IoErrors with errno_text.hpp, the one place
// errno values are translated.
#pragma once

#include "nightsky/core/layer.hpp"

#include <string>

#include "nightsky/core/result.hpp"

namespace nightsky {

/// Why an operation failed. `errno_value` is the OS error (0 when the failure is not an OS
/// error, e.g. a malformed request line); `message` is a complete sentence for a person, already
/// naming the object (path, purpose) and the errno text.
struct IoError {
  int errno_value = 0;
  std::string message;
};

/// A T, or why not: `return Unexpected{os_error(errno, "bind " + path)};`.
template <class T>
using IoResult = Expected<T, IoError>;

}  // namespace nightsky
