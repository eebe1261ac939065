#include "nightsky/protocol/combination.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <vector>

#include "nightsky/protocol/nsp.hpp"
#include "nightsky/protocol/slip.hpp"

namespace nightsky::nsp {
namespace {

using Bytes = std::vector<std::uint8_t>;

TrackerSolution sample_solution() {
  TrackerSolution s;
  s.sequence = 0x01020304;
  s.return_code = 0x5F;
  s.q_raw = {0.5, -0.5, 0.5, 0.5};
  s.omega_rad_s = {7.0e-5, -1.5e-5, 2.0e-6};
  s.epoch_s = 12345.678;
  s.hw = HardwareTelemetry{-123, 4567, 0xDEADBEEF};
  return s;
}

MessageView parse_wire(const Bytes& wire, Bytes& storage) {
  SlipDecoder d(4096);
  d.feed(
      wire, [&](std::span<const std::uint8_t> f) { storage.assign(f.begin(), f.end()); },
      [](SlipError) { ADD_FAILURE(); });
  auto m = parse_message_view(storage, 2048);
  EXPECT_TRUE(m);
  return m ? *m : MessageView{};
}

TEST(Combination, ImageSizes) {
  EXPECT_EQ(kKnownResultImageBytes, 0x5CU);
  EXPECT_EQ(result_image_bytes(0x01F), 0x48U);
  EXPECT_EQ(result_image_bytes(0x03F), 0x5CU);
  EXPECT_EQ(result_image_bytes(0x001), 0x04U);
  EXPECT_EQ(result_image_bytes(0x000), 0U);
  EXPECT_EQ(result_image_bytes(0x040), 0U);  // statistics: offset unknown
}

TEST(Combination, EncodeImageLayout) {
  const Bytes image = encode_result_image(sample_solution(), 0x03F);
  ASSERT_EQ(image.size(), 0x5CU);
  EXPECT_EQ((Bytes(image.begin(), image.begin() + 8)),
            (Bytes{0x04, 0x03, 0x02, 0x01, 0x5F, 0x00, 0x00, 0x00}));
  // q[0] = 0.5 = 0x3FE0000000000000, little-endian at 0x08.
  EXPECT_EQ((Bytes(image.begin() + 0x08, image.begin() + 0x10)),
            (Bytes{0, 0, 0, 0, 0, 0, 0xE0, 0x3F}));
  // q[1] = -0.5 = 0xBFE0000000000000 at 0x10.
  EXPECT_EQ(image[0x17], 0xBF);
  // Detector temperature -123 = 0xFF85 at 0x48 + 0x0C, processor 4567 = 0x11D7 at +0x0E,
  // status at +0x10.
  EXPECT_EQ(image[0x54], 0x85);
  EXPECT_EQ(image[0x55], 0xFF);
  EXPECT_EQ(image[0x56], 0xD7);
  EXPECT_EQ(image[0x57], 0x11);
  EXPECT_EQ((Bytes(image.begin() + 0x58, image.begin() + 0x5C)), (Bytes{0xEF, 0xBE, 0xAD, 0xDE}));
}

TEST(Combination, ParseImageRoundTrip) {
  const TrackerSolution s = sample_solution();
  const auto back = parse_result_image(encode_result_image(s, 0x03F), 0x03F);
  ASSERT_TRUE(back);
  EXPECT_EQ(*back, s);
  // Without hardware telemetry selected, hw is absent.
  const auto no_hw = parse_result_image(encode_result_image(s, 0x01F), 0x01F);
  ASSERT_TRUE(no_hw);
  EXPECT_FALSE(no_hw->hw.has_value());
  EXPECT_EQ(no_hw->q_raw, s.q_raw);
  EXPECT_EQ(no_hw->epoch_s, 12345.678);
  // Unselected fields read as zero.
  const auto q_only = parse_result_image(encode_result_image(s, kSelQuaternion), kSelQuaternion);
  ASSERT_TRUE(q_only);
  EXPECT_EQ(q_only->sequence, 0U);
  EXPECT_EQ(q_only->q_raw, s.q_raw);
  // Too short for the selection.
  EXPECT_FALSE(parse_result_image(Bytes(0x47, 0), 0x01F).has_value());
}

TEST(Combination, ReplyFramesSplitAndFlagged) {
  const ProtocolConfig cfg;
  const auto frames = make_combination_reply_frames(cfg, sample_solution(), 0x01F, 16, true);
  ASSERT_EQ(frames.size(), 5U);  // 72 image bytes in chunks of 16: 16,16,16,16,8
  Bytes storage;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const MessageView m = parse_wire(frames[i], storage);
    EXPECT_EQ(m.dst, 0x11);
    EXPECT_EQ(m.src, 0x0E);
    EXPECT_EQ(mcf_command(m.mcf), kCmdCombination);
    EXPECT_TRUE(mcf_ack(m.mcf));
    EXPECT_EQ(mcf_poll(m.mcf), i + 1 == frames.size()) << i;
    ASSERT_GE(m.data.size(), 2U);
    EXPECT_EQ(m.data[0] | (m.data[1] << 8), static_cast<int>(16 * i));
    EXPECT_EQ(m.data.size(), 2U + (i < 4 ? 16U : 8U));
  }
  // One frame when the chunk is large.
  EXPECT_EQ(make_combination_reply_frames(cfg, sample_solution(), 0x03F, 4096, true).size(), 1U);
  // The first frame of the worked reply starts with MCF 0x32 (A, no P) then offset 0.
  const MessageView first = parse_wire(frames[0], storage);
  EXPECT_EQ(first.mcf, 0x32);
}

TEST(Combination, SparseSelectionSendsOnlySelectedRanges) {
  const ProtocolConfig cfg;
  // sequence (0x00..0x04) and epoch (0x40..0x48): two separate chunks.
  const auto frames =
      make_combination_reply_frames(cfg, sample_solution(), kSelSequence | kSelEpoch, 64, true);
  ASSERT_EQ(frames.size(), 2U);
  Bytes storage;
  MessageView m = parse_wire(frames[0], storage);
  EXPECT_EQ(m.data.size(), 2U + 4U);
  m = parse_wire(frames[1], storage);
  EXPECT_EQ(m.data[0], 0x40);
  EXPECT_EQ(m.data.size(), 2U + 8U);
}

TEST(Combination, NackReplyIsOneFrameWithoutData) {
  const ProtocolConfig cfg;
  const auto frames = make_combination_reply_frames(cfg, sample_solution(), 0x01F, 16, false);
  ASSERT_EQ(frames.size(), 1U);
  EXPECT_EQ(frames[0], (Bytes{0xC0, 0x11, 0x0E, 0x92, 0xF1, 0xCB, 0xC0}));
}

/// Data of each reply frame (offset + bytes) and its P bit.
std::vector<std::pair<Bytes, bool>> chunks_of(const std::vector<Bytes>& frames) {
  std::vector<std::pair<Bytes, bool>> out;
  Bytes storage;
  for (const Bytes& f : frames) {
    const MessageView m = parse_wire(f, storage);
    out.emplace_back(Bytes(m.data.begin(), m.data.end()), mcf_poll(m.mcf));
  }
  return out;
}

TEST(Combination, AssemblerInOrder) {
  const auto chunks = chunks_of(
      make_combination_reply_frames(ProtocolConfig{}, sample_solution(), 0x03F, 20, true));
  ResultAssembler a(0x03F);
  for (std::size_t i = 0; i < chunks.size(); ++i) {
    EXPECT_FALSE(a.complete());
    EXPECT_EQ(a.add_chunk(chunks[i].first, chunks[i].second),
              ResultAssembler::ChunkStatus::accepted);
  }
  EXPECT_TRUE(a.complete());
  EXPECT_EQ(a.chunks(), chunks.size());
  EXPECT_EQ(parse_result_image(a.image(), a.selection()), sample_solution());
}

TEST(Combination, AssemblerOutOfOrderNeedsFinalAndCoverage) {
  auto chunks = chunks_of(
      make_combination_reply_frames(ProtocolConfig{}, sample_solution(), 0x01F, 16, true));
  std::reverse(chunks.begin(), chunks.end());  // the P frame first
  ResultAssembler a(0x01F);
  a.add_chunk(chunks[0].first, chunks[0].second);
  EXPECT_TRUE(a.final_seen());
  EXPECT_FALSE(a.fields_covered());
  EXPECT_FALSE(a.complete());
  for (std::size_t i = 1; i < chunks.size(); ++i) {
    EXPECT_FALSE(a.complete()) << i;
    a.add_chunk(chunks[i].first, chunks[i].second);
  }
  EXPECT_TRUE(a.complete());
  const auto s = parse_result_image(a.image(), 0x01F);
  ASSERT_TRUE(s);
  EXPECT_EQ(s->sequence, 0x01020304U);
  EXPECT_EQ(s->q_raw, sample_solution().q_raw);
}

Bytes chunk_of(const Bytes& image, std::size_t off, std::size_t n) {
  Bytes c(2 + n);
  c[0] = static_cast<std::uint8_t>(off);
  c[1] = static_cast<std::uint8_t>(off >> 8);
  std::copy_n(image.begin() + static_cast<std::ptrdiff_t>(off), n, c.begin() + 2);
  return c;
}

TEST(Combination, AssemblerOverlappingChunksLaterWins) {
  const Bytes image = encode_result_image(sample_solution(), 0x01F);
  ResultAssembler a(0x01F);
  Bytes stale = chunk_of(image, 0, 40);
  stale[2] = 0x99;  // image byte 0 (sequence LSB) corrupted in the first copy
  a.add_chunk(stale, false);
  a.add_chunk(chunk_of(image, 32, 40), true);  // 32..72, overlapping 32..40
  EXPECT_TRUE(a.complete());
  EXPECT_EQ(parse_result_image(a.image(), 0x01F)->sequence, 0x01020399U);
  a.add_chunk(chunk_of(image, 0, 8), true);  // a later chunk overwrites
  EXPECT_EQ(parse_result_image(a.image(), 0x01F)->sequence, 0x01020304U);
  EXPECT_EQ(parse_result_image(a.image(), 0x01F)->q_raw, sample_solution().q_raw);
}

TEST(Combination, AssemblerFinalWithMissingFieldIsIncomplete) {
  const Bytes image = encode_result_image(sample_solution(), 0x01F);
  ResultAssembler a(0x01F);
  a.add_chunk(chunk_of(image, 0, 0x40), true);  // epoch (0x40..0x48) missing
  EXPECT_TRUE(a.final_seen());
  EXPECT_FALSE(a.complete());
  a.add_chunk(chunk_of(image, 0x40, 7), false);  // one byte short
  EXPECT_FALSE(a.complete());
  a.add_chunk(chunk_of(image, 0x47, 1), false);
  EXPECT_TRUE(a.complete());
}

TEST(Combination, AssemblerIgnoresBytesBeyondKnownFields) {
  ResultAssembler a(0x01F | kSelStatistics);
  // A chunk at 0x100 (statistics, offset not public) and one straddling the known end.
  Bytes far = {0x00, 0x01, 1, 2, 3};
  EXPECT_EQ(a.add_chunk(far, false), ResultAssembler::ChunkStatus::accepted);
  Bytes straddle = {0x58, 0x00};
  straddle.insert(straddle.end(), 16, 0xAB);
  EXPECT_EQ(a.add_chunk(straddle, false), ResultAssembler::ChunkStatus::accepted);
  EXPECT_EQ(a.image().size(), kKnownResultImageBytes);
  EXPECT_EQ(a.image()[0x5B], 0xAB);
  const Bytes image = encode_result_image(sample_solution(), 0x01F);
  a.add_chunk(chunk_of(image, 0, 0x48), true);
  EXPECT_TRUE(a.complete());  // the unknown statistics bit does not block completion
}

TEST(Combination, AssemblerMalformedChunkAndReset) {
  ResultAssembler a(0x01F);
  EXPECT_EQ(a.add_chunk(Bytes{0x00}, true), ResultAssembler::ChunkStatus::malformed);
  EXPECT_FALSE(a.final_seen());
  EXPECT_EQ(a.chunks(), 0U);
  const Bytes image = encode_result_image(sample_solution(), 0x01F);
  a.add_chunk(chunk_of(image, 0, 0x48), true);
  EXPECT_TRUE(a.complete());
  a.reset(0x003);
  EXPECT_FALSE(a.complete());
  EXPECT_EQ(a.selection(), 0x003U);
  EXPECT_EQ(a.image()[0], 0);
  // An empty selection is complete as soon as the final frame arrives.
  a.reset(0);
  a.add_chunk(Bytes{0x00, 0x00}, true);
  EXPECT_TRUE(a.complete());
}

}  // namespace
}  // namespace nightsky::nsp
