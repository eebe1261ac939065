#include "nightsky/protocol/crc16.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <string_view>
#include <vector>

namespace nightsky::nsp {
namespace {

std::span<const std::uint8_t> bytes_of(std::string_view s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

TEST(Crc16, CatalogueCheckValue) {
  // CRC-16/MCRF4XX check value (st16-protocol.md "Message").
  EXPECT_EQ(crc16_mcrf4xx(bytes_of("123456789")), 0x6F91);
}

TEST(Crc16, EmptyInputIsInitialValue) {
  EXPECT_EQ(crc16_mcrf4xx({}), 0xFFFF);
}

TEST(Crc16, WorkedExampleCombinationRequest) {
  // st16-protocol.md "Worked example": CRC 0x6950 over dst, src, MCF, data.
  const std::array<std::uint8_t, 7> m = {0x0E, 0x11, 0x92, 0x2F, 0x1F, 0x00, 0x00};
  EXPECT_EQ(crc16_mcrf4xx(m), 0x6950);
}

TEST(Crc16, IncrementalEqualsWhole) {
  const std::string_view s = "123456789";
  for (std::size_t cut = 0; cut <= s.size(); ++cut) {
    const std::uint16_t head = crc16_mcrf4xx(bytes_of(s.substr(0, cut)));
    EXPECT_EQ(crc16_update(head, bytes_of(s.substr(cut))), 0x6F91) << "cut " << cut;
  }
}

TEST(Crc16, SingleBytes) {
  // Reference values from the bitwise algorithm (poly 0x8408 reflected, init 0xFFFF).
  const std::array<std::uint8_t, 1> zero = {0x00};
  const std::array<std::uint8_t, 1> ff = {0xFF};
  EXPECT_EQ(crc16_mcrf4xx(zero), 0x0F87);
  EXPECT_EQ(crc16_mcrf4xx(ff), 0x00FF);
}

TEST(Crc16, FoldingEqualsTheTablesForEveryLengthAndStart) {
  // crc16_update folds long inputs with carry-less multiplication (where the CPU has it); it
  // must agree with the table-driven code bit for bit, at every length around the 16-byte
  // blocks and the threshold, from any register, on any alignment.
  std::vector<std::uint8_t> buf(1100);
  std::uint32_t x = 2463534242U;
  for (auto& b : buf) {
    x ^= x << 13;
    x ^= x >> 17;
    x ^= x << 5;
    b = static_cast<std::uint8_t>(x >> 11);
  }
  std::size_t checked = 0;
  for (std::size_t len = 0; len <= 1024; ++len) {
    for (const std::uint16_t init : {std::uint16_t{0xFFFF}, std::uint16_t{0}, std::uint16_t{0x1D0F},
                                     static_cast<std::uint16_t>(len * 40503U)}) {
      const std::size_t off = len % 13;
      const std::span<const std::uint8_t> s(buf.data() + off, len);
      ASSERT_EQ(crc16_update(init, s), crc16_update_tables(init, s))
          << "length " << len << ", start " << init << ", offset " << off;
      ++checked;
    }
  }
  EXPECT_EQ(checked, 1025U * 4U);
  // A frame with its own CRC appended checks to zero residue either way (a real NSP frame).
  std::vector<std::uint8_t> frame(buf.begin(), buf.begin() + 126);
  const std::uint16_t c = crc16_mcrf4xx(frame);
  frame.push_back(static_cast<std::uint8_t>(c & 0xFF));
  frame.push_back(static_cast<std::uint8_t>(c >> 8));
  EXPECT_EQ(crc16_mcrf4xx(frame), 0);
  EXPECT_EQ(crc16_update_tables(kCrc16Init, frame), 0);
}

}  // namespace
}  // namespace nightsky::nsp
