#include "nightsky/daemon/serial_port.hpp"

#include <fcntl.h>
#include <libserialport.h>
#include <poll.h>
#include <sys/file.h>
#include <sys/ioctl.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <termios.h>
#include <unistd.h>

#include <cassert>
#include <cerrno>
#include <climits>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <system_error>

#include "nightsky/core/errno_text.hpp"

namespace nightsky {

namespace {

// Unix98 pty slaves use majors 136..143 (Linux Documentation/admin-guide/devices.txt).
constexpr unsigned kPtySlaveMajorFirst = 136;
constexpr unsigned kPtySlaveMajorLast = 143;

std::string or_empty(const char* s) {
  return s != nullptr ? std::string(s) : std::string();
}

// libserialport reports the errno of its failing call through sp_last_error_code() (on Unix it
// is errno itself); SP_ERR_FAIL is the only return code that carries one.
int sp_errno(sp_return r) {
  if (r == SP_ERR_FAIL) {
    const int e = sp_last_error_code();
    return e != 0 ? e : EIO;
  }
  return r == SP_ERR_MEM ? ENOMEM : EINVAL;
}

std::string transport_name(sp_transport t) {
  switch (t) {
    case SP_TRANSPORT_NATIVE:
      return "native";
    case SP_TRANSPORT_USB:
      return "usb";
    case SP_TRANSPORT_BLUETOOTH:
      return "bluetooth";
  }
  return "unknown";
}

SerialPortInfo info_from_sp(sp_port* p) {
  SerialPortInfo info;
  info.path = or_empty(sp_get_port_name(p));
  info.description = or_empty(sp_get_port_description(p));
  const sp_transport t = sp_get_port_transport(p);
  info.transport = transport_name(t);
  if (t == SP_TRANSPORT_USB) {
    int vid = 0;
    int pid = 0;
    if (sp_get_port_usb_vid_pid(p, &vid, &pid) == SP_OK) {
      info.usb_vendor_id = static_cast<std::uint16_t>(vid);
      info.usb_product_id = static_cast<std::uint16_t>(pid);
    }
    info.manufacturer = or_empty(sp_get_port_usb_manufacturer(p));
    info.product = or_empty(sp_get_port_usb_product(p));
    info.serial_number = or_empty(sp_get_port_usb_serial(p));
  }
  info.by_id_path = find_by_id_link(info.path);
  return info;
}

std::optional<speed_t> termios_speed(int baud) {
  switch (baud) {
    case 1200:
      return B1200;
    case 2400:
      return B2400;
    case 4800:
      return B4800;
    case 9600:
      return B9600;
    case 19200:
      return B19200;
    case 38400:
      return B38400;
    case 57600:
      return B57600;
    case 115200:
      return B115200;
    case 230400:
      return B230400;
    case 460800:
      return B460800;
    case 500000:
      return B500000;
    case 576000:
      return B576000;
    case 921600:
      return B921600;
    case 1000000:
      return B1000000;
    case 1152000:
      return B1152000;
    case 1500000:
      return B1500000;
    case 2000000:
      return B2000000;
    case 2500000:
      return B2500000;
    case 3000000:
      return B3000000;
    case 3500000:
      return B3500000;
    case 4000000:
      return B4000000;
    default:
      return std::nullopt;
  }
}

// flock() keeps out a second cooperating process even when it runs as root (TIOCEXCL does
// not); TIOCEXCL keeps out everything else that open(2)s the tty. The flock ends with the
// descriptor; TIOCEXCL is cleared by close() (see there).
IoResult<void> make_exclusive(int fd) {
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) return Unexpected{IoError{errno, {}}};
  if (::ioctl(fd, TIOCEXCL) != 0) return Unexpected{IoError{errno, {}}};
  return {};
}

// Applies what both back ends need on top of their configuration: close-on-exec (a child must
// not inherit the link), O_NONBLOCK, VMIN 1 / VTIME 0 (see the header: without it an idle
// line reads as 0, like a hang-up), then drops whatever was queued before we opened.
IoResult<void> finish_setup(int fd) {
  if (::fcntl(fd, F_SETFD, FD_CLOEXEC) != 0) return Unexpected{IoError{errno, {}}};
  const int fl = ::fcntl(fd, F_GETFL);
  if (fl < 0 || ::fcntl(fd, F_SETFL, fl | O_NONBLOCK) != 0) return Unexpected{IoError{errno, {}}};
  termios t{};
  if (::tcgetattr(fd, &t) != 0) return Unexpected{IoError{errno, {}}};
  t.c_cc[VMIN] = 1;
  t.c_cc[VTIME] = 0;
  if (::tcsetattr(fd, TCSANOW, &t) != 0) return Unexpected{IoError{errno, {}}};
  ::tcflush(fd, TCIOFLUSH);
  return {};
}

// 8N1, raw, no flow control, receiver on, modem lines ignored: what sp_open + sp_set_* do.
IoResult<void> configure_termios(int fd, speed_t speed) {
  termios t{};
  if (::tcgetattr(fd, &t) != 0) return Unexpected{IoError{errno, {}}};
  ::cfmakeraw(&t);
  t.c_cflag &= ~static_cast<tcflag_t>(CSIZE | PARENB | CSTOPB | CRTSCTS);
  t.c_cflag |= CS8 | CLOCAL | CREAD;
  t.c_iflag &= ~static_cast<tcflag_t>(IXON | IXOFF | IXANY);
  if (::cfsetispeed(&t, speed) != 0 || ::cfsetospeed(&t, speed) != 0)
    return Unexpected{IoError{errno, {}}};
  if (::tcsetattr(fd, TCSANOW, &t) != 0) return Unexpected{IoError{errno, {}}};
  return {};
}

}  // namespace

