#include "nightsky/protocol/nsp.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

#include "nightsky/protocol/slip.hpp"

namespace nightsky::nsp {
namespace {

using Bytes = std::vector<std::uint8_t>;

/// The single unescaped frame in wire (test helper).
Bytes unslip(const Bytes& wire) {
  SlipDecoder d(4096);
  std::vector<Bytes> frames;
  d.feed(
      wire, [&](std::span<const std::uint8_t> f) { frames.emplace_back(f.begin(), f.end()); },
      [](SlipError) { ADD_FAILURE() << "framing error"; });
  EXPECT_EQ(frames.size(), 1U);
  return frames.empty() ? Bytes{} : frames[0];
}

TEST(Nsp, WorkedExampleCombinationRequest) {
  // st16-protocol.md "Worked example", byte for byte.
  const ProtocolConfig cfg;  // host 0x11, tracker 0x0E
  const Message m = make_combination_request(cfg, 0x2F, 0x00001F);
  EXPECT_EQ(m.dst, 0x0E);
  EXPECT_EQ(m.src, 0x11);
  EXPECT_EQ(m.mcf, 0x92);
  EXPECT_EQ(m.data, (Bytes{0x2F, 0x1F, 0x00, 0x00}));
  EXPECT_EQ(encode_message(m),
            (Bytes{0xC0, 0x0E, 0x11, 0x92, 0x2F, 0x1F, 0x00, 0x00, 0x50, 0x69, 0xC0}));
  // The defaults of ProtocolConfig are the same request.
  EXPECT_EQ(encode_message(make_combination_request(cfg)), encode_message(m));
}

TEST(Nsp, SelectionSendsOnlyLowThreeBytes) {
  const Message m = make_combination_request(ProtocolConfig{}, 0x2F, 0xAB12345F);
  EXPECT_EQ(m.data, (Bytes{0x2F, 0x5F, 0x34, 0x12}));
}

TEST(Nsp, PingAndInitRequests) {
  const ProtocolConfig cfg;
  EXPECT_EQ(encode_message(make_ping_request(cfg)),
            (Bytes{0xC0, 0x0E, 0x11, 0x80, 0x69, 0x21, 0xC0}));
  EXPECT_EQ(encode_message(make_init_request(cfg, 0x00002000)),
            (Bytes{0xC0, 0x0E, 0x11, 0x81, 0x00, 0x20, 0x00, 0x00, 0x1F, 0x31, 0xC0}));
  EXPECT_EQ(encode_message(make_init_request(cfg)), encode_message(make_init_request(cfg, 0x2000)));
}

TEST(Nsp, ConfiguredAddressesAreUsed) {
  ProtocolConfig cfg;
  cfg.host_address = 0x01;
  cfg.tracker_address = 0x22;
  const Message m = make_ping_request(cfg);
  EXPECT_EQ(m.dst, 0x22);
  EXPECT_EQ(m.src, 0x01);
}

TEST(Nsp, ParseWorkedExample) {
  const Bytes frame = {0x0E, 0x11, 0x92, 0x2F, 0x1F, 0x00, 0x00, 0x50, 0x69};
  const auto m = parse_message(frame, 2048);
  ASSERT_TRUE(m);
  EXPECT_EQ(m->dst, 0x0E);
  EXPECT_EQ(m->src, 0x11);
  EXPECT_EQ(m->mcf, 0x92);
  EXPECT_EQ(m->data, (Bytes{0x2F, 0x1F, 0x00, 0x00}));
  const auto v = parse_message_view(frame, 2048);
  ASSERT_TRUE(v);
  EXPECT_EQ(v->data.data(), frame.data() + 3);  // a view, no copy
}

TEST(Nsp, ParseErrors) {
  EXPECT_EQ(parse_message(Bytes{}, 2048).error(), ParseError::too_short);
  EXPECT_EQ(parse_message(Bytes{0x0E, 0x11, 0x80, 0x69}, 2048).error(), ParseError::too_short);
  EXPECT_TRUE(parse_message(Bytes{0x0E, 0x11, 0x80, 0x69, 0x21}, 2048));  // PING, no data
  EXPECT_EQ(parse_message(Bytes{0x0E, 0x11, 0x80, 0x69, 0x22}, 2048).error(),
            ParseError::crc_mismatch);
  EXPECT_EQ(parse_message(Bytes{0x0E, 0x11, 0x80, 0x21, 0x69}, 2048).error(),
            ParseError::crc_mismatch);  // CRC byte order matters: little-endian
  // data of 4 bytes with max 3: oversize, whatever the CRC.
  const Bytes frame = {0x0E, 0x11, 0x92, 0x2F, 0x1F, 0x00, 0x00, 0x50, 0x69};
  EXPECT_EQ(parse_message(frame, 3).error(), ParseError::oversize);
  EXPECT_TRUE(parse_message(frame, 4));
  EXPECT_EQ(to_string(ParseError::crc_mismatch), "crc_mismatch");
}

TEST(Nsp, McfHelpers) {
  EXPECT_EQ(make_mcf(kCmdCombination, true), 0x92);
  EXPECT_EQ(make_mcf(kCmdCombination, true, true), 0xB2);
  EXPECT_EQ(make_mcf(kCmdCombination, false, true), 0x32);
  EXPECT_EQ(make_mcf(0xFF, false), 0x1F);  // the command is masked to 5 bits
  EXPECT_EQ(mcf_command(0xB2), 0x12);
  EXPECT_TRUE(mcf_poll(0x92));
  EXPECT_FALSE(mcf_poll(0x32));
  EXPECT_TRUE(mcf_ack(0xB2));
  EXPECT_FALSE(mcf_ack(0x92));
  EXPECT_TRUE(mcf_b(0x40));
  EXPECT_FALSE(mcf_b(0xB2));
}

TEST(Nsp, RepliesForTheSimulator) {
  const ProtocolConfig cfg;
  EXPECT_EQ(make_init_reply(cfg), (Bytes{0xC0, 0x11, 0x0E, 0xA1, 0xE9, 0xC8, 0xC0}));
  EXPECT_EQ(make_ping_reply(cfg, "ST16"),
            (Bytes{0xC0, 0x11, 0x0E, 0xA0, 0x53, 0x54, 0x31, 0x36, 0x63, 0x61, 0xC0}));
  const auto nack = parse_message(unslip(make_init_reply(cfg, false)), 2048);
  ASSERT_TRUE(nack);
  EXPECT_EQ(nack->mcf, 0x81);
}

TEST(Nsp, CrcBytesThatNeedEscaping) {
  // data 0x40 gives CRC 0x21DB: its low byte 0xDB is escaped on the wire.
  const Message m{0x11, 0x0E, 0xA0, {0x40}};
  const Bytes wire = encode_message(m);
  EXPECT_EQ(wire, (Bytes{0xC0, 0x11, 0x0E, 0xA0, 0x40, 0xDB, 0xDD, 0x21, 0xC0}));
  const auto back = parse_message(unslip(wire), 2048);
  ASSERT_TRUE(back);
  EXPECT_EQ(back->data, (Bytes{0x40}));
}

TEST(Nsp, RoundTripDataWithSpecialBytes) {
  Message m{0x11, 0x0E, 0xB2, {}};
  for (int i = 0; i < 256; ++i) m.data.push_back(static_cast<std::uint8_t>(i));
  const auto back = parse_message(unslip(encode_message(m)), 2048);
  ASSERT_TRUE(back);
  EXPECT_EQ(back->dst, m.dst);
  EXPECT_EQ(back->src, m.src);
  EXPECT_EQ(back->mcf, m.mcf);
  EXPECT_EQ(back->data, m.data);
  EXPECT_EQ(max_message_bytes(2048), 2053U);
}

}  // namespace
}  // namespace nightsky::nsp
