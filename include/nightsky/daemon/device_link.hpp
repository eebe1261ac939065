// nightskyd's link to the tracker's serial device, on the event loop: it keeps the port open,
// reads it, writes to it, notices its loss and reopens it, and tells a Listener what happened.
// It knows nothing of frames, records or the request schedule (the daemon's listener does).
//
// Loss: read() == 0 or EIO/ENXIO/ENODEV (ReadResult::Status::hangup), another read error,
// EPOLLHUP/EPOLLERR without data, a failed write (the device gone, or ETIMEDOUT: a wedged
// adapter), or the path vanishing or naming another node (check_path, once a second). The port is
// closed, on_lost is called and reopening is tried with back-off (1 s doubling to 30 s); while it
// is closed, an attempt is made at once when the path names a node again (the device came back),
// so acquisition resumes within about a second. When to try is ReconnectSchedule's decision
// (reconnect_schedule.hpp); this part opens, watches and runs the timer.
//
// A failed write is found inside the request engine's service (RequestPort::send_request), where
// the port must not be closed under it: the loss is kept until apply_deferred_loss().
//
// The log lines ("device open: ...", "device ... lost: ...", "device ... is back (reconnect N)")
// are the ones operators and the end-to-end tests read; their text does not change.
#pragma once

#include "nightsky/daemon/layer.hpp"

#include <chrono>
#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <string>

#include "nightsky/core/io_error.hpp"
#include "nightsky/daemon/event_loop.hpp"
#include "nightsky/daemon/reconnect_schedule.hpp"
#include "nightsky/daemon/serial_port.hpp"
#include "nightsky/stats/daemon_status.hpp"

namespace nightsky {

class DeviceLink {
 public:
  /// How a port is opened: SerialPort::open in nightskyd (and in the tests, on a pty).
  using Opener = std::function<IoResult<SerialPort>(const std::string& path, int baud)>;

  /// What happened to the link; every call is made in the loop's thread, from the link's own
  /// callbacks or from the call (install, check_path, apply_deferred_loss) that caused it.
  class Listener {
   public:
    virtual ~Listener() = default;
    /// The port is open and watched: `path` as opened, `node` the device node it resolved to,
    /// `description` describe(SerialPortInfo) of it.
    virtual void on_open(const std::string& path, const std::string& node,
                         const std::string& description) = 0;
    /// Bytes read from the device, as read (one read() each); the listener time-tags them.
    virtual void on_bytes(std::span<const std::uint8_t> bytes) = 0;
    /// The port was lost and is closed (why: the reason, as logged); reopening is scheduled.
    virtual void on_lost(const std::string& why) = 0;
    /// A readable event was handled without a loss (every byte it gave went to on_bytes).
    virtual void on_read_done() = 0;
  };

  /// Published in status (`device`) and stats.json's `daemon` key.
  struct Counters {
    std::uint64_t reconnects = 0;  ///< successful reopenings after a device loss
    std::uint64_t device_losses = 0;
    std::uint64_t open_failures = 0;  ///< failed reopen attempts
  };

  /// Read buffer, and reads per readable event before yielding to the loop (level-triggered:
  /// called again while bytes remain).
  static constexpr std::size_t kReadBuffer = 4096;
  static constexpr int kReadsPerEvent = 16;

  DeviceLink(EventLoop& loop, std::string path, int baud, Opener open, Listener& listener);
  ~DeviceLink();  ///< unwatches the port and cancels a pending reopen
  DeviceLink(const DeviceLink&) = delete;
  DeviceLink& operator=(const DeviceLink&) = delete;

  /// One attempt to open the device, not yet watched (nightskyd's start-up opens it before it
  /// creates anything, and installs it once the session is open). Not counted.
  IoResult<SerialPort> open_port() const { return open_(path_, baud_); }
  /// Watches `port` (logged "device open: ..."), then on_open. If it cannot be watched the port is
  /// closed (logged) and reopened after the back-off.
  void install(SerialPort port);
  /// Closes the port for good, without a loss (the daemon stops): no on_lost, and nothing is
  /// reopened after it (a pending attempt is cancelled, check_path does nothing).
  void close();

  /// Writes every byte (SerialPort::write_all). A closed port: "port closed". A write that finds
  /// the device gone (or timed out) fails and keeps the loss for apply_deferred_loss().
  IoResult<void> write(std::span<const std::uint8_t> bytes);
  /// The loss a failed write kept, acted on now (the port closed, on_lost, reopening scheduled).
  /// True when there was one.
  bool apply_deferred_loss();
  /// The once-a-second path check: an open port whose path vanished or names another node is
  /// lost; a closed one is tried at once when the path names a node again.
  void check_path();

  bool is_open() const { return port_.has_value(); }
  const std::string& path() const { return path_; }  ///< the configured path
  /// The open port's device node and its description (empty while closed).
  const std::string& node() const { return node_; }
  std::string description() const;
  const Counters& counters() const { return counters_; }
  /// The status reply's `device` block: the configured path, whether the port is open, its node
  /// and description (empty while closed), the counters; `identification` is the tracker's PING
  /// reply as the daemon holds it (the link knows no frames).
  StatusDevice status(const std::string& identification) const;

 private:
  void on_port_event(IoEvents ev);
  void lose(const std::string& why);
  void try_reopen();
  void schedule_reopen(std::chrono::milliseconds delay);
  void close_port();

  EventLoop& loop_;
  std::string path_;
  int baud_;
  Opener open_;
  Listener& listener_;
  std::optional<SerialPort> port_;
  WatchId watch_ = 0;
  std::string node_;  ///< resolved node of the open port (a change means a new device)
  TimerId reopen_timer_ = 0;
  ReconnectSchedule reconnect_;  ///< when to try reopening a lost device
  Counters counters_;
  bool closed_ = false;  ///< close() was called
};

}  // namespace nightsky
