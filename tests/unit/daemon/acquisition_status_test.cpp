// acquisition_status(): the status reply's `acquisition` block from a RequestEngine driven with
// a fake port (a real LinkTracker fed with what is "written", as request_engine_test.cpp) and a
// SilenceMonitor, on a hand-moved monotonic clock.
#include <gtest/gtest.h>

#include <vector>

#include "nightsky/daemon/operator_warnings.hpp"
#include "nightsky/daemon/request_engine.hpp"
#include "nightsky/protocol/link_tracker.hpp"
#include "nightsky/protocol/nsp.hpp"

namespace nightsky {
namespace {

using namespace std::chrono_literals;

struct AcquisitionStatusPort final : RequestPort {
  nsp::ProtocolConfig cfg;
  nsp::LinkTracker link{cfg, [](const nsp::LinkOutcome&) {}};
  std::int64_t now_ns = 1'797'620'400'000'000'000;
  IoResult<UtcNs> send_request(std::span<const std::uint8_t> wire) override {
    link.on_tx(UtcNs{now_ns}, wire);
    return UtcNs{now_ns};
  }
  bool reply_pending() const override { return link.request_pending(); }
};

AcquisitionConfig acquisition_config() {
  AcquisitionConfig acq;
  acq.send_init = false;  // PING, then polls every 0.5 s, 1 s timeout
  acq.silence_warning_s = 2.0;
  return acq;
}

class AcquisitionStatusTest : public ::testing::Test {
 protected:
  void advance(std::chrono::nanoseconds d) {
    now_ += d;
    port_.now_ns += d.count();
  }
  StatusAcquisition status() const { return acquisition_status(engine_, silence_, acq_, now_); }

  AcquisitionConfig acq_ = acquisition_config();
  AcquisitionStatusPort port_;
  RequestEngine engine_{acq_, port_.cfg};
  SilenceMonitor silence_{2s, SilenceMonitor::kStallGap};
  MonoTime now_{std::chrono::seconds(1000)};
};

TEST_F(AcquisitionStatusTest, TheBlockFollowsTheEngineAndTheSilenceMonitor) {
  StatusAcquisition a = status();  // the port never opened
  EXPECT_EQ(a.phase, "stopped");
  EXPECT_DOUBLE_EQ(a.poll_interval_s, 0.5);
  EXPECT_DOUBLE_EQ(a.silence_warning_s, 2.0);
  EXPECT_EQ(a.polls_sent, 0u);
  EXPECT_FALSE(a.last_reply_latency_s);
  EXPECT_FALSE(a.last_reply_age_s);
  EXPECT_FALSE(a.tracker_silent_s);

  engine_.start(now_);
  silence_.start(0, now_);
  engine_.service(now_, port_);  // the PING
  advance(20ms);
  port_.link.on_rx(UtcNs{port_.now_ns}, nsp::make_ping_reply(port_.cfg, "ST-16RT2 test"));
  engine_.service(now_, port_);  // answered: the grid starts with the first poll
  (void)silence_.update(1, now_);
  a = status();
  EXPECT_EQ(a.phase, "polling");
  EXPECT_EQ(a.requests_sent, 2u);
  EXPECT_EQ(a.polls_sent, 1u);
  ASSERT_TRUE(a.last_reply_latency_s);
  EXPECT_NEAR(*a.last_reply_latency_s, 0.020, 1e-12);
  ASSERT_TRUE(a.last_reply_age_s);
  EXPECT_EQ(*a.last_reply_age_s, 0.0);
  ASSERT_TRUE(a.tracker_silent_s);
  EXPECT_EQ(*a.tracker_silent_s, 0.0);

  advance(1100ms);  // poll 1 unanswered past its timeout; its successor slot was missed
  engine_.service(now_, port_);
  (void)silence_.update(1, now_);
  advance(1000ms);  // 2.1 s without a reply: warned about
  (void)silence_.update(1, now_);
  a = status();
  EXPECT_EQ(a.polls_sent, 2u);
  EXPECT_EQ(a.requests_sent, 3u);
  EXPECT_EQ(a.slots_missed, 1u);
  EXPECT_EQ(a.timeouts_waited, 1u);
  EXPECT_EQ(a.send_errors, 0u);
  EXPECT_NEAR(*a.last_reply_latency_s, 0.020, 1e-12);
  EXPECT_NEAR(*a.last_reply_age_s, 2.1, 1e-9);
  EXPECT_NEAR(*a.tracker_silent_s, 2.1, 1e-9);
  EXPECT_TRUE(a.tracker_silent);
  EXPECT_EQ(a.silence_warnings, 1u);
  EXPECT_EQ(a.host_stalls, 0u);
  EXPECT_EQ(a.longest_host_stall_s, 0.0);

  advance(6s);  // the daemon did not run
  (void)silence_.update(1, now_);
  a = status();
  EXPECT_EQ(a.host_stalls, 1u);
  EXPECT_DOUBLE_EQ(a.longest_host_stall_s, 6.0);

  engine_.stop();  // the port closed
  silence_.stop();
  a = status();
  EXPECT_EQ(a.phase, "stopped");
  EXPECT_FALSE(a.tracker_silent_s);
  EXPECT_FALSE(a.tracker_silent);
  EXPECT_EQ(a.polls_sent, 2u);  // counters are kept
  EXPECT_EQ(a.silence_warnings, 1u);
  ASSERT_TRUE(a.last_reply_age_s);
  EXPECT_NEAR(*a.last_reply_age_s, 8.1, 1e-9);
}

}  // namespace
}  // namespace nightsky
