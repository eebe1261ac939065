// The simulated tracker as each candidate reading (issue 20, docs/protocol.md): READ_RESULT with
// COSMOS's layout returns the stored result and echoes 0x0D, a GO byte can be refused, a slow
// INIT leaves early requests unanswered, and the image base moves the chunk offsets.
#include <gtest/gtest.h>

#include "nightsky/protocol/link_tracker.hpp"
#include "nightsky/protocol/nsp.hpp"
#include "nightsky/sim/responder.hpp"

namespace nightsky::sim {
namespace {

constexpr std::int64_t kT0 = 1'797'620'400'000'000'000;

struct Host {
  nsp::ProtocolConfig cfg;
  std::vector<nsp::LinkOutcome> out;
  nsp::LinkTracker link;
  explicit Host(nsp::ProtocolConfig c)
      : cfg(c), link(cfg, [this](const nsp::LinkOutcome& o) { out.push_back(o); }) {}
  /// Sends m at t, feeds the responder's reply back.
  void exchange(TrackerResponder& r, const nsp::Message& m, std::int64_t t) {
    link.on_tx(UtcNs{t}, nsp::encode_message(m));
    const Reply reply = r.respond(UtcNs{t}, m);
    for (const auto& f : reply.frames) link.on_rx(UtcNs{t + 1000}, f);
  }
};

TEST(ResponderVariant, ReadResultReturnsTheStoredResultAndEchoes0x0D) {
  SkyConfig sky;
  TrackerResponder r(sky, FaultModel{}, nsp::ProtocolConfig{});
  Host h{nsp::ProtocolConfig{}};
  // Nothing stored yet: NACK.
  h.exchange(r, nsp::make_read_result_request(h.cfg, 0, 0x48), kT0);
  ASSERT_EQ(h.out.size(), 1U);
  EXPECT_EQ(h.out[0].reason, Rejection::nack);
  h.exchange(r, nsp::make_combination_request(h.cfg), kT0 + 1'000'000);
  ASSERT_EQ(h.out.size(), 2U);
  ASSERT_EQ(h.out[1].kind, nsp::LinkOutcome::Kind::solution);
  // Later, READ_RESULT gives that same result back (not a new one), echoing 0x0D (the link
  // tracker takes a reply only with the request's command code).
  h.exchange(r, nsp::make_read_result_request(h.cfg, 0, 0x48), kT0 + 600'000'000);
  ASSERT_EQ(h.out.size(), 3U);
  ASSERT_EQ(h.out[2].kind, nsp::LinkOutcome::Kind::solution);
  EXPECT_EQ(h.out[2].command, nsp::kCmdReadResult);
  EXPECT_EQ(h.out[2].solution, h.out[1].solution);
}

TEST(ResponderVariant, RefusedGoFlagsAreNackedOthersAnswered) {
  SkyConfig sky;
  TrackerVariant v;
  v.nack_go_flags = {0x2F};
  TrackerResponder r(sky, FaultModel{}, nsp::ProtocolConfig{}, "ST-16RT2 test", v);
  Host h{nsp::ProtocolConfig{}};
  h.exchange(r, nsp::make_combination_request(h.cfg, 0x2F, 0x1F), kT0);
  h.exchange(r, nsp::make_combination_request(h.cfg, 0x0B, 0x1F), kT0 + 1'000'000);
  ASSERT_EQ(h.out.size(), 2U);
  EXPECT_EQ(h.out[0].reason, Rejection::nack);
  EXPECT_EQ(h.out[1].kind, nsp::LinkOutcome::Kind::solution);
}

TEST(ResponderVariant, SlowInitLeavesEarlyRequestsUnanswered) {
  SkyConfig sky;
  TrackerVariant v;
  v.init_boot_ms = 20.0;
  TrackerResponder r(sky, FaultModel{}, nsp::ProtocolConfig{}, "ST-16RT2 test", v);
  const nsp::ProtocolConfig cfg;
  EXPECT_EQ(r.respond(UtcNs{kT0}, nsp::make_init_request(cfg)).frames.size(), 1U);
  EXPECT_TRUE(r.respond(UtcNs{kT0 + 19'000'000}, nsp::make_ping_request(cfg)).frames.empty());
  EXPECT_EQ(r.respond(UtcNs{kT0 + 21'000'000}, nsp::make_ping_request(cfg)).frames.size(), 1U);
}

TEST(ResponderVariant, ImageBaseShiftIsReadOnlyWithTheSameBase) {
  SkyConfig sky;
  TrackerVariant v;
  v.image_base_offset = -2;
  TrackerResponder r(sky, FaultModel{}, nsp::ProtocolConfig{}, "ST-16RT2 test", v);
  nsp::ProtocolConfig right;
  right.image_base_offset = -2;
  Host wrong{nsp::ProtocolConfig{}}, good{right};
  wrong.exchange(r, nsp::make_combination_request(wrong.cfg), kT0);
  wrong.link.finish();
  good.exchange(r, nsp::make_combination_request(good.cfg), kT0 + 1'000'000);
  ASSERT_EQ(wrong.out.size(), 1U);
  EXPECT_NE(wrong.out[0].kind, nsp::LinkOutcome::Kind::solution);
  ASSERT_EQ(good.out.size(), 1U);
  EXPECT_EQ(good.out[0].kind, nsp::LinkOutcome::Kind::solution);
  EXPECT_EQ(good.out[0].solution.sequence, 2U);
}

}  // namespace
}  // namespace nightsky::sim
