// SerialPort over a real pseudo-terminal: the slave is opened by path exactly as the daemon opens
// /dev/ttyUSB0, the test plays the tracker on the master side.
#include "nightsky/daemon/serial_port.hpp"

#include <fcntl.h>
#include <poll.h>
#include <stdlib.h>
#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "nightsky/core/errno_text.hpp"
#include "support/pty.hpp"
#include "support/temp_files.hpp"

namespace nightsky {
namespace {

using test::open_test_pty;
using test::read_fd_until;
using Pty = test::TestPty;

bool wait_readable(int fd, int timeout_ms) {
  pollfd p{fd, POLLIN, 0};
  return ::poll(&p, 1, timeout_ms) == 1;
}

TEST(SerialPort, OpensPtySlaveByPathAndExchangesBytesBothWays) {
  Pty pty = open_test_pty();
  auto port = SerialPort::open(pty.slave, 115200);
  ASSERT_TRUE(port) << port.error().message;
  EXPECT_EQ(port->backend(), SerialPort::Backend::termios);
  EXPECT_EQ(port->info().transport, "pty");
  EXPECT_EQ(port->info().path, pty.slave);
  EXPECT_EQ(port->baud(), 115200);
  EXPECT_GE(port->fd(), 0);
  EXPECT_NE(::fcntl(port->fd(), F_GETFL) & O_NONBLOCK, 0);
  EXPECT_NE(::fcntl(port->fd(), F_GETFD) & FD_CLOEXEC, 0);

  // Tracker -> host: every byte value a raw line must pass untouched (CR, LF, XON, XOFF, ^C, FEND).
  std::vector<std::uint8_t> to_host;
  for (int i = 0; i < 256; ++i) to_host.push_back(static_cast<std::uint8_t>(i));
  ASSERT_EQ(::write(pty.master.get(), to_host.data(), to_host.size()),
            static_cast<ssize_t>(to_host.size()));
  std::vector<std::uint8_t> got;
  while (got.size() < to_host.size() && wait_readable(port->fd(), 1000)) {
    std::array<std::uint8_t, 64> buf{};
    const ReadResult r = port->read_some(buf);
    ASSERT_EQ(r.status, ReadResult::Status::data) << r.failure.message;
    got.insert(got.end(), buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(r.bytes));
  }
  EXPECT_EQ(got, to_host);

  // Host -> tracker.
  const std::vector<std::uint8_t> request = {0xC0, 0x0E, 0x11, 0x92, 0x2F, 0x1F, 0x00,
                                             0x00, 0x0A, 0x0D, 0x11, 0x13, 0xC0};
  ASSERT_TRUE(port->write_all(request));
  EXPECT_EQ(read_fd_until(pty.master.get(), request.size(), 1000), request);
}

TEST(SerialPort, IdleLineReadsAsWouldBlockNotHangup) {
  Pty pty = open_test_pty();
  auto port = SerialPort::open(pty.slave, 115200);
  ASSERT_TRUE(port) << port.error().message;
  std::array<std::uint8_t, 16> buf{};
  const ReadResult r = port->read_some(buf);
  EXPECT_EQ(r.status, ReadResult::Status::would_block);
  EXPECT_EQ(r.bytes, 0u);
}

TEST(SerialPort, DetectsHangupWhenMasterCloses) {
  Pty pty = open_test_pty();
  auto port = SerialPort::open(pty.slave, 115200);
  ASSERT_TRUE(port) << port.error().message;
  pty.master.reset();

  // What the daemon's loop sees: POLLHUP on the descriptor ...
  pollfd p{port->fd(), POLLIN, 0};
  ASSERT_EQ(::poll(&p, 1, 1000), 1);
  EXPECT_NE(p.revents & POLLHUP, 0);
  // ... and a read that says the device is gone. Which form depends on the kernel: older ones
  // fail the slave's read() with EIO (TTY_OTHER_CLOSED); newer ones hang the slave up when the
  // master closes (pty_close -> tty_vhangup), and a hung-up tty's read() returns 0. A USB
  // adapter pulled out gives the same two forms. Both must read as a hang-up.
  std::array<std::uint8_t, 16> buf{};
  const ReadResult r = port->read_some(buf);
  EXPECT_EQ(r.status, ReadResult::Status::hangup);
  EXPECT_TRUE(r.failure.errno_value == 0 || is_device_gone(r.failure.errno_value))
      << r.failure.message;
  // It stays gone: a second read says the same, it does not turn into "no data".
  EXPECT_EQ(port->read_some(buf).status, ReadResult::Status::hangup);

  const std::array<std::uint8_t, 3> bytes = {1, 2, 3};
  auto w = port->write_all(bytes);
  ASSERT_FALSE(w);
  EXPECT_TRUE(is_device_gone(w.error().errno_value)) << w.error().message;
}

TEST(SerialPort, MissingDeviceIsAClearError) {
  const std::string path = "/dev/serial/by-id/usb-nightsky-test-no-such-adapter-if00-port0";
  auto port = SerialPort::open(path, 115200);
  ASSERT_FALSE(port);
  EXPECT_EQ(port.error().errno_value, ENOENT);
  EXPECT_NE(port.error().message.find(path), std::string::npos) << port.error().message;
  EXPECT_NE(port.error().message.find("not found"), std::string::npos) << port.error().message;
  EXPECT_NE(port.error().message.find("--list-ports"), std::string::npos);
}

TEST(SerialPort, SecondOpenOfTheSamePortIsBusy) {
  Pty pty = open_test_pty();
  auto first = SerialPort::open(pty.slave, 115200);
  ASSERT_TRUE(first) << first.error().message;
  auto second = SerialPort::open(pty.slave, 115200);
  ASSERT_FALSE(second);
  EXPECT_EQ(second.error().errno_value, EBUSY);
  EXPECT_NE(second.error().message.find("is busy"), std::string::npos) << second.error().message;

  // Once the first closes, the port can be opened again.
  first->close();
  auto third = SerialPort::open(pty.slave, 115200);
  EXPECT_TRUE(third) << third.error().message;
}

TEST(SerialPort, ExclusivityEndsWithTheCloseEvenWhileAnotherDescriptorKeepsTheTtyOpen) {
  // nightsky-sim keeps a slave descriptor of its own (a tty that is never fully closed keeps
  // its TIOCEXCL flag): without TIOCNXCL on close, every later non-root open failed with EBUSY.
  if (::geteuid() == 0) GTEST_SKIP() << "root opens a TIOCEXCL tty anyway";
  Pty pty = open_test_pty();
  UniqueFd keeper(::open(pty.slave.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC));
  ASSERT_TRUE(keeper.valid());
  for (int round = 0; round < 3; ++round) {
    auto first = SerialPort::open(pty.slave, 115200);
    ASSERT_TRUE(first) << "round " << round << ": " << first.error().message;
    auto second = SerialPort::open(pty.slave, 115200);
    ASSERT_FALSE(second);
    EXPECT_EQ(second.error().errno_value, EBUSY);
    first->close();
  }
}

TEST(SerialPort, OpensThroughASymlinkLikeSerialById) {
  Pty pty = open_test_pty();
  const test::TempDir dir("nightsky-serial");
  const std::string link = dir.path + "/usb-Sinclair_ST-16RT2-if00-port0";
  ASSERT_EQ(::symlink(pty.slave.c_str(), link.c_str()), 0);

  auto port = SerialPort::open(link, 115200);
  ASSERT_TRUE(port) << port.error().message;
  EXPECT_EQ(port->path(), link);
  EXPECT_EQ(port->info().path, pty.slave);
  auto resolved = resolve_device_path(link);
  ASSERT_TRUE(resolved);
  EXPECT_EQ(*resolved, pty.slave);

  port->close();
}

TEST(SerialPort, NonTtyAndBadBaudAreRejected) {
  auto null_dev = SerialPort::open("/dev/null", 115200);
  ASSERT_FALSE(null_dev);
  EXPECT_EQ(null_dev.error().errno_value, ENOTTY);
  EXPECT_NE(null_dev.error().message.find("not a serial port"), std::string::npos);

  Pty pty = open_test_pty();
  auto odd = SerialPort::open(pty.slave, 123457);
  ASSERT_FALSE(odd);
  EXPECT_NE(odd.error().message.find("unsupported baud rate 123457"), std::string::npos);
}

TEST(SerialPort, OpenFailureTextsNameTheFix) {
  const IoError perm = serial_open_error(EACCES, "/dev/serial/by-id/x", "/dev/ttyUSB0");
  EXPECT_EQ(perm.errno_value, EACCES);
  EXPECT_NE(perm.message.find("permission denied"), std::string::npos);
  EXPECT_NE(perm.message.find("dialout"), std::string::npos);
  EXPECT_NE(perm.message.find("/dev/ttyUSB0"), std::string::npos);

  const IoError locked = serial_open_error(EWOULDBLOCK, "/dev/ttyUSB0", "/dev/ttyUSB0");
  EXPECT_EQ(locked.errno_value, EBUSY);
  EXPECT_NE(locked.message.find("locked by another nightsky program"), std::string::npos);
  const IoError excl = serial_open_error(EBUSY, "/dev/ttyUSB0", "/dev/ttyUSB0");
  EXPECT_NE(excl.message.find("is busy: another program holds it exclusively"), std::string::npos);
}

TEST(SerialPort, ListPortsSucceedsAndDescribesUsbMetadata) {
  auto ports = list_ports();
  ASSERT_TRUE(ports) << ports.error().message;  // may be empty on a machine without serial ports
  SerialPortInfo usb;
  usb.path = "/dev/ttyUSB0";
  usb.transport = "usb";
  usb.usb_vendor_id = 0x0403;
  usb.usb_product_id = 0x6001;
  usb.manufacturer = "FTDI";
  usb.product = "FT232R USB UART";
  usb.serial_number = "A50285BI";
  usb.by_id_path = "/dev/serial/by-id/usb-FTDI_FT232R_USB_UART_A50285BI-if00-port0";
  EXPECT_EQ(describe(usb),
            "/dev/ttyUSB0 (usb 0403:6001 FTDI FT232R USB UART serial A50285BI, "
            "/dev/serial/by-id/usb-FTDI_FT232R_USB_UART_A50285BI-if00-port0)");
}

}  // namespace
}  // namespace nightsky
