// The one place where errno values become text and IoErrors a person can act on (style.md:
// "errno translated in one place"). Every OS call of every layer reports through these helpers.
#pragma once

#include "nightsky/core/layer.hpp"

#include <cerrno>
#include <string>
#include <string_view>

#include "nightsky/core/io_error.hpp"

namespace nightsky {

/// The text of an errno value ("No such file or directory"), thread-safe (unlike strerror).
std::string errno_description(int err);

/// Symbolic name of an errno value ("ENOENT"), or "errno N" when unknown.
std::string errno_name(int err);

/// "what: No such file or directory (ENOENT)".
IoError os_error(int err, std::string_view what);

namespace errno_text_detail {
inline void append(std::string& s, std::string_view part) {
  s += part;
}
inline void append(std::string& s, long long n) {
  s += std::to_string(n);
}
}  // namespace errno_text_detail

/// os_error(errno, concatenation of `parts`), e.g. last_os_error("cannot bind ", path). The
/// parts are passed separately, not pre-joined with `+`, so that errno is read before any string
/// is built: allocating could change errno, and argument evaluation order is unspecified.
/// Parts are strings or integers.
template <class... Parts>
IoError last_os_error(const Parts&... parts) {
  const int err = errno;
  std::string what;
  (errno_text_detail::append(what, parts), ...);
  return os_error(err, what);
}

/// A failure that is not an OS error (errno_value 0): a malformed line, a bad argument.
IoError plain_error(std::string message);

/// True for the errno values that mean a tty's device is gone for good (USB adapter unplugged,
/// pty master closed): EIO, ENXIO, ENODEV. Depending on the kernel, read() on a pty slave whose
/// master closed fails with EIO or (once the slave is hung up) returns 0; SerialPort treats
/// both as a hang-up.
bool is_device_gone(int err);

/// EAGAIN / EWOULDBLOCK.
bool is_would_block(int err);

/// A serial-port open failure worded for the person at the rooftop PC: missing device (ENOENT),
/// busy (EBUSY, also used for a held lock), permission (EACCES/EPERM, with the dialout hint),
/// not a tty (ENOTTY), device gone (ENXIO/ENODEV/EIO). `path` is what the user gave,
/// `device` the resolved node (may equal path or be empty when resolution failed).
IoError serial_open_error(int err, std::string_view path, std::string_view device);

}  // namespace nightsky
