// The daemon's single-threaded event loop: one epoll instance that owns
// descriptor watches, timers (timerfd on CLOCK_MONOTONIC) and signals (signalfd). Everything
// the daemon does runs in a callback from run(); nothing blocks, so a slow client or a stuck
// device can never hold up a poll slot.
//
// Rules a caller can rely on:
//   * Level-triggered. A callback that leaves data unread is called again on the next turn.
//   * Any callback may add or remove any watch, timer or signal handler, including its own.
//     Events are matched by id, not by descriptor, so an event already fetched for a watch
//     removed in the same turn is dropped, even if its descriptor number has been reused.
//   * Timers use CLOCK_MONOTONIC (immune to the wall-clock steps chrony may make); the callback
//     gets the number of expirations since the last call, so a periodic timer that was late
//     says how many periods it missed instead of silently merging them.
//   * Only stop() may be called from another thread or a signal handler.
#pragma once

#include "nightsky/daemon/layer.hpp"

#include <signal.h>
#include <sys/epoll.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <initializer_list>
#include <memory>
#include <unordered_map>
#include <vector>

#include "nightsky/core/io_error.hpp"
#include "nightsky/core/unique_fd.hpp"

namespace nightsky {

/// What a watch wants to hear about. Hang-up and error are always reported (epoll's rule).
enum class Interest : std::uint32_t {
  none = 0,
  read = EPOLLIN,
  write = EPOLLOUT,
  read_write = EPOLLIN | EPOLLOUT,
};

/// What happened on a descriptor.
struct IoEvents {
  std::uint32_t raw = 0;  ///< the epoll event mask
  bool readable() const { return (raw & (EPOLLIN | EPOLLPRI)) != 0; }
  bool writable() const { return (raw & EPOLLOUT) != 0; }
  bool hangup() const { return (raw & (EPOLLHUP | EPOLLRDHUP)) != 0; }  ///< peer/device gone
  bool error() const { return (raw & EPOLLERR) != 0; }
};

/// A signal taken from the signalfd.
struct SignalEvent {
  int signo = 0;
  std::int32_t sender_pid = 0;  ///< who sent it (0 for kernel-generated), for the log
  std::uint32_t sender_uid = 0;
};

using WatchId = std::uint64_t;
using TimerId = std::uint64_t;

class EventLoop {
 public:
  using IoCallback = std::function<void(IoEvents)>;
  using TimerCallback = std::function<void(std::uint64_t expirations)>;
  using SignalCallback = std::function<void(const SignalEvent&)>;

  static IoResult<std::unique_ptr<EventLoop>> create();

  EventLoop(const EventLoop&) = delete;
  EventLoop& operator=(const EventLoop&) = delete;
  /// Restores the signal mask that watch_signals() changed; leaves caller-owned fds open.
  ~EventLoop();

  /// Watches `fd` (not owned: the caller closes it, after unwatch()).
  IoResult<WatchId> watch(int fd, Interest interest, IoCallback cb);
  /// Changes what a watch waits for (e.g. add write interest while output is queued).
  IoResult<void> modify(WatchId id, Interest interest);
  /// Stops watching; unknown ids are ignored. Call before closing the descriptor.
  void unwatch(WatchId id);

  /// A timer that fires first after `first` and then every `period` (zero period: once; a
  /// one-shot timer is removed after it fires). Both are on CLOCK_MONOTONIC.
  IoResult<TimerId> add_timer(std::chrono::nanoseconds first, std::chrono::nanoseconds period,
                              TimerCallback cb);
  /// Re-arms an existing timer (e.g. restart a reply timeout); a one-shot that has fired is
  /// gone, so re-arming it fails: add a new one.
  IoResult<void> rearm_timer(TimerId id, std::chrono::nanoseconds first,
                             std::chrono::nanoseconds period);
  /// Disarms and removes; unknown ids are ignored.
  void cancel_timer(TimerId id);
  bool has_timer(TimerId id) const;

  /// Blocks `signals` for the process (so they are only ever taken from the signalfd, never
  /// delivered asynchronously) and calls `cb` for each one taken. Call before starting any
  /// thread, so the threads inherit the mask. Calling again adds signals to the set and
  /// replaces the callback. The destructor restores the previous mask, discarding signals
  /// still pending on the signalfd (their default action would otherwise kill the process).
  IoResult<void> watch_signals(std::initializer_list<int> signals, SignalCallback cb);

  /// Runs until stop(). Fails only if epoll itself fails.
  IoResult<void> run();
  /// One turn: waits at most `timeout` (negative: forever) and dispatches what is ready.
  /// For tests and for embedding in a caller's own loop.
  IoResult<void> run_once(std::chrono::milliseconds timeout);
  /// Makes run() return after the current turn. Thread- and async-signal-safe.
  void stop();
  bool stopped() const { return stop_requested_.load(); }

  /// Runs `fn` after the events of the current turn (or at the start of the next turn), in
  /// the loop's thread: for work that must not run inside the callback that asks for it.
  void defer(std::function<void()> fn);

  std::size_t watch_count() const { return watches_.size(); }

 private:
  EventLoop() = default;
  struct Watch {
    int fd = -1;
    IoCallback cb;
  };
  struct Timer {
    UniqueFd fd;
    WatchId watch = 0;
    bool one_shot = false;
    TimerCallback cb;
  };

  IoResult<WatchId> add_watch(int fd, std::uint32_t events, IoCallback cb);
  void on_timer(TimerId id);
  void on_signal_fd();
  void on_wake_fd();
  void run_deferred();

  UniqueFd epoll_;
  UniqueFd wake_;  ///< eventfd written by stop()
  UniqueFd signal_fd_;
  WatchId signal_watch_ = 0;
  SignalCallback signal_cb_;
  sigset_t signals_{};  ///< every signal watch_signals() was given
  bool signals_set_ = false;
  sigset_t old_mask_{};
  bool mask_changed_ = false;

  std::uint64_t next_id_ = 1;
  std::unordered_map<WatchId, std::shared_ptr<Watch>> watches_;
  std::unordered_map<TimerId, std::shared_ptr<Timer>> timers_;
  std::vector<std::function<void()>> deferred_;
  std::atomic<bool> stop_requested_{false};
};

}  // namespace nightsky