std::string describe(const SerialPortInfo& info) {
  std::string s = info.path + " (" + info.transport;
  if (info.usb_vendor_id && info.usb_product_id) {
    char ids[16];
    std::snprintf(ids, sizeof ids, " %04x:%04x", *info.usb_vendor_id, *info.usb_product_id);
    s += ids;
  }
  for (const std::string* f : {&info.manufacturer, &info.product}) {
    if (!f->empty()) s += " " + *f;
  }
  if (info.manufacturer.empty() && info.product.empty() && !info.description.empty() &&
      info.description != info.path) {
    s += " " + info.description;
  }
  if (!info.serial_number.empty()) s += " serial " + info.serial_number;
  if (!info.by_id_path.empty()) s += ", " + info.by_id_path;
  s += ")";
  return s;
}

IoResult<std::vector<SerialPortInfo>> list_ports() {
  sp_port** list = nullptr;
  const sp_return r = sp_list_ports(&list);
  if (r != SP_OK) return Unexpected{os_error(sp_errno(r), "cannot list serial ports")};
  std::vector<SerialPortInfo> out;
  for (sp_port** p = list; *p != nullptr; ++p) out.push_back(info_from_sp(*p));
  sp_free_port_list(list);
  return out;
}

IoResult<std::string> resolve_device_path(const std::string& path) {
  char buf[PATH_MAX];
  if (::realpath(path.c_str(), buf) == nullptr)
    return Unexpected{last_os_error("cannot resolve ", path)};
  return std::string(buf);
}

std::string find_by_id_link(const std::string& device) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path dir("/dev/serial/by-id");
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const fs::path target = fs::canonical(it->path(), ec);
    if (!ec && target == fs::path(device)) return it->path().string();
    ec.clear();
  }
  return {};
}

