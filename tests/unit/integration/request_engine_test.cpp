// RequestEngine with a fake port (a real LinkTracker fed with what is "written") and a fake
// monotonic clock: start-up sequence, the poll grid, timeouts, NACK, late replies, a reply to
// an old request.
#include "nightsky/daemon/request_engine.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include "nightsky/protocol/link_tracker.hpp"
#include "nightsky/protocol/nsp.hpp"
#include "nightsky/sim/responder.hpp"

namespace nightsky {
namespace {

using namespace std::chrono_literals;

constexpr std::int64_t kT0 = 1'797'620'400'000'000'000;  // a night in December 2026

struct FakePort final : RequestPort {
  nsp::ProtocolConfig cfg;
  std::vector<nsp::LinkOutcome> outcomes;
  nsp::LinkTracker link{cfg, [this](const nsp::LinkOutcome& o) { outcomes.push_back(o); }};
  std::vector<std::vector<std::uint8_t>> sent;
  std::int64_t now_ns = kT0;
  bool fail = false;

  IoResult<UtcNs> send_request(std::span<const std::uint8_t> wire) override {
    if (fail) return Unexpected{IoError{5, "write: EIO"}};
    sent.emplace_back(wire.begin(), wire.end());
    link.on_tx(UtcNs{now_ns}, wire);
    return UtcNs{now_ns};
  }
  bool reply_pending() const override { return link.request_pending(); }
  void rx(const std::vector<std::uint8_t>& bytes) { link.on_rx(UtcNs{now_ns}, bytes); }
  std::uint8_t last_command() const {
    return static_cast<std::uint8_t>(sent.back().at(3) & nsp::kMcfCommandMask);
  }
  std::size_t count(nsp::LinkOutcome::Kind k, Rejection r = Rejection::timeout) const {
    std::size_t n = 0;
    for (const auto& o : outcomes) {
      if (o.kind == k && (k != nsp::LinkOutcome::Kind::rejected || o.reason == r)) ++n;
    }
    return n;
  }
};

class RequestEngineTest : public ::testing::Test {
 protected:
  AcquisitionConfig acq;  // 0.5 s period, 1 s timeout, INIT on
  FakePort port;
  MonoTime now{std::chrono::seconds(1000)};
  sim::SkyConfig sky;
  sim::TrackerResponder responder{sky, sim::FaultModel{}, port.cfg};

