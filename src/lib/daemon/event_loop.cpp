#include "nightsky/daemon/event_loop.hpp"

#include <pthread.h>
#include <sys/eventfd.h>
#include <sys/signalfd.h>
#include <sys/timerfd.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstring>

#include "nightsky/core/errno_text.hpp"

namespace nightsky {

namespace {

constexpr int kMaxEventsPerTurn = 64;

timespec to_timespec(std::chrono::nanoseconds d) {
  const auto ns = d.count();
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(ns / 1'000'000'000);
  ts.tv_nsec = static_cast<long>(ns % 1'000'000'000);
  return ts;
}

IoResult<void> arm(int tfd, std::chrono::nanoseconds first, std::chrono::nanoseconds period) {
  if (first.count() < 0 || period.count() < 0) {
    return Unexpected{plain_error("timer: negative delay or period")};
  }
  // An all-zero it_value disarms a timerfd; "now" is expressed as the smallest delay instead.
  if (first.count() == 0) first = std::chrono::nanoseconds(1);
  itimerspec its{};
  its.it_value = to_timespec(first);
  its.it_interval = to_timespec(period);
  if (::timerfd_settime(tfd, 0, &its, nullptr) != 0)
    return Unexpected{last_os_error("timerfd_settime")};
  return {};
}

}  // namespace

IoResult<std::unique_ptr<EventLoop>> EventLoop::create() {
  std::unique_ptr<EventLoop> loop(new EventLoop());
  loop->epoll_.reset(::epoll_create1(EPOLL_CLOEXEC));
  if (!loop->epoll_) return Unexpected{last_os_error("epoll_create1")};
  loop->wake_.reset(::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC));
  if (!loop->wake_) return Unexpected{last_os_error("eventfd")};
  EventLoop* self = loop.get();
  auto w = loop->add_watch(loop->wake_.get(), EPOLLIN, [self](IoEvents) { self->on_wake_fd(); });
  if (!w) return Unexpected{w.error()};
  return loop;
}

EventLoop::~EventLoop() {
  if (mask_changed_) {
    // Take (and drop) whatever is still pending, so that unblocking cannot deliver a signal
    // whose default action would kill the process.
    if (signal_fd_) {
      signalfd_siginfo si{};
      while (::read(signal_fd_.get(), &si, sizeof si) == static_cast<ssize_t>(sizeof si)) {
      }
    }
    ::pthread_sigmask(SIG_SETMASK, &old_mask_, nullptr);
  }
}

IoResult<WatchId> EventLoop::add_watch(int fd, std::uint32_t events, IoCallback cb) {
  const WatchId id = next_id_++;
  epoll_event ev{};
  ev.events = events;
  ev.data.u64 = id;
  if (::epoll_ctl(epoll_.get(), EPOLL_CTL_ADD, fd, &ev) != 0) {
    return Unexpected{last_os_error("epoll_ctl(ADD, fd ", fd, ")")};
  }
  auto w = std::make_shared<Watch>();
  w->fd = fd;
  w->cb = std::move(cb);
  watches_.emplace(id, std::move(w));
  return id;
}

IoResult<WatchId> EventLoop::watch(int fd, Interest interest, IoCallback cb) {
  return add_watch(fd, static_cast<std::uint32_t>(interest), std::move(cb));
}

IoResult<void> EventLoop::modify(WatchId id, Interest interest) {
  const auto it = watches_.find(id);
  if (it == watches_.end())
    return Unexpected{plain_error("event loop: modify of an unknown watch")};
  epoll_event ev{};
  ev.events = static_cast<std::uint32_t>(interest);
  ev.data.u64 = id;
  if (::epoll_ctl(epoll_.get(), EPOLL_CTL_MOD, it->second->fd, &ev) != 0) {
    return Unexpected{last_os_error("epoll_ctl(MOD, fd ", it->second->fd, ")")};
  }
  return {};
}

void EventLoop::unwatch(WatchId id) {
  const auto it = watches_.find(id);
  if (it == watches_.end()) return;
  // Fails with EBADF if the caller already closed the fd (epoll then dropped it itself).
  ::epoll_ctl(epoll_.get(), EPOLL_CTL_DEL, it->second->fd, nullptr);
  watches_.erase(it);
}

IoResult<TimerId> EventLoop::add_timer(std::chrono::nanoseconds first,
                                       std::chrono::nanoseconds period, TimerCallback cb) {
  auto t = std::make_shared<Timer>();
  t->fd.reset(::timerfd_create(CLOCK_MONOTONIC, TFD_NONBLOCK | TFD_CLOEXEC));
  if (!t->fd) return Unexpected{last_os_error("timerfd_create")};
  t->one_shot = period.count() == 0;
  t->cb = std::move(cb);
  const TimerId id = next_id_++;
  auto w = add_watch(t->fd.get(), EPOLLIN, [this, id](IoEvents) { on_timer(id); });
  if (!w) return Unexpected{w.error()};
  t->watch = *w;
  if (auto a = arm(t->fd.get(), first, period); !a) {
    unwatch(t->watch);
    return Unexpected{a.error()};
  }
  timers_.emplace(id, std::move(t));
  return id;
}

IoResult<void> EventLoop::rearm_timer(TimerId id, std::chrono::nanoseconds first,
                                      std::chrono::nanoseconds period) {
  const auto it = timers_.find(id);
  if (it == timers_.end()) return Unexpected{plain_error("event loop: re-arm of an unknown timer")};
  it->second->one_shot = period.count() == 0;
  // timerfd_settime also resets the expiration count, so a stale expiry is not reported.
  return arm(it->second->fd.get(), first, period);
}

void EventLoop::cancel_timer(TimerId id) {
  const auto it = timers_.find(id);
  if (it == timers_.end()) return;
  unwatch(it->second->watch);
  timers_.erase(it);
}

bool EventLoop::has_timer(TimerId id) const {
  return timers_.count(id) != 0;
}

void EventLoop::on_timer(TimerId id) {
  const auto it = timers_.find(id);
  if (it == timers_.end()) return;
  std::shared_ptr<Timer> t = it->second;  // keeps the callback alive if it cancels itself
  std::uint64_t expirations = 0;
  if (::read(t->fd.get(), &expirations, sizeof expirations) != sizeof expirations) {
    return;  // EAGAIN: re-armed after the event was fetched
  }
  if (t->one_shot) cancel_timer(id);  // before the call, so the callback may add a new one
  t->cb(expirations);
}

IoResult<void> EventLoop::watch_signals(std::initializer_list<int> signals, SignalCallback cb) {
  sigset_t set;
  sigemptyset(&set);
  for (int s : signals) sigaddset(&set, s);
  sigset_t old;
  if (const int e = ::pthread_sigmask(SIG_BLOCK, &set, &old); e != 0) {
    return Unexpected{os_error(e, "pthread_sigmask")};
  }
  if (!mask_changed_) {
    old_mask_ = old;
    mask_changed_ = true;
  }
  // signalfd() on an existing descriptor replaces its set: pass every signal asked for so far.
  if (!signals_set_) {
    sigemptyset(&signals_);
    signals_set_ = true;
  }
  for (int s : signals) sigaddset(&signals_, s);
  const int fd =
      ::signalfd(signal_fd_ ? signal_fd_.get() : -1, &signals_, SFD_NONBLOCK | SFD_CLOEXEC);
  if (fd < 0) return Unexpected{last_os_error("signalfd")};
  signal_cb_ = std::move(cb);
  if (!signal_fd_) {
    signal_fd_.reset(fd);
    auto w = add_watch(fd, EPOLLIN, [this](IoEvents) { on_signal_fd(); });
    if (!w) return Unexpected{w.error()};
    signal_watch_ = *w;
  }
  return {};
}

void EventLoop::on_signal_fd() {
  signalfd_siginfo si{};
  while (::read(signal_fd_.get(), &si, sizeof si) == static_cast<ssize_t>(sizeof si)) {
    SignalEvent e;
    e.signo = static_cast<int>(si.ssi_signo);
    e.sender_pid = static_cast<std::int32_t>(si.ssi_pid);
    e.sender_uid = si.ssi_uid;
    if (signal_cb_) {
      SignalCallback cb = signal_cb_;  // survives the callback replacing itself
      cb(e);
    }
  }
}

void EventLoop::on_wake_fd() {
  std::uint64_t n = 0;
  while (::read(wake_.get(), &n, sizeof n) == static_cast<ssize_t>(sizeof n)) {
  }
}

void EventLoop::stop() {
  stop_requested_.store(true);
  const std::uint64_t one = 1;
  // write(2) on an eventfd is async-signal-safe; EAGAIN (counter saturated) still wakes.
  [[maybe_unused]] const ssize_t n = ::write(wake_.get(), &one, sizeof one);
}

void EventLoop::defer(std::function<void()> fn) {
  deferred_.push_back(std::move(fn));
}

void EventLoop::run_deferred() {
  std::vector<std::function<void()>> now;
  now.swap(deferred_);
  for (auto& fn : now) fn();
}

IoResult<void> EventLoop::run_once(std::chrono::milliseconds timeout) {
  run_deferred();
  int wait_ms = timeout.count() < 0 ? -1 : static_cast<int>(timeout.count());
  if (!deferred_.empty()) wait_ms = 0;  // deferred work queued by deferred work: do not sleep
  std::array<epoll_event, kMaxEventsPerTurn> events{};
  const int n = ::epoll_wait(epoll_.get(), events.data(), kMaxEventsPerTurn, wait_ms);
  if (n < 0) {
    if (errno == EINTR) return {};
    return Unexpected{last_os_error("epoll_wait")};
  }
  for (int i = 0; i < n; ++i) {
    const auto& ev = events[static_cast<std::size_t>(i)];
    const auto it = watches_.find(ev.data.u64);
    if (it == watches_.end()) continue;  // removed earlier in this turn
    std::shared_ptr<Watch> w = it->second;
    w->cb(IoEvents{ev.events});
  }
  run_deferred();
  return {};
}

IoResult<void> EventLoop::run() {
  while (!stop_requested_.load()) {
    if (auto r = run_once(std::chrono::milliseconds(-1)); !r) return r;
  }
  stop_requested_.store(false);
  return {};
}

}  // namespace nightsky
