#include "nightsky/protocol/slip.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <random>
#include <vector>

namespace nightsky::nsp {
namespace {

using Bytes = std::vector<std::uint8_t>;

/// Collects what a decoder delivers, in order: frames as bytes, errors as tagged entries.
struct Collector final : SlipSink {
  std::vector<Bytes> frames;
  std::vector<SlipError> errors;
  std::vector<int> order;  ///< 0 = frame, 1 = error
  void on_frame(std::span<const std::uint8_t> f) override {
    frames.emplace_back(f.begin(), f.end());
    order.push_back(0);
  }
  void on_error(SlipError e) override {
    errors.push_back(e);
    order.push_back(1);
  }
};

TEST(Slip, EncodePlain) {
  EXPECT_EQ(slip_encode(Bytes{0x01, 0x02, 0x03}), (Bytes{0xC0, 0x01, 0x02, 0x03, 0xC0}));
}

TEST(Slip, EncodeEscapesFendAndFesc) {
  EXPECT_EQ(slip_encode(Bytes{0x01, 0xC0, 0xDB, 0x02}),
            (Bytes{0xC0, 0x01, 0xDB, 0xDC, 0xDB, 0xDD, 0x02, 0xC0}));
  EXPECT_EQ(slip_encode(Bytes{0xDB, 0xDC}), (Bytes{0xC0, 0xDB, 0xDD, 0xDC, 0xC0}));
}

TEST(Slip, EncodeEmpty) {
  EXPECT_EQ(slip_encode(Bytes{}), (Bytes{0xC0, 0xC0}));
}

TEST(SlipDecoder, DecodesEscapes) {
  SlipDecoder d(64);
  Collector c;
  d.feed(Bytes{0xC0, 0x01, 0xDB, 0xDC, 0xDB, 0xDD, 0x02, 0xC0}, c);
  ASSERT_EQ(c.frames.size(), 1U);
  EXPECT_EQ(c.frames[0], (Bytes{0x01, 0xC0, 0xDB, 0x02}));
  EXPECT_TRUE(c.errors.empty());
  EXPECT_EQ(d.counters().frames, 1U);
  EXPECT_EQ(d.counters().bytes, 8U);
}

TEST(SlipDecoder, EmptyFramesIgnored) {
  SlipDecoder d(64);
  Collector c;
  d.feed(Bytes{0xC0, 0xC0, 0xC0, 0x05, 0xC0, 0xC0}, c);
  ASSERT_EQ(c.frames.size(), 1U);
  EXPECT_EQ(c.frames[0], (Bytes{0x05}));
  EXPECT_TRUE(c.errors.empty());
}

TEST(SlipDecoder, BadEscapeDropsFrameUntilNextFend) {
  SlipDecoder d(64);
  Collector c;
  d.feed(Bytes{0xC0, 0x01, 0xDB, 0x05, 0x02, 0xC0, 0xAA, 0xC0}, c);
  ASSERT_EQ(c.errors.size(), 1U);
  EXPECT_EQ(c.errors[0], SlipError::bad_escape);
  ASSERT_EQ(c.frames.size(), 1U);
  EXPECT_EQ(c.frames[0], (Bytes{0xAA}));
  EXPECT_EQ(d.counters().bad_escapes, 1U);
}

TEST(SlipDecoder, BadEscapeFollowedByFendStartsNextFrame) {
  SlipDecoder d(64);
  Collector c;
  d.feed(Bytes{0xC0, 0x01, 0xDB, 0xC0, 0x07, 0xC0}, c);
  ASSERT_EQ(c.errors.size(), 1U);
  EXPECT_EQ(c.errors[0], SlipError::bad_escape);
  ASSERT_EQ(c.frames.size(), 1U);
  EXPECT_EQ(c.frames[0], (Bytes{0x07}));
}

TEST(SlipDecoder, JunkBeforeFirstFendIsOneEventPerRun) {
  SlipDecoder d(64);
  Collector c;
  EXPECT_FALSE(d.synchronised());
  d.feed(Bytes{0x11, 0x22}, c);
  d.feed(Bytes{0x33}, c);
  d.feed(Bytes{0x44, 0xC0, 0x09, 0xC0}, c);
  ASSERT_EQ(c.errors.size(), 1U);
  EXPECT_EQ(c.errors[0], SlipError::junk);
  EXPECT_EQ(d.counters().junk_runs, 1U);
  ASSERT_EQ(c.frames.size(), 1U);
  EXPECT_EQ(c.frames[0], (Bytes{0x09}));
  EXPECT_TRUE(d.synchronised());
  // After reset the stream starts over: a new run of junk is a new event.
  d.reset();
  d.feed(Bytes{0x55, 0xC0}, c);
  EXPECT_EQ(d.counters().junk_runs, 2U);
}

TEST(SlipDecoder, BytesBetweenFramesAreAFrame) {
  // After the first FEND, SLIP cannot tell junk from a frame: it is delivered (and rejected by
  // the NSP parser as too short / bad CRC, a link event).
  SlipDecoder d(64);
  Collector c;
  d.feed(Bytes{0xC0, 0x01, 0xC0, 0x55, 0x66, 0xC0, 0x02, 0xC0}, c);
  ASSERT_EQ(c.frames.size(), 3U);
  EXPECT_EQ(c.frames[1], (Bytes{0x55, 0x66}));
  EXPECT_TRUE(c.errors.empty());
}

TEST(SlipDecoder, OversizeFrameDroppedAndCounted) {
  SlipDecoder d(8);
  Collector c;
  Bytes wire = {0xC0};
  for (int i = 0; i < 9; ++i) wire.push_back(static_cast<std::uint8_t>(i));
  wire.push_back(0xC0);
  // Exactly at the limit is fine.
  for (int i = 0; i < 8; ++i) wire.push_back(static_cast<std::uint8_t>(0x10 + i));
  wire.push_back(0xC0);
  d.feed(wire, c);
  ASSERT_EQ(c.errors.size(), 1U);
  EXPECT_EQ(c.errors[0], SlipError::oversize);
  ASSERT_EQ(c.frames.size(), 1U);
  EXPECT_EQ(c.frames[0].size(), 8U);
  EXPECT_EQ(c.frames[0][0], 0x10);
  EXPECT_EQ(d.counters().oversize, 1U);
}

TEST(SlipDecoder, OversizeByEscapedByte) {
  SlipDecoder d(4);
  Collector c;
  d.feed(Bytes{0xC0, 1, 2, 3, 4, 0xDB, 0xDC, 5, 6, 0xC0, 0x0A, 0xC0}, c);
  ASSERT_EQ(c.errors.size(), 1U);
  EXPECT_EQ(c.errors[0], SlipError::oversize);
  ASSERT_EQ(c.frames.size(), 1U);
  EXPECT_EQ(c.frames[0], (Bytes{0x0A}));
}

Bytes two_frames_wire() {
  Bytes w = slip_encode(Bytes{0x0E, 0x11, 0xC0, 0xDB, 0x92, 0x00});
  const Bytes b = slip_encode(Bytes{0xDB, 0xDB, 0x01});
  w.insert(w.end(), b.begin(), b.end());
  return w;
}

TEST(SlipDecoder, SplitAtEveryBoundary) {
  const Bytes wire = two_frames_wire();
  const std::vector<Bytes> expected = {{0x0E, 0x11, 0xC0, 0xDB, 0x92, 0x00}, {0xDB, 0xDB, 0x01}};
  for (std::size_t cut = 0; cut <= wire.size(); ++cut) {
    SlipDecoder d(64);
    Collector c;
    d.feed(std::span(wire).first(cut), c);
    d.feed(std::span(wire).subspan(cut), c);
    EXPECT_EQ(c.frames, expected) << "cut " << cut;
    EXPECT_TRUE(c.errors.empty()) << "cut " << cut;
  }
  // Every pair of cuts (three pieces), and one byte per feed.
  for (std::size_t a = 0; a <= wire.size(); ++a) {
    for (std::size_t b = a; b <= wire.size(); ++b) {
      SlipDecoder d(64);
      Collector c;
      d.feed(std::span(wire).first(a), c);
      d.feed(std::span(wire).subspan(a, b - a), c);
      d.feed(std::span(wire).subspan(b), c);
      ASSERT_EQ(c.frames, expected) << "cuts " << a << "," << b;
    }
  }
  SlipDecoder d(64);
  Collector c;
  for (std::uint8_t byte : wire) d.feed(std::span(&byte, 1), c);
  EXPECT_EQ(c.frames, expected);
}

TEST(SlipDecoder, PartialFrameReported) {
  SlipDecoder d(64);
  Collector c;
  d.feed(Bytes{0xC0, 0x01}, c);
  EXPECT_TRUE(d.has_partial_frame());
  EXPECT_EQ(d.partial_bytes(), 1U);
  d.feed(Bytes{0xC0}, c);
  EXPECT_FALSE(d.has_partial_frame());
  d.feed(Bytes{0xDB}, c);  // a lone FESC is an unfinished frame too
  EXPECT_TRUE(d.has_partial_frame());
}

TEST(SlipDecoder, RecoversAfterOneMegabyteOfNoiseWithBoundedMemory) {
  constexpr std::size_t kMax = 2048 + 5;
  SlipDecoder d(kMax);
  Collector c;
  std::mt19937 rng(12345);
  std::uniform_int_distribution<int> byte(0, 255);
  Bytes noise(1 << 20);
  for (auto& b : noise) b = static_cast<std::uint8_t>(byte(rng));
  for (std::size_t at = 0; at < noise.size(); at += 4096) {
    d.feed(std::span(noise).subspan(at, std::min<std::size_t>(4096, noise.size() - at)), c);
    ASSERT_LE(d.partial_bytes(), kMax);
    c.frames.clear();  // keep the test's own memory small too
  }
  const Bytes good = {0x11, 0x0E, 0xB2, 0x00, 0x00, 0xAB};
  d.feed(slip_encode(good), c);
  ASSERT_FALSE(c.frames.empty());
  EXPECT_EQ(c.frames.back(), good);
  EXPECT_EQ(d.counters().bytes, noise.size() + good.size() + 2);
}

TEST(SlipDecoder, NoiseWithoutAnyFendIsOneJunkRunOrOneOversize) {
  SlipDecoder d(64);
  Collector c;
  const Bytes noise(1 << 20, 0x55);
  d.feed(noise, c);  // before the first FEND: one junk run
  EXPECT_EQ(c.errors, std::vector<SlipError>{SlipError::junk});
  d.feed(Bytes{0xC0}, c);
  d.feed(noise, c);  // inside a frame: one oversize, then discarded until a FEND
  EXPECT_EQ(c.errors, (std::vector<SlipError>{SlipError::junk, SlipError::oversize}));
  EXPECT_LE(d.partial_bytes(), 64U);
  d.feed(Bytes{0xC0, 0x42, 0xC0}, c);
  ASSERT_EQ(c.frames.size(), 1U);
  EXPECT_EQ(c.frames[0], (Bytes{0x42}));
}

TEST(SlipDecoder, LambdaSink) {
  SlipDecoder d(64);
  int frames = 0;
  int errors = 0;
  d.feed(
      Bytes{0x01, 0xC0, 0x02, 0xC0}, [&](std::span<const std::uint8_t>) { ++frames; },
      [&](SlipError) { ++errors; });
  EXPECT_EQ(frames, 1);
  EXPECT_EQ(errors, 1);
}

}  // namespace
}  // namespace nightsky::nsp