IoResult<SerialPort> SerialPort::open(const std::string& path, int baud) {
  const auto speed = termios_speed(baud);
  if (!speed) {
    return Unexpected{plain_error("cannot open serial device " + path + ": unsupported baud rate " +
                                  std::to_string(baud))};
  }
  auto resolved = resolve_device_path(path);
  if (!resolved) return Unexpected{serial_open_error(resolved.error().errno_value, path, {})};
  const std::string& device = *resolved;

  struct stat st {};
  if (::stat(device.c_str(), &st) != 0) return Unexpected{serial_open_error(errno, path, device)};
  if (!S_ISCHR(st.st_mode)) return Unexpected{serial_open_error(ENOTTY, path, device)};

  SerialPort port;
  port.path_ = path;
  port.baud_ = baud;

  sp_port* sp = nullptr;
  bool use_termios = sp_get_port_by_name(device.c_str(), &sp) != SP_OK;
  if (!use_termios) {
    const sp_return r = sp_open(sp, SP_MODE_READ_WRITE);
    if (r != SP_OK) {
      const int err = sp_errno(r);
      sp_free_port(sp);
      sp = nullptr;
      // ENOTTY / EINVAL here come from ioctls the device lacks (TIOCMGET on ptys and USB gadget
      // ttys, TCGETX); the plain termios path does not need them.
      if (err != ENOTTY && err != EINVAL) return Unexpected{serial_open_error(err, path, device)};
      use_termios = true;
    }
  }

  if (!use_termios) {
    port.sp_port_ = sp;
    port.backend_ = Backend::libserialport;
    sp_get_port_handle(sp, &port.sp_fd_);
    if (auto ex = make_exclusive(port.sp_fd_); !ex) {
      return Unexpected{serial_open_error(ex.error().errno_value, path, device)};
    }
    sp_return r = sp_set_baudrate(sp, baud);
    if (r == SP_OK) r = sp_set_bits(sp, 8);
    if (r == SP_OK) r = sp_set_parity(sp, SP_PARITY_NONE);
    if (r == SP_OK) r = sp_set_stopbits(sp, 1);
    if (r == SP_OK) r = sp_set_flowcontrol(sp, SP_FLOWCONTROL_NONE);
    if (r != SP_OK) {
      const int err = sp_errno(r);  // before building the message, which may touch errno
      return Unexpected{os_error(
          err, "cannot configure serial device " + path + " for " + std::to_string(baud) + " 8N1")};
    }
    port.info_ = info_from_sp(sp);
  } else {
    port.backend_ = Backend::termios;
    const int fd = ::open(device.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) return Unexpected{serial_open_error(errno, path, device)};
    port.termios_fd_.reset(fd);
    if (!::isatty(fd)) return Unexpected{serial_open_error(ENOTTY, path, device)};
    if (auto ex = make_exclusive(fd); !ex) {
      return Unexpected{serial_open_error(ex.error().errno_value, path, device)};
    }
    if (auto c = configure_termios(fd, *speed); !c) {
      return Unexpected{os_error(
          c.error().errno_value,
          "cannot configure serial device " + path + " for " + std::to_string(baud) + " 8N1")};
    }
    const unsigned major_no = major(st.st_rdev);
    const bool pty = major_no >= kPtySlaveMajorFirst && major_no <= kPtySlaveMajorLast;
    port.info_.path = device;
    port.info_.transport = pty ? "pty" : "unknown";
    port.info_.description = pty ? "pseudo-terminal" : device;
    port.info_.by_id_path = find_by_id_link(device);
  }

  if (auto s = finish_setup(port.fd()); !s) {
    return Unexpected{os_error(s.error().errno_value, "cannot set up serial device " + path)};
  }
  return port;
}

SerialPort::SerialPort(SerialPort&& o) noexcept
    : path_(std::move(o.path_)),
      info_(std::move(o.info_)),
      backend_(o.backend_),
      baud_(o.baud_),
      termios_fd_(std::move(o.termios_fd_)),
      sp_port_(std::exchange(o.sp_port_, nullptr)),
      sp_fd_(std::exchange(o.sp_fd_, -1)) {}

