// The NSP message check: CRC-16/MCRF4XX (st16-protocol.md "Message"): CRC-16/CCITT reflected,
// polynomial 0x8408 in LSB-first form, initial value 0xFFFF, no final XOR; check value 0x6F91
// for ASCII "123456789". Computed over destination, source, MCF and data; sent little-endian.
#pragma once

#include "nightsky/protocol/layer.hpp"

#include <cstdint>
#include <span>

namespace nightsky::nsp {

inline constexpr std::uint16_t kCrc16Init = 0xFFFF;

/// Continues a CRC over more bytes: crc16_mcrf4xx(a ++ b) == crc16_update(crc16_mcrf4xx(a), b).
/// Frames of 48 bytes and more fold with carry-less multiplication where the CPU has it (x86-64
/// PCLMULQDQ), the rest is table-driven; the result is the same.
std::uint16_t crc16_update(std::uint16_t crc, std::span<const std::uint8_t> bytes) noexcept;
/// The table-driven code alone (slicing-by-8), for any CPU: what the tests check the folding
/// against.
std::uint16_t crc16_update_tables(std::uint16_t crc, std::span<const std::uint8_t> bytes) noexcept;

/// CRC-16/MCRF4XX of bytes.
inline std::uint16_t crc16_mcrf4xx(std::span<const std::uint8_t> bytes) noexcept {
  return crc16_update(kCrc16Init, bytes);
}

}  // namespace nightsky::nsp
