#include "nightsky/daemon/event_loop.hpp"

#include <fcntl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

namespace nightsky {
namespace {

using namespace std::chrono_literals;

struct Pipe {
  UniqueFd r, w;
  Pipe() {
    int fds[2];
    EXPECT_EQ(::pipe2(fds, O_NONBLOCK | O_CLOEXEC), 0);
    r.reset(fds[0]);
    w.reset(fds[1]);
  }
};

std::unique_ptr<EventLoop> make_loop() {
  auto l = EventLoop::create();
  EXPECT_TRUE(l) << (l ? "" : l.error().message);
  return std::move(l).value();
}

TEST(EventLoop, PipeReadableCallsTheWatchWithReadable) {
  auto loop = make_loop();
  Pipe p;
  int calls = 0;
  char got = 0;
  auto id = loop->watch(p.r.get(), Interest::read, [&](IoEvents ev) {
    ++calls;
    EXPECT_TRUE(ev.readable());
    EXPECT_FALSE(ev.error());
    ASSERT_EQ(::read(p.r.get(), &got, 1), 1);
  });
  ASSERT_TRUE(id);
  ASSERT_TRUE(loop->run_once(0ms));
  EXPECT_EQ(calls, 0);  // nothing written yet
  ASSERT_EQ(::write(p.w.get(), "x", 1), 1);
  ASSERT_TRUE(loop->run_once(1000ms));
  EXPECT_EQ(calls, 1);
  EXPECT_EQ(got, 'x');
  ASSERT_TRUE(loop->run_once(0ms));
  EXPECT_EQ(calls, 1);  // level-triggered, but the byte was consumed

  loop->unwatch(*id);
  ASSERT_EQ(::write(p.w.get(), "y", 1), 1);
  ASSERT_TRUE(loop->run_once(10ms));
  EXPECT_EQ(calls, 1);
}

TEST(EventLoop, PipeHangupIsReportedWhenTheWriterCloses) {
  auto loop = make_loop();
  Pipe p;
  IoEvents seen;
  auto id = loop->watch(p.r.get(), Interest::read, [&](IoEvents ev) { seen = ev; });
  ASSERT_TRUE(id);
  p.w.reset();
  ASSERT_TRUE(loop->run_once(1000ms));
  EXPECT_TRUE(seen.hangup());
}

TEST(EventLoop, SocketpairWriteInterestCanBeTurnedOnAndOff) {
  auto loop = make_loop();
  int sv[2];
  ASSERT_EQ(::socketpair(AF_UNIX, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0, sv), 0);
  UniqueFd a(sv[0]), b(sv[1]);
  int writable = 0;
  int readable = 0;
  auto id = loop->watch(a.get(), Interest::read, [&](IoEvents ev) {
    if (ev.writable()) ++writable;
    if (ev.readable()) {
      ++readable;
      char buf[16];
      EXPECT_GT(::read(a.get(), buf, sizeof buf), 0);
    }
  });
  ASSERT_TRUE(id);
  ASSERT_TRUE(loop->run_once(0ms));
  EXPECT_EQ(writable, 0);

  ASSERT_TRUE(loop->modify(*id, Interest::read_write));
  ASSERT_TRUE(loop->run_once(1000ms));
  EXPECT_EQ(writable, 1);

  ASSERT_TRUE(loop->modify(*id, Interest::read));
  ASSERT_EQ(::write(b.get(), "hi", 2), 2);
  ASSERT_TRUE(loop->run_once(1000ms));
  EXPECT_EQ(writable, 1);
  EXPECT_EQ(readable, 1);

  // Peer gone: EPOLLHUP even with no interest at all.
  ASSERT_TRUE(loop->modify(*id, Interest::none));
  IoEvents last;
  loop->unwatch(*id);
  ASSERT_TRUE(loop->watch(a.get(), Interest::none, [&](IoEvents ev) { last = ev; }));
  b.reset();
  ASSERT_TRUE(loop->run_once(1000ms));
  EXPECT_TRUE(last.hangup());
}

TEST(EventLoop, EventsForAWatchRemovedInTheSameTurnAreDropped) {
  auto loop = make_loop();
  Pipe p1, p2;
  WatchId id1 = 0, id2 = 0;
  int calls = 0;
  auto r1 = loop->watch(p1.r.get(), Interest::read, [&](IoEvents) {
    ++calls;
    loop->unwatch(id2);
  });
  auto r2 = loop->watch(p2.r.get(), Interest::read, [&](IoEvents) {
    ++calls;
    loop->unwatch(id1);
  });
  ASSERT_TRUE(r1 && r2);
  id1 = *r1;
  id2 = *r2;
  ASSERT_EQ(::write(p1.w.get(), "a", 1), 1);
  ASSERT_EQ(::write(p2.w.get(), "b", 1), 1);
  ASSERT_TRUE(loop->run_once(1000ms));
  EXPECT_EQ(calls, 1);                 // whichever ran first removed the other
  EXPECT_EQ(loop->watch_count(), 2u);  // the survivor + the loop's own wake-up eventfd
}

TEST(EventLoop, OneShotTimerFiresOnceAndIsRemoved) {
  auto loop = make_loop();
  int fired = 0;
  const auto t0 = std::chrono::steady_clock::now();
  std::chrono::steady_clock::duration at{};
  auto id = loop->add_timer(20ms, 0ms, [&](std::uint64_t n) {
    ++fired;
    EXPECT_EQ(n, 1u);
    at = std::chrono::steady_clock::now() - t0;
    loop->stop();
  });
  ASSERT_TRUE(id);
  EXPECT_TRUE(loop->has_timer(*id));
  ASSERT_TRUE(loop->run());
  EXPECT_EQ(fired, 1);
  EXPECT_GE(at, 20ms);
  EXPECT_LT(at, 1000ms);
  EXPECT_FALSE(loop->has_timer(*id));
  ASSERT_TRUE(loop->run_once(50ms));
  EXPECT_EQ(fired, 1);
}

TEST(EventLoop, PeriodicTimerReportsMissedPeriods) {
  auto loop = make_loop();
  std::uint64_t total = 0;
  int calls = 0;
  auto id = loop->add_timer(2ms, 2ms, [&](std::uint64_t n) {
    total += n;
    ++calls;
  });
  ASSERT_TRUE(id);
  std::this_thread::sleep_for(50ms);  // the loop is "busy": no turn runs
  ASSERT_TRUE(loop->run_once(1000ms));
  EXPECT_EQ(calls, 1);
  EXPECT_GE(total, 20u);  // ~25 periods elapsed; one call says how many
  loop->cancel_timer(*id);
  EXPECT_FALSE(loop->has_timer(*id));
  std::this_thread::sleep_for(10ms);
  ASSERT_TRUE(loop->run_once(10ms));
  EXPECT_EQ(calls, 1);
}

TEST(EventLoop, PeriodicTimerRunsUntilStopped) {
  auto loop = make_loop();
  int ticks = 0;
  ASSERT_TRUE(loop->add_timer(1ms, 5ms, [&](std::uint64_t) {
    if (++ticks == 5) loop->stop();
  }));
  ASSERT_TRUE(loop->run());
  EXPECT_EQ(ticks, 5);
}

TEST(EventLoop, RearmPostponesATimeout) {
  auto loop = make_loop();
  int fired = 0;
  auto id = loop->add_timer(30ms, 0ms, [&](std::uint64_t) { ++fired; });
  ASSERT_TRUE(id);
  ASSERT_TRUE(loop->rearm_timer(*id, std::chrono::hours(1), 0ms));
  std::this_thread::sleep_for(50ms);
  ASSERT_TRUE(loop->run_once(10ms));
  EXPECT_EQ(fired, 0);
  ASSERT_TRUE(loop->rearm_timer(*id, 0ms, 0ms));  // zero = as soon as possible, not "disarm"
  ASSERT_TRUE(loop->run_once(1000ms));
  EXPECT_EQ(fired, 1);
  EXPECT_FALSE(loop->rearm_timer(*id, 1ms, 0ms));  // fired one-shot is gone
}

TEST(EventLoop, TimerCallbackMayCancelItselfAndAddAnother) {
  auto loop = make_loop();
  int a = 0, b = 0;
  TimerId ida = 0;
  auto r = loop->add_timer(1ms, 1ms, [&](std::uint64_t) {
    ++a;
    loop->cancel_timer(ida);
    ASSERT_TRUE(loop->add_timer(1ms, 0ms, [&](std::uint64_t) {
      ++b;
      loop->stop();
    }));
  });
  ASSERT_TRUE(r);
  ida = *r;
  ASSERT_TRUE(loop->run());
  EXPECT_EQ(a, 1);
  EXPECT_EQ(b, 1);
}

TEST(EventLoop, SignalsArriveThroughTheSignalfd) {
  auto loop = make_loop();
  std::vector<int> got;
  std::int32_t sender = 0;
  ASSERT_TRUE(loop->watch_signals({SIGTERM, SIGINT, SIGHUP}, [&](const SignalEvent& e) {
    got.push_back(e.signo);
    sender = e.sender_pid;
    if (e.signo == SIGTERM) loop->stop();
  }));
  // Blocked now: these do not kill the test, they wait in the signalfd.
  ASSERT_EQ(::kill(::getpid(), SIGHUP), 0);
  ASSERT_EQ(::kill(::getpid(), SIGINT), 0);
  ASSERT_EQ(::kill(::getpid(), SIGTERM), 0);
  ASSERT_TRUE(loop->run());
  ASSERT_EQ(got.size(), 3u);
  // Standard signals are dequeued lowest number first.
  EXPECT_EQ(got[0], SIGHUP);
  EXPECT_EQ(got[1], SIGINT);
  EXPECT_EQ(got[2], SIGTERM);
  EXPECT_EQ(sender, ::getpid());
}

TEST(EventLoop, DestructionRestoresTheSignalMask) {
  sigset_t before;
  ASSERT_EQ(::pthread_sigmask(SIG_BLOCK, nullptr, &before), 0);
  ASSERT_EQ(sigismember(&before, SIGUSR2), 0);
  {
    auto loop = make_loop();
    ASSERT_TRUE(loop->watch_signals({SIGUSR2}, [](const SignalEvent&) {}));
    sigset_t during;
    ::pthread_sigmask(SIG_BLOCK, nullptr, &during);
    EXPECT_EQ(sigismember(&during, SIGUSR2), 1);
    ASSERT_EQ(::kill(::getpid(), SIGUSR2), 0);  // left pending: drained by the destructor
  }
  sigset_t after;
  ::pthread_sigmask(SIG_BLOCK, nullptr, &after);
  EXPECT_EQ(sigismember(&after, SIGUSR2), 0);
}

TEST(EventLoop, StopFromAnotherThreadWakesABlockedRun) {
  auto loop = make_loop();
  std::thread t([&] {
    std::this_thread::sleep_for(30ms);
    loop->stop();
  });
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_TRUE(loop->run());
  t.join();
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 2s);
  EXPECT_FALSE(loop->stopped());  // reset, so run() can be called again
}

TEST(EventLoop, DeferredWorkRunsAfterTheTurnsCallbacks) {
  auto loop = make_loop();
  Pipe p;
  std::vector<int> order;
  ASSERT_TRUE(loop->watch(p.r.get(), Interest::read, [&](IoEvents) {
    char c;
    ASSERT_EQ(::read(p.r.get(), &c, 1), 1);
    loop->defer([&] { order.push_back(2); });
    order.push_back(1);
  }));
  ASSERT_EQ(::write(p.w.get(), "x", 1), 1);
  ASSERT_TRUE(loop->run_once(1000ms));
  EXPECT_EQ(order, (std::vector<int>{1, 2}));
}

}  // namespace
}  // namespace nightsky
