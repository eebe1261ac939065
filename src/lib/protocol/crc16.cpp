#include "nightsky/protocol/crc16.hpp"

#include <array>
#include <bit>
#include <cstddef>
#include <cstring>

namespace nightsky::nsp {
namespace {

// Byte-at-a-time table for the reflected polynomial: the register shifts right, so entry i is
// the register after shifting byte i through eight steps of the bitwise algorithm.
constexpr std::uint16_t kPolyReflected = 0x8408;

// Slicing-by-8 (the CRC is linear, so the effect of eight bytes is the XOR of the effects of
// each byte followed by the zero bytes after it): kTables[k][b] is the register, from zero,
// after byte b and then k zero bytes. kTables[0] is the classic byte-at-a-time table.
constexpr std::size_t kSlices = 8;
using Table = std::array<std::uint16_t, 256>;

constexpr std::array<Table, kSlices> make_tables() {
  std::array<Table, kSlices> t{};
  for (unsigned i = 0; i < 256; ++i) {
    unsigned r = i;
    for (int bit = 0; bit < 8; ++bit) r = (r & 1U) != 0 ? (r >> 1) ^ kPolyReflected : r >> 1;
    t[0][i] = static_cast<std::uint16_t>(r);
  }
  for (std::size_t k = 1; k < kSlices; ++k) {
    for (std::size_t i = 0; i < 256; ++i) {
      const unsigned prev = t[k - 1][i];
      t[k][i] = static_cast<std::uint16_t>((prev >> 8) ^ t[0][prev & 0xFFU]);
    }
  }
  return t;
}

constexpr std::array<Table, kSlices> kTables = make_tables();

}  // namespace

std::uint16_t crc16_update(std::uint16_t crc, std::span<const std::uint8_t> bytes) noexcept {
  unsigned r = crc;
  const std::uint8_t* p = bytes.data();
  std::size_t n = bytes.size();
  if constexpr (std::endian::native == std::endian::little) {
    // Eight bytes per step: the 16-bit register folds into the first two, after which the
    // register is zero and the new one is the XOR of the eight bytes' table entries (the first
    // byte is followed by seven more, so it takes kTables[7]). Independent lookups, so the
    // step is not one long dependency chain as in the byte loop.
    for (; n >= kSlices; n -= kSlices, p += kSlices) {
      std::uint64_t w;
      std::memcpy(&w, p, sizeof w);  // little-endian: p[0] in the low byte
      w ^= r;
      const auto byte = [w](unsigned k) { return static_cast<std::size_t>((w >> (8 * k)) & 0xFF); };
      r = static_cast<unsigned>(kTables[7][byte(0)] ^ kTables[6][byte(1)] ^ kTables[5][byte(2)] ^
                                kTables[4][byte(3)] ^ kTables[3][byte(4)] ^ kTables[2][byte(5)] ^
                                kTables[1][byte(6)] ^ kTables[0][byte(7)]);
    }
    if (n >= 4) {  // the same with four bytes
      std::uint32_t w;
      std::memcpy(&w, p, sizeof w);
      w ^= r;
      r = static_cast<unsigned>(kTables[3][w & 0xFF] ^ kTables[2][(w >> 8) & 0xFF] ^
                                kTables[1][(w >> 16) & 0xFF] ^ kTables[0][w >> 24]);
      n -= 4;
      p += 4;
    }
  }
  for (; n > 0; --n, ++p) r = (r >> 8) ^ kTables[0][(r ^ *p) & 0xFFU];
  return static_cast<std::uint16_t>(r);
}

}  // namespace nightsky::nsp
