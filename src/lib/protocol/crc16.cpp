#include "nightsky/protocol/crc16.hpp"

#include <array>
#include <bit>
#include <cstddef>
#include <cstring>

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define NIGHTSKY_CRC16_CLMUL 1
#include <immintrin.h>
#else
#define NIGHTSKY_CRC16_CLMUL 0
#endif

namespace nightsky::nsp {
namespace {

/// The table-driven CRC (slicing-by-8) over p[0, n), from register r.
unsigned crc16_tables(unsigned r, const std::uint8_t* p, std::size_t n) noexcept;
/// Shorter frames are not worth the set-up of the carry-less folding.
constexpr std::size_t kClmulMinBytes = 48;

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

#if NIGHTSKY_CRC16_CLMUL
// Carry-less multiplication (PCLMULQDQ) folds a message sixteen bytes per step, for the frames
// long enough to gain (a result image is ~120 bytes). The CRC is linear over GF(2): with the
// running 128-bit value F = H x^64 + L and the next block B, F x^128 + B has the same CRC as
// H (x^192 mod P) + L (x^128 mod P) + B, a value of under 128 bits again; after the last block
// the table code finishes over F's sixteen bytes and the tail. In the reflected bit order of
// this CRC (bit i of the register is the coefficient of x^(127 - i)), a carry-less product of
// two 64-bit halves comes out one place short, so the constants are x^191 and x^127 mod P
// (the product then carries the missing factor x), each bit-reversed into a 64-bit word.
constexpr unsigned kPolyNormal = 0x11021;  // x^16 + x^12 + x^5 + 1 (0x8408 reflected)

constexpr std::uint64_t reflected_x_pow_mod(unsigned k) {
  unsigned r = 1;
  for (unsigned i = 0; i < k; ++i) {
    r <<= 1;
    if ((r & 0x10000U) != 0) r ^= kPolyNormal;
  }
  std::uint64_t c = 0;
  for (unsigned d = 0; d < 16; ++d)
    if (((r >> d) & 1U) != 0) c |= std::uint64_t{1} << (63 - d);
  return c;
}
constexpr std::uint64_t kFoldHigh = reflected_x_pow_mod(191);  // for H, the register's low half
constexpr std::uint64_t kFoldLow = reflected_x_pow_mod(127);   // for L, its high half

__attribute__((target("pclmul,sse2"))) unsigned fold_clmul(unsigned r, const std::uint8_t*& p,
                                                           std::size_t& n) noexcept {
  const __m128i k =
      _mm_set_epi64x(static_cast<long long>(kFoldLow), static_cast<long long>(kFoldHigh));
  // The register folds into the first two bytes, as in the table code.
  __m128i f = _mm_xor_si128(_mm_loadu_si128(reinterpret_cast<const __m128i*>(p)),
                            _mm_cvtsi32_si128(static_cast<int>(r)));
  p += 16;
  n -= 16;
  for (; n >= 16; n -= 16, p += 16) {
    const __m128i hi = _mm_clmulepi64_si128(f, k, 0x00);  // H * x^191
    const __m128i lo = _mm_clmulepi64_si128(f, k, 0x11);  // L * x^127
    f = _mm_xor_si128(_mm_xor_si128(hi, lo), _mm_loadu_si128(reinterpret_cast<const __m128i*>(p)));
  }
  alignas(16) std::uint8_t folded[16];
  _mm_store_si128(reinterpret_cast<__m128i*>(folded), f);
  return crc16_tables(0, folded, sizeof folded);
}

bool have_clmul() noexcept {
  static const bool yes = [] {
    __builtin_cpu_init();  // may run before the constructors that would otherwise do it
    return __builtin_cpu_supports("pclmul") && __builtin_cpu_supports("sse2");
  }();
  return yes;
}
#endif

}  // namespace

std::uint16_t crc16_update(std::uint16_t crc, std::span<const std::uint8_t> bytes) noexcept {
  const std::uint8_t* p = bytes.data();
  std::size_t n = bytes.size();
#if NIGHTSKY_CRC16_CLMUL
  if (n >= kClmulMinBytes && have_clmul()) {
    const unsigned r = fold_clmul(crc, p, n);  // p, n: the tail after the last whole block
    return static_cast<std::uint16_t>(crc16_tables(r, p, n));
  }
#endif
  return static_cast<std::uint16_t>(crc16_tables(crc, p, n));
}

std::uint16_t crc16_update_tables(std::uint16_t crc, std::span<const std::uint8_t> bytes) noexcept {
  return static_cast<std::uint16_t>(crc16_tables(crc, bytes.data(), bytes.size()));
}

namespace {

unsigned crc16_tables(unsigned r, const std::uint8_t* p, std::size_t n) noexcept {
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
  return r;
}

}  // namespace
}  // namespace nightsky::nsp
