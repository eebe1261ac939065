#include "nightsky/protocol/crc16.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <string_view>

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

}  // namespace
}  // namespace nightsky::nsp