  void advance(std::chrono::nanoseconds d) {
    now += d;
    port.now_ns += d.count();
  }
  std::vector<std::uint8_t> solution_reply() {
    auto r = responder.respond(UtcNs{port.now_ns}, nsp::make_combination_request(port.cfg));
    std::vector<std::uint8_t> all;
    for (const auto& f : r.frames) all.insert(all.end(), f.begin(), f.end());
    return all;
  }
  std::vector<std::uint8_t> nack_reply() {
    return nsp::make_reply(port.cfg, nsp::kCmdCombination, false, true, {});
  }
  /// Runs INIT and PING with immediate replies; leaves the engine polling with nothing sent.
  void start_up(RequestEngine& e) {
    e.start(now);
    e.service(now, port);
    ASSERT_EQ(port.last_command(), nsp::kCmdInit);
    port.rx(nsp::make_init_reply(port.cfg));
    e.service(now, port);
    ASSERT_EQ(port.last_command(), nsp::kCmdInit);  // the PING waits init_to_ping_delay_ms
    advance(10ms);
    e.service(now, port);
    ASSERT_EQ(port.last_command(), nsp::kCmdPing);
    port.rx(nsp::make_ping_reply(port.cfg, "ST-16RT2 test"));
    e.service(now, port);
    ASSERT_EQ(e.phase(), RequestEngine::Phase::polling);
  }
};

/// The UTC time tags of the first `polls` COMBINATION requests of an engine on the UTC-aligned
/// grid ([acquisition] align_to_utc), its own fake port and clocks: UTC starts at utc_start_ns,
/// the monotonic clock at mono_start; every request answered 20 ms later. After the poll with
/// index step_after, the UTC clock steps by step_ns (the monotonic one does not).
std::vector<std::int64_t> aligned_polls(AcquisitionConfig acq, std::int64_t utc_start_ns,
                                        MonoTime mono, int polls, int step_after = -1,
                                        std::int64_t step_ns = 0) {
  acq.align_to_utc = true;
  FakePort q;
  q.now_ns = utc_start_ns;
  sim::SkyConfig sky;
  sim::TrackerResponder responder{sky, sim::FaultModel{}, q.cfg};
  RequestEngine e(acq, q.cfg);
  e.set_utc_clock([&q] { return UtcNs{q.now_ns}; });
  const auto advance = [&](std::chrono::nanoseconds d) {
    mono += d;
    q.now_ns += d.count();
  };
  e.start(mono);
  e.service(mono, q);
  q.rx(nsp::make_init_reply(q.cfg));
  e.service(mono, q);
  advance(10ms);
  e.service(mono, q);
  q.rx(nsp::make_ping_reply(q.cfg, "ST-16RT2 test"));
  e.service(mono, q);
  std::vector<std::int64_t> t;
  while (static_cast<int>(t.size()) < polls) {
    const auto wake = e.next_wakeup();
    if (!wake) break;
    advance(*wake - mono);
    const std::size_t before = q.sent.size();
    e.service(mono, q);
    if (q.sent.size() == before) continue;
    EXPECT_EQ(q.last_command(), nsp::kCmdCombination);
    t.push_back(q.now_ns);
    advance(20ms);
    auto r = responder.respond(UtcNs{q.now_ns}, nsp::make_combination_request(q.cfg));
    for (const auto& f : r.frames) q.rx(f);
    e.service(mono, q);
    if (static_cast<int>(t.size()) - 1 == step_after) q.now_ns += step_ns;
  }
  EXPECT_EQ(e.counters().polls_sent, t.size());
  return t;
}

TEST_F(RequestEngineTest, AlignedGridPollsAtWholeMultiplesOfThePeriodInUtc) {
  // UTC and the monotonic clock at an arbitrary phase to each other and to the grid.
  const std::int64_t start = kT0 + 123'456'789;
  const auto t = aligned_polls(acq, start, now, 20);
  ASSERT_EQ(t.size(), 20u);
  // The first slot is the first multiple of 0.5 s after the PING's reply (10 ms after start).
  EXPECT_EQ(t.front(), kT0 + 500'000'000);
  for (std::size_t i = 0; i < t.size(); ++i) {
    EXPECT_EQ(t[i] % 500'000'000, 0) << i;
    if (i) {
      EXPECT_EQ(t[i] - t[i - 1], 500'000'000) << i;
    }
  }
  // A period that does not divide a second: multiples of 0.3 s since the POSIX epoch.
  AcquisitionConfig odd = acq;
  odd.poll_interval_s = 0.3;
  for (const std::int64_t x : aligned_polls(odd, start, now, 10)) EXPECT_EQ(x % 300'000'000, 0);
}

TEST_F(RequestEngineTest, TwoDaemonsStartedApartPollAtTheSameUtcInstants) {
  // Started 2.25 s apart in UTC, with unrelated monotonic clocks: the same instants.
  const auto a = aligned_polls(acq, kT0 + 123'456'789, MonoTime{std::chrono::seconds(1000)}, 20);
  const auto b =
      aligned_polls(acq, kT0 + 2'377'000'001, MonoTime{std::chrono::seconds(777'777)}, 16);
  ASSERT_EQ(a.size(), 20u);
  ASSERT_EQ(b.size(), 16u);
  std::size_t common = 0;
  for (const std::int64_t x : b) common += std::count(a.begin(), a.end(), x);
  EXPECT_EQ(b.front(), kT0 + 2'500'000'000);
  EXPECT_EQ(common, 16u);  // every one of b's (kT0 + 2.5 s ... 10 s) is one of a's (0.5 ... 10 s)
  // Unaligned (the built-in default), the two grids keep their start phases.
  EXPECT_FALSE(AcquisitionConfig{}.align_to_utc);
}

TEST_F(RequestEngineTest, AlignedGridFollowsAClockStepWithinOneSlot) {
  for (const std::int64_t step :
       {std::int64_t{200'000'000}, std::int64_t{-300'000'000}, std::int64_t{3'700'000'000}}) {
    const auto t = aligned_polls(acq, kT0 + 123'456'789, now, 14, 5, step);
    ASSERT_EQ(t.size(), 14u) << step;
    for (std::size_t i = 0; i < t.size(); ++i) {
      // The slot after the step was scheduled before it (off the grid by the step); from the
      // next one on, every request is on the grid again.
      if (i != 6) {
        EXPECT_EQ(t[i] % 500'000'000, 0) << step << " " << i;
      }
      // Never two requests less than half a period apart (a backward step repeats no slot
      // early); a forward step skips the slots it jumped over.
      if (i) {
        EXPECT_GT(t[i] - t[i - 1], step < 0 ? 0 : 250'000'000) << step << " " << i;
      }
    }
  }
}

TEST_F(RequestEngineTest, PingWaitsTheConfiguredDelayAfterTheInitReply) {
  port.cfg.init_to_ping_delay_ms = 25.0;
  RequestEngine e(acq, port.cfg);
  e.start(now);
  e.service(now, port);
  ASSERT_EQ(port.last_command(), nsp::kCmdInit);
  advance(3ms);
  port.rx(nsp::make_init_reply(port.cfg));
  e.service(now, port);
  ASSERT_TRUE(e.next_wakeup());
  EXPECT_EQ(*e.next_wakeup() - now, 25ms);
  advance(24ms);
  e.service(now, port);
  EXPECT_EQ(port.sent.size(), 1u);  // not yet
  advance(1ms);
  e.service(now, port);
  ASSERT_EQ(port.sent.size(), 2u);
  EXPECT_EQ(port.last_command(), nsp::kCmdPing);
  // An INIT that times out is waited after as well (the timeout, then the delay).
  RequestEngine f(acq, port.cfg);
  FakePort silent;
  silent.cfg = port.cfg;
  f.start(now);
  f.service(now, silent);
  advance(1s);  // the reply timeout
  silent.now_ns = port.now_ns;
  f.service(now, silent);
  EXPECT_EQ(silent.sent.size(), 1u);
  EXPECT_EQ(*f.next_wakeup() - now, 25ms);
}

TEST_F(RequestEngineTest, StartsWithInitThenPingThenPollsOnTheGrid) {
  RequestEngine e(acq, port.cfg);
  EXPECT_FALSE(e.next_wakeup());
  start_up(e);
  // The first COMBINATION goes out right after the PING reply.
  ASSERT_EQ(port.sent.size(), 3u);
  EXPECT_EQ(port.last_command(), nsp::kCmdCombination);
  for (int i = 0; i < 10; ++i) {
    advance(100ms);
    port.rx(solution_reply());
    e.service(now, port);
    EXPECT_FALSE(e.in_flight());
    ASSERT_TRUE(e.next_wakeup());
    const auto wake = *e.next_wakeup();
    EXPECT_EQ(wake - now, 400ms);
    advance(wake - now);
    e.service(now, port);
    EXPECT_TRUE(e.in_flight());
  }
  EXPECT_EQ(e.counters().polls_sent, 11u);
  EXPECT_EQ(e.counters().slots_missed, 0u);
  EXPECT_EQ(port.count(nsp::LinkOutcome::Kind::solution), 10u);
  ASSERT_TRUE(e.last_reply_latency());
  EXPECT_EQ(*e.last_reply_latency(), 100ms);
}

TEST_F(RequestEngineTest, IdentifySendsAPingInTheNextSlotThenPollsOnANewGrid) {
  RequestEngine e(acq, port.cfg);
  start_up(e);
  advance(100ms);
  port.rx(solution_reply());
  e.service(now, port);
  e.identify();
  ASSERT_TRUE(e.next_wakeup());
  EXPECT_EQ(*e.next_wakeup() - now, 400ms);  // the next slot, as for a poll
  advance(399ms);
  e.service(now, port);
  EXPECT_EQ(port.sent.size(), 3u);  // nothing before the slot
  advance(1ms);
  e.service(now, port);
  ASSERT_EQ(port.sent.size(), 4u);
  EXPECT_EQ(port.last_command(), nsp::kCmdPing);  // instead of the COMBINATION of that slot
  advance(30ms);
  port.rx(nsp::make_ping_reply(port.cfg, "ST-16RT2 test"));
  e.service(now, port);
  ASSERT_EQ(port.sent.size(), 5u);  // the grid starts again at the PING's reply
  EXPECT_EQ(port.last_command(), nsp::kCmdCombination);
  EXPECT_EQ(port.count(nsp::LinkOutcome::Kind::ping_reply), 2u);
  EXPECT_EQ(e.counters().polls_sent, 2u);
  EXPECT_EQ(e.counters().slots_missed, 0u);
  // Before polling (after a reconnect the PING comes anyway) it changes nothing.
  RequestEngine f(acq, port.cfg);
  f.start(now);
  f.identify();
  EXPECT_EQ(f.phase(), RequestEngine::Phase::init);
}

TEST_F(RequestEngineTest, WithoutInitStartsWithPing) {
  acq.send_init = false;
  RequestEngine e(acq, port.cfg);
  e.start(now);
  e.service(now, port);
  EXPECT_EQ(port.last_command(), nsp::kCmdPing);
}

TEST_F(RequestEngineTest, UnansweredStartupRequestTimesOutAndMovesOn) {
  RequestEngine e(acq, port.cfg);
  e.start(now);
  e.service(now, port);
  EXPECT_EQ(*e.next_wakeup() - now, 1s);
  advance(999ms);
  e.service(now, port);
  EXPECT_EQ(port.sent.size(), 1u);
  advance(1ms);
  e.service(now, port);
  EXPECT_EQ(port.sent.size(), 1u);  // the INIT timed out: init_to_ping_delay_ms before the PING
  EXPECT_EQ(e.counters().timeouts, 1u);
  advance(10ms);
  e.service(now, port);
  EXPECT_EQ(port.last_command(), nsp::kCmdPing);
}

TEST_F(RequestEngineTest, TimeoutMissesOneSlotAndIsCountedByTheTrackerAtTheNextRequest) {
  RequestEngine e(acq, port.cfg);
  start_up(e);  // COMBINATION #1 in flight at t = 0
  advance(500ms);
  e.service(now, port);  // slot at 0.5 s: still waiting (within the 1 s timeout)
  EXPECT_EQ(e.counters().slots_missed, 1u);
  EXPECT_EQ(*e.next_wakeup() - now, 500ms);
  EXPECT_EQ(port.count(nsp::LinkOutcome::Kind::rejected, Rejection::timeout), 0u);
  advance(500ms);
  e.service(now, port);  // t = 1 s: timeout reached and slot 2 due: give up, send #2
  EXPECT_EQ(e.counters().timeouts, 1u);
  EXPECT_EQ(e.counters().polls_sent, 2u);
  EXPECT_EQ(port.count(nsp::LinkOutcome::Kind::rejected, Rejection::timeout), 1u);
}

TEST_F(RequestEngineTest, NackClosesTheRequestAndTheNextSlotIsServed) {
  RequestEngine e(acq, port.cfg);
  start_up(e);
  advance(50ms);
  port.rx(nack_reply());
  e.service(now, port);
  EXPECT_FALSE(e.in_flight());
  EXPECT_EQ(port.count(nsp::LinkOutcome::Kind::rejected, Rejection::nack), 1u);
  advance(450ms);
  e.service(now, port);
  EXPECT_EQ(e.counters().polls_sent, 2u);
  EXPECT_EQ(e.counters().slots_missed, 0u);
  EXPECT_EQ(e.counters().replies, 3u);  // INIT, PING, the NACK
}

TEST_F(RequestEngineTest, LateReplyWithinTimeoutCompletesButCostsTheSlot) {
  RequestEngine e(acq, port.cfg);
  start_up(e);
  advance(700ms);  // slot at 0.5 s passed; the engine was not called (no byte came)
  port.rx(solution_reply());
  e.service(now, port);
  // The reply completed; the 0.5 s slot passed 200 ms ago (< half a period): served now.
  EXPECT_EQ(port.count(nsp::LinkOutcome::Kind::solution), 1u);
  EXPECT_EQ(e.counters().polls_sent, 2u);
  EXPECT_EQ(e.counters().slots_missed, 0u);
}

TEST_F(RequestEngineTest, LoopLateByMoreThanHalfAPeriodSkipsTheSlot) {
  RequestEngine e(acq, port.cfg);
  start_up(e);
  advance(100ms);
  port.rx(solution_reply());
  e.service(now, port);
  advance(1200ms);  // t = 1.3 s: slots 0.5 and 1.0 passed; 1.0 is 300 ms late (> 250 ms)
  e.service(now, port);
  EXPECT_EQ(e.counters().slots_missed, 2u);
  EXPECT_EQ(e.counters().polls_sent, 1u);
  EXPECT_EQ(*e.next_wakeup() - now, 200ms);  // the 1.5 s slot
  advance(200ms);
  e.service(now, port);
  EXPECT_EQ(e.counters().polls_sent, 2u);
}

TEST_F(RequestEngineTest, ReplyToAnOldRequestAfterItsTimeoutIsAStrayFrame) {
  RequestEngine e(acq, port.cfg);
  start_up(e);
  const auto old_reply = solution_reply();
  advance(1s);
  e.service(now, port);  // #1 given up, #2 sent
  // The tracker's answer to #1 would be indistinguishable (same command code), so the old
  // request is represented by a PING reply arriving now: it answers nothing pending.
  port.rx(nsp::make_ping_reply(port.cfg, "late"));
  EXPECT_TRUE(port.reply_pending());
  EXPECT_GE(port.link.counters().stray_frames, 1u);
  port.rx(old_reply);  // and a COMBINATION reply completes the pending #2 (documented limit)
  e.service(now, port);
  EXPECT_FALSE(e.in_flight());
  EXPECT_EQ(port.count(nsp::LinkOutcome::Kind::solution), 1u);
  EXPECT_EQ(port.count(nsp::LinkOutcome::Kind::rejected, Rejection::timeout), 1u);
}

TEST_F(RequestEngineTest, SendFailureIsCountedAndRetriedAfterStart) {
  RequestEngine e(acq, port.cfg);
  port.fail = true;
  e.start(now);
  e.service(now, port);
  EXPECT_EQ(e.counters().send_errors, 1u);
  ASSERT_TRUE(e.last_send_error());
  EXPECT_EQ(*e.next_wakeup() - now, 500ms);
  e.stop();
  EXPECT_FALSE(e.next_wakeup());
  port.fail = false;
  e.start(now);
  e.service(now, port);
  EXPECT_EQ(port.last_command(), nsp::kCmdInit);
  EXPECT_EQ(e.counters().starts, 2u);
}

}  // namespace
}  // namespace nightsky
