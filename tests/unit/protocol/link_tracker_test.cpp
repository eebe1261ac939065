#include "nightsky/protocol/link_tracker.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <random>
#include <vector>

#include "nightsky/protocol/nsp.hpp"

namespace nightsky::nsp {
namespace {

using Bytes = std::vector<std::uint8_t>;
using Kind = LinkOutcome::Kind;

constexpr std::int64_t kT0 = 1797620400001250304;  ///< capture-format.md example time
constexpr std::int64_t kMs = 1'000'000;

Bytes join(const std::vector<Bytes>& parts) {
  Bytes out;
  for (const Bytes& p : parts) out.insert(out.end(), p.begin(), p.end());
  return out;
}

TrackerSolution solution(std::uint32_t seq) {
  TrackerSolution s;
  s.sequence = seq;
  s.return_code = 0x5F;
  s.q_raw = {0.6, 0.0, 0.8, 0.0};
  s.omega_rad_s = {7.2921e-5, 0.0, 0.0};
  s.epoch_s = 1000.0 + seq;
  return s;
}

class LinkTrackerTest : public ::testing::Test {
 protected:
  LinkTrackerTest() { cfg.latency_ns = 250; }

  LinkTracker& lt() {
    if (!tracker_) {
      tracker_.emplace(cfg, [this](const LinkOutcome& o) { out.push_back(o); });
    }
    return *tracker_;
  }
  void tx(std::int64_t t, const Bytes& b) { lt().on_tx(UtcNs{t}, b); }
  void rx(std::int64_t t, const Bytes& b) { lt().on_rx(UtcNs{t}, b); }

  Bytes comb_req() const { return encode_message(make_combination_request(cfg)); }
  Bytes reply(std::uint32_t seq, std::size_t chunk = 24) const {
    return join(make_combination_reply_frames(cfg, solution(seq), cfg.selection, chunk, true));
  }
  Bytes nack() const {
    return join(make_combination_reply_frames(cfg, solution(0), cfg.selection, 24, false));
  }

  ProtocolConfig cfg;
  std::vector<LinkOutcome> out;

