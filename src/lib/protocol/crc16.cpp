#include "nightsky/protocol/crc16.hpp"

#include <array>

namespace nightsky::nsp {
namespace {

// Byte-at-a-time table for the reflected polynomial: the register shifts right, so entry i is
// the register after shifting byte i through eight steps of the bitwise algorithm.
constexpr std::uint16_t kPolyReflected = 0x8408;

constexpr std::array<std::uint16_t, 256> make_table() {
  std::array<std::uint16_t, 256> t{};
  for (unsigned i = 0; i < 256; ++i) {
    unsigned r = i;
    for (int bit = 0; bit < 8; ++bit) r = (r & 1U) != 0 ? (r >> 1) ^ kPolyReflected : r >> 1;
    t[i] = static_cast<std::uint16_t>(r);
  }
  return t;
}

constexpr std::array<std::uint16_t, 256> kTable = make_table();

}  // namespace

std::uint16_t crc16_update(std::uint16_t crc, std::span<const std::uint8_t> bytes) noexcept {
  unsigned r = crc;
  for (std::uint8_t b : bytes) r = (r >> 8) ^ kTable[(r ^ b) & 0xFFU];
  return static_cast<std::uint16_t>(r);
}

}  // namespace nightsky::nsp
