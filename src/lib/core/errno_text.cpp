#include "nightsky/core/errno_text.hpp"

#include <cerrno>
#include <cstring>
#include <string>

namespace nightsky {

// strerrordesc_np / strerrorname_np (glibc >= 2.32) return static strings, so unlike strerror
// they are safe to call from anywhere and cannot be overwritten by a later call.
std::string errno_description(int err) {
  const char* d = ::strerrordesc_np(err);
  return d != nullptr ? std::string(d) : "unknown error " + std::to_string(err);
}

namespace {

std::string with_device(std::string_view path, std::string_view device) {
  std::string s(path);
  if (!device.empty() && device != path) {
    s += " (";
    s += device;
    s += ")";
  }
  return s;
}

}  // namespace

std::string errno_name(int err) {
  const char* n = ::strerrorname_np(err);
  return n != nullptr ? std::string(n) : "errno " + std::to_string(err);
}

IoError os_error(int err, std::string_view what) {
  std::string m(what);
  m += ": ";
  m += errno_description(err);
  m += " (";
  m += errno_name(err);
  m += ")";
  return IoError{err, std::move(m)};
}

IoError plain_error(std::string message) {
  return IoError{0, std::move(message)};
}

bool is_device_gone(int err) {
  return err == EIO || err == ENXIO || err == ENODEV;
}

bool is_would_block(int err) {
  return err == EAGAIN || err == EWOULDBLOCK;
}

IoError serial_open_error(int err, std::string_view path, std::string_view device) {
  const std::string dev = with_device(path, device);
  std::string m;
  switch (err) {
    case ENOENT:
      m = "serial device " + dev +
          " not found: is the adapter plugged in? (`nightskyd --list-ports` lists the ports "
          "present)";
      break;
    case EBUSY:
      // TIOCEXCL of whoever holds it (nightskyd and nightsky-probe set it) refused our open(2).
      m = "serial device " + dev +
          " is busy: another program holds it exclusively (TIOCEXCL: a second nightskyd or "
          "nightsky-probe on the same port, a terminal program, ModemManager?); `fuser -v " +
          std::string(device.empty() ? path : device) + "` shows who";
      break;
    case EWOULDBLOCK:
      // Our flock(): another nightsky program (even one running as root) holds the port.
      m = "serial device " + dev +
          " is busy: it is locked by another nightsky program (flock): a second nightskyd or "
          "nightsky-probe on the same port; `fuser -v " +
          std::string(device.empty() ? path : device) + "` shows who";
      err = EBUSY;
      break;
    case EACCES:
    case EPERM:
      m = "permission denied opening serial device " + dev +
          ": add the user to the 'dialout' group (`sudo usermod -aG dialout $USER`, then log in "
          "again), or run the systemd unit, which has SupplementaryGroups=dialout";
      break;
    case ENOTTY:
      m = dev + " is not a serial port (not a terminal device)";
      break;
    case ENXIO:
    case ENODEV:
    case EIO:
      m = "serial device " + dev +
          " exists but no device answers behind it (unplugged while opening, or its driver is "
          "not bound)";
      break;
    default:
      return os_error(err, "cannot open serial device " + dev);
  }
  m += " [" + errno_name(err) + "]";
  return IoError{err, std::move(m)};
}

}  // namespace nightsky
