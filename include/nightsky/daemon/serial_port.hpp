// The serial port: owns the tty descriptor of the tracker link. Bottom layer
// of the serial path (style.md): it opens, configures, reads and writes bytes; it knows nothing
// of frames. The descriptor goes into the daemon's event loop; this class never waits on it,
// except for the short bounded wait in write_all (see there).
//
// Opening goes through libserialport (sp_get_port_by_name, sp_open, sp_set_*) so that 8N1 raw,
// no flow control, and the USB metadata come from one maintained implementation. Two things it
// cannot do are done here with POSIX calls on its descriptor:
//   * Reading. The daemon must tell a device that went away (read() == 0, EIO, ENXIO, ENODEV)
//     from an idle line, and libserialport cannot: sp_nonblocking_read()
//     returns 0 both for EAGAIN and for read() == 0. Worse, sp_open() sets VMIN = 0, VTIME = 0,
//     with which Linux's n_tty read() returns 0 when no byte is waiting, even on an O_NONBLOCK
//     descriptor (n_tty_read: "if (!timeout) break;" comes before the O_NONBLOCK test), so an
//     idle line and a hang-up look the same. So after libserialport has configured the port,
//     VMIN is set to 1 (VTIME 0): with O_NONBLOCK an idle line then reads as EAGAIN and 0 means
//     the tty was hung up; and read_some() calls ::read() on the descriptor itself.
//   * Pseudo-terminals. libserialport's Linux backend only knows ttys listed in
//     /sys/class/tty/<name>, and pty slaves (/dev/pts/N) are not there (get_port_details fails
//     with "Device not found"); its get_config() also needs TIOCMGET, which ptys lack. The
//     simulator (`nightsky-sim --pty`) and every end-to-end test serve the protocol on a pty, so
//     for a tty libserialport does not know, open() falls back to open(2) + termios with the
//     same settings. backend() says which path was taken.
//
// Exclusivity: flock(LOCK_EX|LOCK_NB) (stops a second nightskyd, even one running as root) and
// TIOCEXCL (stops other programs' open(2) with EBUSY, except CAP_SYS_ADMIN ones).
#pragma once

#include "nightsky/daemon/layer.hpp"

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "nightsky/core/io_error.hpp"
#include "nightsky/core/unique_fd.hpp"

struct sp_port;  // libserialport's handle; its header stays private to the library

namespace nightsky {

/// What is known about a serial port, for logs and `nightskyd --list-ports`.
struct SerialPortInfo {
  std::string path;         ///< kernel device node, e.g. /dev/ttyUSB0
  std::string description;  ///< libserialport's description (USB product, or the node name)
  std::string transport;    ///< "usb", "native", "bluetooth", "pty" or "unknown"
  std::optional<std::uint16_t> usb_vendor_id;   ///< USB idVendor, when a USB adapter
  std::optional<std::uint16_t> usb_product_id;  ///< USB idProduct
  std::string serial_number;                    ///< USB iSerial (empty when unknown)
  std::string manufacturer;                     ///< USB iManufacturer
  std::string product;                          ///< USB iProduct
  std::string by_id_path;  ///< a /dev/serial/by-id/ link to this node, empty if none
};

/// One line for logs: "/dev/ttyUSB0 (usb 0403:6001 FTDI FT232R USB UART serial A50285BI,
/// /dev/serial/by-id/usb-FTDI_...)".
std::string describe(const SerialPortInfo& info);

/// Every serial port libserialport finds (USB metadata filled when available), in its order.
IoResult<std::vector<SerialPortInfo>> list_ports();

/// Resolves a path (e.g. a /dev/serial/by-id/ symlink) to the device node it names.
IoResult<std::string> resolve_device_path(const std::string& path);

/// The /dev/serial/by-id/ link that resolves to `device`, or empty.
std::string find_by_id_link(const std::string& device);

/// The result of one non-blocking read.
struct ReadResult {
  enum class Status {
    data,         ///< `bytes` > 0 bytes were stored
    would_block,  ///< nothing to read now (EAGAIN)
    hangup,       ///< the device is gone: read() == 0, or EIO/ENXIO/ENODEV; close and reopen
    error,        ///< another OS error, in `failure`
  };
  Status status = Status::would_block;
  std::size_t bytes = 0;
  IoError failure;  ///< set for hangup (when an errno was seen) and error
};

class SerialPort {
 public:
  enum class Backend {
    libserialport,  ///< opened and configured by libserialport (real serial ports)
    termios,        ///< open(2) + termios, for ttys libserialport does not list (ptys)
  };

  /// Opens `path` (symlinks resolved) at `baud`, 8N1, raw, no flow control, exclusive,
  /// non-blocking, close-on-exec, without becoming the controlling terminal; input and output
  /// queues are flushed. Failures are worded by serial_open_error (missing, busy, permission).
  static IoResult<SerialPort> open(const std::string& path, int baud);

  SerialPort(SerialPort&&) noexcept;
  SerialPort& operator=(SerialPort&&) noexcept;
  SerialPort(const SerialPort&) = delete;
  SerialPort& operator=(const SerialPort&) = delete;
  ~SerialPort();

  /// The descriptor, for poll/epoll (EPOLLIN; EPOLLHUP/EPOLLERR mean the device is gone). It
  /// stays owned by this object: do not close it.
  int fd() const;
  bool is_open() const;

  const std::string& path() const { return path_; }     ///< as given to open()
  const SerialPortInfo& info() const { return info_; }  ///< info.path is the resolved node
  Backend backend() const { return backend_; }
  int baud() const { return baud_; }

  /// One non-blocking ::read() into `buffer` (never blocks, never loops).
  ReadResult read_some(std::span<std::uint8_t> buffer);

  /// Writes every byte. The descriptor is non-blocking; if the kernel's output queue is full
  /// this waits for POLLOUT, at most `timeout` in total, then fails with ETIMEDOUT. Requests are
  /// tens of bytes and a tty queue holds kilobytes, so in practice this never waits; the bound
  /// keeps a wedged adapter from stalling the daemon's loop. A device that went away fails
  /// with its errno (is_device_gone() true).
  IoResult<void> write_all(std::span<const std::uint8_t> bytes,
                           std::chrono::milliseconds timeout = std::chrono::milliseconds(200));

  /// Closes the port (also done by the destructor).
  void close();

 private:
  SerialPort() = default;

  std::string path_;
  SerialPortInfo info_;
  Backend backend_ = Backend::termios;
  int baud_ = 0;
  UniqueFd termios_fd_;         ///< owned descriptor of the termios backend
  sp_port* sp_port_ = nullptr;  ///< libserialport backend: the port, which owns its fd
  int sp_fd_ = -1;              ///< that descriptor, for fd()
};

}  // namespace nightsky