 private:
  std::optional<LinkTracker> tracker_;
};

TEST_F(LinkTrackerTest, CompleteMultiFrameReplyIsASolution) {
  tx(kT0, comb_req());
  EXPECT_TRUE(lt().request_pending());
  EXPECT_EQ(lt().pending_t_request()->ns, kT0 + 250);
  rx(kT0 + 300 * kMs, reply(7));
  ASSERT_EQ(out.size(), 1U);
  EXPECT_EQ(out[0].kind, Kind::solution);
  EXPECT_EQ(out[0].t_request.ns, kT0 + 250);  // tx time + latency
  EXPECT_EQ(out[0].t_closed.ns, kT0 + 300 * kMs);
  EXPECT_EQ(out[0].command, kCmdCombination);
  EXPECT_EQ(out[0].solution, solution(7));
  EXPECT_FALSE(lt().request_pending());
  const LinkCounters& c = lt().counters();
  EXPECT_EQ(c.requests, 1U);
  EXPECT_EQ(c.sample_requests, 1U);
  EXPECT_EQ(c.replies, 1U);
  EXPECT_EQ(c.frames_ok, 3U);  // 72 bytes in chunks of 24
  EXPECT_EQ(c.bad_frames, 0U);
  EXPECT_EQ(c.solutions, 1U);
  EXPECT_EQ(c.bytes_tx, 11U);
  EXPECT_EQ(c.bytes_rx, reply(7).size());
  lt().finish();
  EXPECT_EQ(out.size(), 1U);  // nothing pending: finish() adds nothing
}

TEST_F(LinkTrackerTest, ReplySplitAtEveryByteBoundary) {
  const Bytes r = reply(3, 20);
  for (std::size_t cut = 0; cut <= r.size(); ++cut) {
    LinkTracker t(cfg, [this](const LinkOutcome& o) { out.push_back(o); });
    out.clear();
    t.on_tx(UtcNs{kT0}, comb_req());
    t.on_rx(UtcNs{kT0 + 1}, std::span(r).first(cut));
    t.on_rx(UtcNs{kT0 + 2}, std::span(r).subspan(cut));
    ASSERT_EQ(out.size(), 1U) << cut;
    EXPECT_EQ(out[0].kind, Kind::solution) << cut;
    EXPECT_EQ(out[0].solution, solution(3)) << cut;
    EXPECT_EQ(t.counters().bad_frames, 0U) << cut;
  }
}

TEST_F(LinkTrackerTest, NackClosesAsNack) {
  tx(kT0, comb_req());
  rx(kT0 + 5 * kMs, nack());
  ASSERT_EQ(out.size(), 1U);
  EXPECT_EQ(out[0].kind, Kind::rejected);
  EXPECT_EQ(out[0].reason, Rejection::nack);
  EXPECT_EQ(out[0].t_request.ns, kT0 + 250);
  EXPECT_FALSE(lt().request_pending());
  EXPECT_EQ(lt().counters().nacks, 1U);
  EXPECT_EQ(lt().counters().bad_frames, 0U);
}

TEST_F(LinkTrackerTest, UnansweredRequestIsTimeoutAtNextRequestAndAtFinish) {
  tx(kT0, comb_req());
  EXPECT_TRUE(out.empty());
  tx(kT0 + 500 * kMs, comb_req());
  ASSERT_EQ(out.size(), 1U);
  EXPECT_EQ(out[0].kind, Kind::rejected);
  EXPECT_EQ(out[0].reason, Rejection::timeout);
  EXPECT_EQ(out[0].t_request.ns, kT0 + 250);
  EXPECT_EQ(out[0].t_closed.ns, kT0 + 500 * kMs);
  lt().finish();
  ASSERT_EQ(out.size(), 2U);
  EXPECT_EQ(out[1].reason, Rejection::timeout);
  EXPECT_EQ(out[1].t_request.ns, kT0 + 500 * kMs + 250);
  EXPECT_EQ(lt().counters().timeouts, 2U);
  EXPECT_EQ(lt().counters().bad_frames, 0U);
  lt().finish();
  EXPECT_EQ(out.size(), 2U);  // exactly once
}

TEST_F(LinkTrackerTest, CrcFailureWhilePendingMakesItCrc) {
  Bytes bad = reply(4, 100);    // one frame
  bad[bad.size() - 2] ^= 0x01;  // last CRC byte (not special: 0xC0/0xDB never made here)
  tx(kT0, comb_req());
  rx(kT0 + 300 * kMs, bad);
  EXPECT_TRUE(out.empty());
  EXPECT_EQ(lt().counters().crc_errors, 1U);
  EXPECT_EQ(lt().counters().bad_frames, 1U);
  tx(kT0 + 500 * kMs, comb_req());
  ASSERT_EQ(out.size(), 1U);
  EXPECT_EQ(out[0].reason, Rejection::crc);
  // The CRC failure belonged to the first request only: the second times out.
  lt().finish();
  ASSERT_EQ(out.size(), 2U);
  EXPECT_EQ(out[1].reason, Rejection::timeout);
  EXPECT_EQ(lt().counters().crc_rejections, 1U);
  EXPECT_EQ(lt().counters().timeouts, 1U);
}

TEST_F(LinkTrackerTest, CrcFailureThenCompleteReplyIsASolution) {
  Bytes bad = reply(4, 100);
  bad[5] ^= 0x10;
  tx(kT0, comb_req());
  rx(kT0 + 1, bad);
  rx(kT0 + 2, reply(5));
  ASSERT_EQ(out.size(), 1U);
  EXPECT_EQ(out[0].kind, Kind::solution);
  EXPECT_EQ(out[0].solution.sequence, 5U);
  EXPECT_EQ(lt().counters().crc_errors, 1U);
}

TEST_F(LinkTrackerTest, CorruptedFrameOfAMultiFrameReplyIsCrc) {
  auto frames = make_combination_reply_frames(cfg, solution(9), cfg.selection, 24, true);
  frames[1][6] ^= 0x04;
  tx(kT0, comb_req());
  rx(kT0 + 1, join(frames));  // final frame arrives, but the image has a hole
  EXPECT_TRUE(out.empty());
  EXPECT_TRUE(lt().request_pending());
  lt().finish();
  ASSERT_EQ(out.size(), 1U);
  EXPECT_EQ(out[0].reason, Rejection::crc);
  EXPECT_EQ(lt().counters().frames_ok, 2U);
}

TEST_F(LinkTrackerTest, FramingErrorWhilePendingIsCrc) {
  tx(kT0, comb_req());
  rx(kT0 + 1, Bytes{0xC0, 0x11, 0x0E, 0xDB, 0x01, 0xC0});  // bad escape
  lt().finish();
  ASSERT_EQ(out.size(), 1U);
  EXPECT_EQ(out[0].reason, Rejection::crc);
  EXPECT_EQ(lt().counters().framing_errors, 1U);
  EXPECT_EQ(lt().counters().bad_frames, 1U);
}

TEST_F(LinkTrackerTest, ReplyToAnOldRequestIsABadFrame) {
  // A PING goes unanswered; the COMBINATION after it is pending when the late PING reply comes.
  tx(kT0, encode_message(make_ping_request(cfg)));
  tx(kT0 + 100 * kMs, comb_req());
  EXPECT_EQ(lt().counters().unanswered_control, 1U);
  rx(kT0 + 150 * kMs, make_ping_reply(cfg, "ST16RT2"));
  EXPECT_TRUE(out.empty());
  EXPECT_EQ(lt().counters().stray_frames, 1U);
  EXPECT_EQ(lt().counters().bad_frames, 1U);
  EXPECT_TRUE(lt().request_pending());
  rx(kT0 + 400 * kMs, reply(11));
  ASSERT_EQ(out.size(), 1U);
  EXPECT_EQ(out[0].kind, Kind::solution);
  EXPECT_EQ(out[0].t_request.ns, kT0 + 100 * kMs + 250);
  // The same reply again (nothing pending now): a bad frame per frame, no outcome.
  rx(kT0 + 450 * kMs, reply(11));
  EXPECT_EQ(out.size(), 1U);
  EXPECT_EQ(lt().counters().bad_frames, 1U + 3U);
}

TEST_F(LinkTrackerTest, UnsolicitedAndMisaddressedFramesAreBadFrames) {
  rx(kT0, reply(1));  // nothing pending: 3 stray frames
  EXPECT_EQ(lt().counters().stray_frames, 3U);
  tx(kT0 + 1, comb_req());
  ProtocolConfig other = cfg;
  other.tracker_address = 0x0F;  // another device answering
  rx(kT0 + 2, join(make_combination_reply_frames(other, solution(2), cfg.selection, 100, true)));
  EXPECT_EQ(lt().counters().stray_frames, 4U);
  EXPECT_TRUE(lt().request_pending());
  // A reply with another command code (INIT) while a COMBINATION is pending.
  rx(kT0 + 3, make_init_reply(cfg));
  EXPECT_EQ(lt().counters().stray_frames, 5U);
  EXPECT_EQ(lt().counters().bad_frames, 5U);
  rx(kT0 + 4, reply(2));
  ASSERT_EQ(out.size(), 1U);
  EXPECT_EQ(out[0].kind, Kind::solution);
}

TEST_F(LinkTrackerTest, JunkIsALinkEventNotARejection) {
  rx(kT0, Bytes{0x01, 0x02, 0x03});  // before the first FEND: one junk run
  tx(kT0 + 1, comb_req());
  rx(kT0 + 2, Bytes{0x44});  // still the same run
  rx(kT0 + 3, reply(6));
  ASSERT_EQ(out.size(), 1U);
  EXPECT_EQ(out[0].kind, Kind::solution);
  EXPECT_EQ(lt().counters().junk_runs, 1U);
  EXPECT_EQ(lt().counters().bad_frames, 1U);
  // Junk between replies, with nothing pending: a too-short frame and a CRC-failed frame.
  rx(kT0 + 4, Bytes{0xC0, 0x55, 0x66, 0xC0, 0x11, 0x0E, 0xB2, 0x00, 0x00, 0x12, 0x34, 0xC0});
  EXPECT_EQ(lt().counters().parse_errors, 2U);
  EXPECT_EQ(lt().counters().crc_errors, 1U);
  EXPECT_EQ(lt().counters().bad_frames, 3U);
  // Such junk does not taint the next request.
  tx(kT0 + 5, comb_req());
  lt().finish();
  ASSERT_EQ(out.size(), 2U);
  EXPECT_EQ(out[1].reason, Rejection::timeout);
}

TEST_F(LinkTrackerTest, PingAndInitRepliesAreNotSamples) {
  tx(kT0, encode_message(make_init_request(cfg)));
  rx(kT0 + kMs, make_init_reply(cfg));
  tx(kT0 + 20 * kMs, encode_message(make_ping_request(cfg)));
  rx(kT0 + 21 * kMs, make_ping_reply(cfg, "ST-16RT2 fw 1.26"));
  ASSERT_EQ(out.size(), 2U);
  EXPECT_EQ(out[0].kind, Kind::init_reply);
  EXPECT_TRUE(out[0].ack);
  EXPECT_EQ(out[0].command, kCmdInit);
  EXPECT_EQ(out[1].kind, Kind::ping_reply);
  EXPECT_EQ(out[1].ident, "ST-16RT2 fw 1.26");
  EXPECT_EQ(out[1].t_request.ns, kT0 + 20 * kMs + 250);
  EXPECT_EQ(lt().counters().sample_requests, 0U);
  EXPECT_EQ(lt().counters().requests, 2U);
  EXPECT_EQ(lt().counters().replies, 2U);
  // A NACKed INIT is reported with ack = false.
  tx(kT0 + 30 * kMs, encode_message(make_init_request(cfg)));
  rx(kT0 + 31 * kMs, make_init_reply(cfg, false));
  ASSERT_EQ(out.size(), 3U);
  EXPECT_EQ(out[2].kind, Kind::init_reply);
  EXPECT_FALSE(out[2].ack);
  // An unanswered PING produces no outcome.
  tx(kT0 + 40 * kMs, encode_message(make_ping_request(cfg)));
  lt().finish();
  EXPECT_EQ(out.size(), 3U);
  EXPECT_EQ(lt().counters().unanswered_control, 1U);
}

TEST_F(LinkTrackerTest, SeveralRequestsInOneWrite) {
  tx(kT0, join({encode_message(make_init_request(cfg)), encode_message(make_ping_request(cfg))}));
  EXPECT_EQ(lt().counters().requests, 2U);
  EXPECT_EQ(lt().counters().unanswered_control, 1U);  // the INIT, superseded
  rx(kT0 + 1, make_ping_reply(cfg, "x"));
  ASSERT_EQ(out.size(), 1U);
  EXPECT_EQ(out[0].kind, Kind::ping_reply);
  // Two COMBINATIONs in one write: the first is a timeout at once.
  tx(kT0 + 2, join({comb_req(), comb_req()}));
  ASSERT_EQ(out.size(), 2U);
  EXPECT_EQ(out[1].reason, Rejection::timeout);
  rx(kT0 + 3, reply(1));
  ASSERT_EQ(out.size(), 3U);
  EXPECT_EQ(out[2].kind, Kind::solution);
}

TEST_F(LinkTrackerTest, RequestSplitAcrossWritesIsTaggedWhenItCompletes) {
  const Bytes r = comb_req();
  tx(kT0, Bytes(r.begin(), r.begin() + 4));
  EXPECT_FALSE(lt().request_pending());
  tx(kT0 + 7, Bytes(r.begin() + 4, r.end()));
  ASSERT_TRUE(lt().request_pending());
  EXPECT_EQ(lt().pending_t_request()->ns, kT0 + 7 + 250);
}

TEST_F(LinkTrackerTest, HostFramesThatAreNotTrackerRequests) {
  Message to_wheel = make_ping_request(cfg);
  to_wheel.dst = 0x20;  // another device on the bus
  tx(kT0, encode_message(to_wheel));
  EXPECT_EQ(lt().counters().tx_other, 1U);
  EXPECT_EQ(lt().counters().requests, 0U);
  Bytes bad = comb_req();
  bad[8] ^= 0x01;
  tx(kT0 + 1, bad);
  EXPECT_EQ(lt().counters().tx_bad, 1U);
  EXPECT_FALSE(lt().request_pending());
  // P clear: no reply wanted, so no sample; it still supersedes a pending request.
  tx(kT0 + 2, comb_req());
  Message no_poll = make_combination_request(cfg);
  no_poll.mcf = kCmdCombination;
  tx(kT0 + 3, encode_message(no_poll));
  ASSERT_EQ(out.size(), 1U);
  EXPECT_EQ(out[0].reason, Rejection::timeout);
  EXPECT_FALSE(lt().request_pending());
  EXPECT_EQ(lt().counters().sample_requests, 1U);
  EXPECT_EQ(lt().counters().bad_frames, 0U);  // host-side problems are not link events
}

TEST_F(LinkTrackerTest, RequestSelectionDecidesCompleteness) {
  // The request asks for 0x03F (with telemetry): a 0x01F image is not complete.
  tx(kT0, encode_message(make_combination_request(cfg, 0x2F, 0x03F)));
  rx(kT0 + 1, reply(1));
  EXPECT_TRUE(out.empty());
  TrackerSolution s = solution(2);
  s.hw = HardwareTelemetry{-40, 300, 7};
  tx(kT0 + 2, encode_message(make_combination_request(cfg, 0x2F, 0x03F)));
  rx(kT0 + 3, join(make_combination_reply_frames(cfg, s, 0x03F, 30, true)));
  ASSERT_EQ(out.size(), 2U);
  EXPECT_EQ(out[0].reason, Rejection::timeout);
  EXPECT_EQ(out[1].kind, Kind::solution);
  EXPECT_EQ(out[1].solution, s);
}

TEST_F(LinkTrackerTest, ReadResultIsASampleToo) {
  // The agreed layout (docs/protocol.md "READ_RESULT"): u16 LE address, u16 LE length; the reply
  // echoes 0x0D and carries the stored image from that address.
  const Message req = make_read_result_request(cfg, 0, 0x48);
  EXPECT_EQ(req.data, (std::vector<std::uint8_t>{0x00, 0x00, 0x48, 0x00}));
  EXPECT_EQ(req.mcf, 0x8D);
  tx(kT0, encode_message(req));
  const auto image = encode_result_image(solution(3), 0x01F);
  rx(kT0 + 1, join(make_read_result_reply_frames(cfg, image, 0, 0x48, 50)));
  ASSERT_EQ(out.size(), 1U);
  EXPECT_EQ(out[0].kind, Kind::solution);
  EXPECT_EQ(out[0].command, kCmdReadResult);
  EXPECT_EQ(out[0].solution, solution(3));
}

TEST_F(LinkTrackerTest, ReadResultOfPartOfTheImageAsksOnlyForTheFieldsInside) {
  // Address 0x08, 32 bytes: the quaternion only; the reply is complete without sequence etc.
  tx(kT0, encode_message(make_read_result_request(cfg, 0x08, 32)));
  const auto image = encode_result_image(solution(4), 0x01F);
  rx(kT0 + 1, join(make_read_result_reply_frames(cfg, image, 0x08, 32, 2048)));
  ASSERT_EQ(out.size(), 1U);
  EXPECT_EQ(out[0].kind, Kind::solution);
  EXPECT_EQ(out[0].solution.q_raw, solution(4).q_raw);
  EXPECT_EQ(out[0].solution.sequence, 0U);  // not asked for
}

TEST(LinkTrackerImageBase, TheImageBaseMovesEveryChunkAndOnlyTheMatchingReadingDecodes) {
  for (const int tracker_base : kImageBaseCandidates) {
    ProtocolConfig sim;
    sim.image_base_offset = tracker_base;
    TrackerSolution s;
    s.sequence = 7;
    s.return_code = 0x5F;
    s.q_raw = {0.5, 0.5, 0.5, 0.5};
    const auto frames = make_combination_reply_frames(sim, s, 0x01F, 40, true);
    for (const int reading : kImageBaseCandidates) {
      ProtocolConfig host;
      host.image_base_offset = reading;
      std::vector<LinkOutcome> got;
      LinkTracker t(host, [&](const LinkOutcome& o) { got.push_back(o); });
      t.on_tx(UtcNs{1}, encode_message(make_combination_request(host)));
      for (const auto& f : frames) t.on_rx(UtcNs{2}, f);
      t.finish();
      ASSERT_EQ(got.size(), 1U);
      if (reading == tracker_base) {
        EXPECT_EQ(got[0].kind, LinkOutcome::Kind::solution) << tracker_base;
        EXPECT_EQ(got[0].solution, s);
      } else {
        // A wrong base leaves bytes of the image uncovered (or fills it with the wrong ones):
        // never the tracker's solution.
        EXPECT_FALSE(got[0].kind == LinkOutcome::Kind::solution && got[0].solution == s)
            << "tracker " << tracker_base << " read with " << reading;
      }
    }
  }
}

TEST_F(LinkTrackerTest, TruncatedReplyAtFinish) {
  const Bytes r = reply(1, 100);
  tx(kT0, comb_req());
  rx(kT0 + 1, Bytes(r.begin(), r.begin() + 20));
  lt().finish();
  ASSERT_EQ(out.size(), 1U);
  EXPECT_EQ(out[0].reason, Rejection::timeout);
  EXPECT_EQ(lt().counters().truncated_frames, 1U);
  EXPECT_EQ(lt().counters().bad_frames, 1U);
  // After finish() the tracker starts a new stream: the rest of that frame is junk.
  rx(kT0 + 2, Bytes(r.begin() + 20, r.end()));
  EXPECT_EQ(lt().counters().junk_runs, 1U);
  tx(kT0 + 3, comb_req());
  rx(kT0 + 4, r);
  ASSERT_EQ(out.size(), 2U);
  EXPECT_EQ(out[1].kind, Kind::solution);
}

/// A night in miniature: every request's fate chosen at random, its expected outcome recorded,
/// then compared one for one. Checks that each sample is emitted exactly once, in order, with
/// the right reason, whatever the chunking of replies and reads.
TEST_F(LinkTrackerTest, RandomNightEveryRequestExactlyOnce) {
  std::mt19937 rng(2026);
  auto uniform = [&](int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(rng); };
  struct Expect {
    Kind kind;
    Rejection reason;
    std::int64_t t_request;
    std::uint32_t seq;
  };
  std::vector<Expect> expected;
  std::uint64_t expected_bad_min = 0;
  std::int64_t t = kT0;
  auto send_rx = [&](const Bytes& bytes) {
    // Reads return arbitrary pieces.
    std::size_t at = 0;
    while (at < bytes.size()) {
      const std::size_t n =
          std::min<std::size_t>(bytes.size() - at, static_cast<std::size_t>(uniform(1, 40)));
      rx(t += kMs, Bytes(bytes.begin() + static_cast<std::ptrdiff_t>(at),
                         bytes.begin() + static_cast<std::ptrdiff_t>(at + n)));
      at += n;
    }
  };
  for (std::uint32_t i = 0; i < 2000; ++i) {
    t += 500 * kMs;
    const std::int64_t t_req = t;
    tx(t_req, comb_req());
    auto frames = make_combination_reply_frames(cfg, solution(i), cfg.selection,
                                                static_cast<std::size_t>(uniform(8, 80)), true);
    switch (uniform(0, 6)) {
      case 0:  // clean reply
        send_rx(join(frames));
        expected.push_back({Kind::solution, Rejection::timeout, t_req + 250, i});
        break;
      case 1:  // NACK
        send_rx(nack());
        expected.push_back({Kind::rejected, Rejection::nack, t_req + 250, 0});
        break;
      case 2:  // no reply
        expected.push_back({Kind::rejected, Rejection::timeout, t_req + 250, 0});
        break;
      case 3: {  // one bit flipped in one frame (never creating or destroying a FEND/FESC)
        Bytes& f =
            frames[static_cast<std::size_t>(uniform(0, static_cast<int>(frames.size()) - 1))];
        std::size_t k = 0;
        do {
          k = static_cast<std::size_t>(uniform(1, static_cast<int>(f.size()) - 2));
        } while (f[k] == 0xC0 || f[k] == 0xDB || (f[k] ^ 1) == 0xC0 || (f[k] ^ 1) == 0xDB ||
                 (f[k - 1] == 0xDB));
        f[k] ^= 0x01;
        send_rx(join(frames));
        expected.push_back({Kind::rejected, Rejection::crc, t_req + 250, 0});
        ++expected_bad_min;
        break;
      }
      case 4:  // garbage before a good reply
        send_rx(Bytes{0xC0, 0x01, 0x02, 0x03, 0xC0});
        send_rx(join(frames));
        expected.push_back({Kind::solution, Rejection::timeout, t_req + 250, i});
        ++expected_bad_min;
        break;
      case 5:  // good reply, then its final frame again (stray)
        send_rx(join(frames));
        send_rx(frames.back());
        expected.push_back({Kind::solution, Rejection::timeout, t_req + 250, i});
        ++expected_bad_min;
        break;
      case 6:  // garbage and no reply: a corrupted frame was seen, so crc
        send_rx(Bytes{0xC0, 0x11, 0x0E, 0xB2, 0xAA, 0xC0});
        expected.push_back({Kind::rejected, Rejection::crc, t_req + 250, 0});
        ++expected_bad_min;
        break;
    }
  }
  lt().finish();
  ASSERT_EQ(out.size(), expected.size());
  for (std::size_t i = 0; i < out.size(); ++i) {
    ASSERT_EQ(out[i].kind, expected[i].kind) << i;
    ASSERT_EQ(out[i].t_request.ns, expected[i].t_request) << i;
    if (out[i].kind == Kind::rejected) {
      ASSERT_EQ(out[i].reason, expected[i].reason) << i;
    } else {
      ASSERT_EQ(out[i].solution.sequence, expected[i].seq) << i;
    }
  }
  const LinkCounters& c = lt().counters();
  EXPECT_EQ(c.sample_requests, 2000U);
  EXPECT_EQ(c.solutions + c.nacks + c.timeouts + c.crc_rejections, 2000U);
  EXPECT_EQ(c.bad_frames, expected_bad_min);
  EXPECT_EQ(c.bad_frames,
            c.junk_runs + c.framing_errors + c.parse_errors + c.stray_frames + c.truncated_frames);
}

}  // namespace
}  // namespace nightsky::nsp