SerialPort& SerialPort::operator=(SerialPort&& o) noexcept {
  if (this != &o) {
    close();
    path_ = std::move(o.path_);
    info_ = std::move(o.info_);
    backend_ = o.backend_;
    baud_ = o.baud_;
    termios_fd_ = std::move(o.termios_fd_);
    sp_port_ = std::exchange(o.sp_port_, nullptr);
    sp_fd_ = std::exchange(o.sp_fd_, -1);
  }
  return *this;
}

SerialPort::~SerialPort() {
  close();
}

int SerialPort::fd() const {
  return sp_port_ != nullptr ? sp_fd_ : termios_fd_.get();
}

bool SerialPort::is_open() const {
  return fd() >= 0;
}

void SerialPort::close() {
  // TIOCEXCL is a flag of the tty, not of our descriptor: it outlives our close while anything
  // else (a pty's master side, the simulator's own slave descriptor, a getty) keeps the tty
  // open, and then every later open(2) by a non-root user fails with EBUSY, the next nightskyd
  // included. Clear it before closing; the flock() goes with the descriptor.
  if (const int d = fd(); d >= 0) (void)::ioctl(d, TIOCNXCL);
  if (sp_port_ != nullptr) {
    sp_close(sp_port_);
    sp_free_port(sp_port_);
    sp_port_ = nullptr;
    sp_fd_ = -1;
  }
  termios_fd_.reset();
}

ReadResult SerialPort::read_some(std::span<std::uint8_t> buffer) {
  ReadResult r;
  // A zero-length read returns 0, which would read as a hang-up.
  assert(!buffer.empty());
  if (buffer.empty()) return r;
  if (!is_open()) {
    r.status = ReadResult::Status::error;
    r.failure = os_error(EBADF, "read from " + path_ + " (port closed)");
    return r;
  }
  const ssize_t n = ::read(fd(), buffer.data(), buffer.size());
  if (n > 0) {
    r.status = ReadResult::Status::data;
    r.bytes = static_cast<std::size_t>(n);
  } else if (n == 0) {
    // With VMIN 1 and O_NONBLOCK, 0 only comes from a hung-up tty (hung_up_tty_read).
    r.status = ReadResult::Status::hangup;
    r.failure = plain_error("read from " + path_ + " returned end of file: device hung up");
  } else {
    const int err = errno;
    if (is_would_block(err) || err == EINTR) {
      r.status = ReadResult::Status::would_block;
    } else if (is_device_gone(err)) {
      r.status = ReadResult::Status::hangup;
      r.failure = os_error(err, "read from " + path_ + ": device gone");
    } else {
      r.status = ReadResult::Status::error;
      r.failure = os_error(err, "read from " + path_);
    }
  }
  return r;
}

IoResult<void> SerialPort::write_all(std::span<const std::uint8_t> bytes,
                                     std::chrono::milliseconds timeout) {
  if (!is_open()) return Unexpected{os_error(EBADF, "write to " + path_ + " (port closed)")};
  using Clock = std::chrono::steady_clock;
  const auto deadline = Clock::now() + timeout;
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd(), bytes.data() + done, bytes.size() - done);
    if (n > 0) {
      done += static_cast<std::size_t>(n);
      continue;
    }
    const int err = n < 0 ? errno : EAGAIN;
    if (err == EINTR) continue;
    if (!is_would_block(err)) return Unexpected{os_error(err, "write to " + path_)};
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
    if (left.count() <= 0) {
      return Unexpected{os_error(ETIMEDOUT, "write to " + path_ + ": output queue full for " +
                                                std::to_string(timeout.count()) + " ms")};
    }
    pollfd p{fd(), POLLOUT, 0};
    if (::poll(&p, 1, static_cast<int>(left.count())) < 0 && errno != EINTR) {
      return Unexpected{last_os_error("poll for writing to ", path_)};
    }
    // POLLHUP/POLLERR: the next write() reports the errno.
  }
  return {};
}

}  // namespace nightsky
