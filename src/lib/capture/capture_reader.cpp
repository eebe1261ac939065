#include "nightsky/capture/capture_reader.hpp"
#include "nightsky/capture/session_capture.hpp"
#include "nightsky/capture/stream_inputs.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zstd.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cerrno>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <exception>
#include <limits>
#include <mutex>
#include <thread>
#include <vector>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#include <immintrin.h>
#endif

namespace nightsky {
namespace {

constexpr std::uint8_t kBadNibble = 0xFF;

constexpr std::array<std::uint8_t, 256> make_hex_table() {
  std::array<std::uint8_t, 256> t{};
  t.fill(kBadNibble);
  for (int c = '0'; c <= '9'; ++c)
    t[static_cast<std::size_t>(c)] = static_cast<std::uint8_t>(c - '0');
  // Writers emit lower case (capture-format.md); upper case from other tools is accepted.
  for (int c = 'a'; c <= 'f'; ++c)
    t[static_cast<std::size_t>(c)] = static_cast<std::uint8_t>(c - 'a' + 10);
  for (int c = 'A'; c <= 'F'; ++c)
    t[static_cast<std::size_t>(c)] = static_cast<std::uint8_t>(c - 'A' + 10);
  return t;
}
constexpr std::array<std::uint8_t, 256> kHex = make_hex_table();

// Word-at-a-time ("SWAR") helpers for the two hot loops of parse_record: the 19-digit time and
// the hex bytes, which are most of every line. They read eight characters as one little-endian
// word, so the first character is in the low byte; a big-endian host takes the byte-wise loops.
constexpr bool kSwar = std::endian::native == std::endian::little;
constexpr std::uint64_t kOnes = 0x0101'0101'0101'0101;
constexpr std::uint64_t kHighBits = 0x8080'8080'8080'8080;

std::uint64_t load_word(const char* p) noexcept {
  std::uint64_t w;
  std::memcpy(&w, p, sizeof w);
  return w;
}

/// How many of w's characters, from the first, are '0'..'9' (0..8). The range tests run on the
/// low seven bits of each byte so that no per-byte sum carries into the next byte (bit 7 of
/// x + (0x80 - lo) is set iff x >= lo; of x + (0x7F - hi), iff x > hi); a set high bit is not
/// a digit by itself.
std::size_t leading_digits(std::uint64_t w) noexcept {
  const std::uint64_t low7 = w & ~kHighBits;
  const std::uint64_t digit = (low7 + (0x80 - '0') * kOnes) & ~(low7 + (0x7F - '9') * kOnes) & ~w;
  const std::uint64_t not_digit = ~digit & kHighBits;
  return not_digit == 0 ? 8 : static_cast<std::size_t>(std::countr_zero(not_digit)) / 8;
}

constexpr std::array<std::uint64_t, 9> kPow10 = {1,       10,        100,        1'000,      10'000,
                                                 100'000, 1'000'000, 10'000'000, 100'000'000};

/// The value of w's first d digits (1 <= d <= leading_digits(w)). They are moved to the top of
/// the word behind 8 - d '0's, then summed as eight digits: pairs, then quads, then the whole,
/// each step combining neighbouring lanes without carries (99, 9999 and 99999999 fit their
/// 8-, 16- and 32-bit lanes).
std::uint64_t parse_leading_digits(std::uint64_t w, std::size_t d) noexcept {
  if (d < 8) {
    const unsigned pad = 8 * static_cast<unsigned>(8 - d);  // 8..56 bits
    w = (w << pad) | ((0x30 * kOnes) & ((std::uint64_t{1} << pad) - 1));
  }
  w -= 0x30 * kOnes;
  w = (w * 10 + (w >> 8)) & 0x00FF'00FF'00FF'00FF;
  w = (w * 100 + (w >> 16)) & 0x0000'FFFF'0000'FFFF;
  return (w * 10000 + (w >> 32)) & 0xFFFF'FFFF;
}

/// Eight hex digits to four bytes, the first digit the high nibble of the first byte (in the low
/// byte of the result). Sets high bits of bad for characters that are not hex digits; the value
/// is then meaningless. Every per-byte sum below stays under 0x100, so no lane carries into the
/// next: the range tests run on the low seven bits (a set high bit is bad by itself).
std::uint32_t decode_eight_hex(std::uint64_t w, std::uint64_t& bad) noexcept {
  const std::uint64_t low7 = w & ~kHighBits;
  // Bit 7 of x + (0x80 - lo) is set iff x >= lo; of x + (0x7F - hi), iff x > hi.
  const std::uint64_t digit = (low7 + (0x80 - '0') * kOnes) & ~(low7 + (0x7F - '9') * kOnes);
  const std::uint64_t folded = low7 | 0x20 * kOnes;  // 'A'..'F' -> 'a'..'f'
  const std::uint64_t letter = (folded + (0x80 - 'a') * kOnes) & ~(folded + (0x7F - 'f') * kOnes);
  bad |= (w | ~(digit | letter)) & kHighBits;
  // '0'..'9' have bit 6 clear and their value in the low nibble; letters have bit 6 set and a
  // low nibble of 1..6 for 10..15.
  const std::uint64_t nibbles = (w & 0x0F * kOnes) + 9 * ((w >> 6) & kOnes);
  // Byte k becomes nibble k << 4 | nibble k+1; the even bytes are the results: gather them.
  std::uint64_t b = ((nibbles << 4) | (nibbles >> 8)) & 0x00FF'00FF'00FF'00FF;
  b = (b | (b >> 8)) & 0x0000'FFFF'0000'FFFF;
  return static_cast<std::uint32_t>(b | (b >> 16));
}

#if defined(__SSE2__)
/// Sixteen hex digits to eight bytes with SSE2 (every x86-64 host): decode_eight_hex's steps
/// with one character per lane. Returns which of the sixteen characters are hex digits (bit j
/// for in[j]); the bytes stored for a pair with a non-digit are garbage.
unsigned decode_sixteen_hex_mask(const char* in, std::uint8_t* out) noexcept {
  const __m128i c = _mm_loadu_si128(reinterpret_cast<const __m128i*>(in));
  // Signed compares: bytes >= 0x80 are negative, so they fall outside both ranges.
  const __m128i digit = _mm_and_si128(_mm_cmpgt_epi8(c, _mm_set1_epi8('0' - 1)),
                                      _mm_cmplt_epi8(c, _mm_set1_epi8('9' + 1)));
  const __m128i folded = _mm_or_si128(c, _mm_set1_epi8(0x20));  // 'A'..'F' -> 'a'..'f'
  const __m128i letter = _mm_and_si128(_mm_cmpgt_epi8(folded, _mm_set1_epi8('a' - 1)),
                                       _mm_cmplt_epi8(folded, _mm_set1_epi8('f' + 1)));
  // Digits carry their value in the low nibble; letters 1..6 there, plus 9.
  const __m128i nibbles =
      _mm_add_epi8(_mm_and_si128(c, _mm_set1_epi8(0x0F)), _mm_and_si128(letter, _mm_set1_epi8(9)));
  // Each 16-bit lane holds a digit pair, the first in the low byte: first << 4 | second.
  const __m128i pairs = _mm_or_si128(
      _mm_and_si128(_mm_slli_epi16(nibbles, 4), _mm_set1_epi16(0xF0)), _mm_srli_epi16(nibbles, 8));
  _mm_storel_epi64(reinterpret_cast<__m128i*>(out), _mm_packus_epi16(pairs, pairs));
  return static_cast<unsigned>(_mm_movemask_epi8(_mm_or_si128(digit, letter)));
}

/// decode_sixteen_hex_mask: false if a character is not a hex digit (out is then garbage).
bool decode_sixteen_hex(const char* in, std::uint8_t* out) noexcept {
  return decode_sixteen_hex_mask(in, out) == 0xFFFFU;
}
#endif

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
/// The same for thirty-two characters to sixteen bytes, with AVX2 (call only where
/// cpu_has_avx2()): the digit pairs combine by one multiply-add (first * 16 + second).
__attribute__((target("avx2"))) unsigned decode_thirty_two_hex_mask(const char* in,
                                                                    std::uint8_t* out) noexcept {
  const __m256i c = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(in));
  const __m256i digit = _mm256_and_si256(_mm256_cmpgt_epi8(c, _mm256_set1_epi8('0' - 1)),
                                         _mm256_cmpgt_epi8(_mm256_set1_epi8('9' + 1), c));
  const __m256i folded = _mm256_or_si256(c, _mm256_set1_epi8(0x20));
  const __m256i letter = _mm256_and_si256(_mm256_cmpgt_epi8(folded, _mm256_set1_epi8('a' - 1)),
                                          _mm256_cmpgt_epi8(_mm256_set1_epi8('f' + 1), folded));
  const __m256i nibbles = _mm256_add_epi8(_mm256_and_si256(c, _mm256_set1_epi8(0x0F)),
                                          _mm256_and_si256(letter, _mm256_set1_epi8(9)));
  const __m256i pairs = _mm256_maddubs_epi16(nibbles, _mm256_set1_epi16(0x0110));
  // packus works within each 128-bit half: bytes 0-7 and 16-23 hold the results.
  const __m256i packed = _mm256_permute4x64_epi64(_mm256_packus_epi16(pairs, pairs), 0x08);
  _mm_storeu_si128(reinterpret_cast<__m128i*>(out), _mm256_castsi256_si128(packed));
  return static_cast<unsigned>(_mm256_movemask_epi8(_mm256_or_si256(digit, letter)));
}
bool cpu_has_avx2() noexcept {
  __builtin_cpu_init();  // may run before the constructors that would otherwise do it
  return __builtin_cpu_supports("avx2");
}
#else
bool cpu_has_avx2() noexcept {
  return false;
}
unsigned decode_thirty_two_hex_mask(const char*, std::uint8_t*) noexcept {
  return 0;
}
#endif

/// rec.type = type. Records alternate between a few two-letter types, so the string usually
/// has the right length already: overwrite its characters instead of calling assign().
void assign_type(std::string& to, std::string_view type) {
  if (to.size() == type.size()) {
    std::memcpy(to.data(), type.data(), type.size());
  } else {
    to.assign(type);
  }
}

std::string printable(char c) {
  const auto u = static_cast<unsigned char>(c);
  if (u >= 0x20 && u < 0x7F) return std::string("'") + c + "'";
  static constexpr char kDigits[] = "0123456789abcdef";
  return std::string("byte 0x") + kDigits[u >> 4] + kDigits[u & 0xF];
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r'))
    s.remove_suffix(1);
  return s;
}

bool is_zstd_magic(const char* p, std::size_t n) noexcept {
  if (n < 4) return false;
  std::uint32_t m = 0;
  for (int k = 3; k >= 0; --k) m = (m << 8) | static_cast<unsigned char>(p[k]);  // little endian
  return m == ZSTD_MAGICNUMBER || (m & ZSTD_MAGIC_SKIPPABLE_MASK) == ZSTD_MAGIC_SKIPPABLE_START;
}

/// The decoder of a zstd-compressed capture: compressed bytes from the descriptor (or memory) in
/// ZSTD_DStreamInSize() chunks, text out into the reader's buffer. Memory is bounded by the
/// frames' window (a few MiB at the levels people use; zstd refuses windows above 128 MiB).
struct ZstdSource {
  ZSTD_DCtx* dctx = nullptr;
  std::vector<char> in_storage;  ///< fd mode: compressed bytes, [in.pos, in.size) not yet fed
  ZSTD_inBuffer in{nullptr, 0, 0};
  std::uint64_t in_base = 0;  ///< compressed offset of in.src[0]
  bool in_eof = false;
  std::size_t frame_hint = 0;  ///< last ZSTD_decompressStream result: 0 = between frames

  ZstdSource() : dctx(ZSTD_createDCtx()) {}
  ~ZstdSource() { ZSTD_freeDCtx(dctx); }
  ZstdSource(const ZstdSource&) = delete;
  ZstdSource& operator=(const ZstdSource&) = delete;

  std::uint64_t consumed() const noexcept { return in_base + in.pos; }

  /// What fill() did: bytes written, end of input reached (every frame complete and flushed),
  /// or an error (message naming the compressed offset; errno for a read error).
  struct Fill {
    std::size_t produced = 0;
    bool eof = false;
    std::string error;
    int err_no = 0;
  };

  /// Decompresses into out[0, cap), reading more compressed bytes from fd (fd < 0: the input is
  /// all in memory) as needed, until out is full or the input ends.
  Fill fill(int fd, char* out_data, std::size_t cap) {
    Fill f;
    ZSTD_outBuffer out{out_data, cap, 0};
    while (out.pos < out.size) {
      if (in.pos == in.size && !in_eof && fd >= 0) {
        in_base += in.size;
        in.src = in_storage.data();
        in.size = in.pos = 0;
        ssize_t n;
        do {
          n = ::read(fd, in_storage.data(), in_storage.size());
        } while (n < 0 && errno == EINTR);
        if (n < 0) {
          f.err_no = errno;
          f.error = "read failed";
          return f;
        }
        if (n == 0) in_eof = true;
        in.size = static_cast<std::size_t>(n);
      }
      const bool input_done = in.pos == in.size && (in_eof || fd < 0);
      if (input_done && frame_hint == 0) {  // every frame complete and flushed
        f.eof = true;
        break;
      }
      const std::size_t before = out.pos;
      const std::size_t r = ZSTD_decompressStream(dctx, &out, &in);
      if (ZSTD_isError(r)) {
        f.error = "corrupt zstd data at compressed byte offset " + std::to_string(consumed()) +
                  " (" + ZSTD_getErrorName(r) + ")";
        return f;
      }
      frame_hint = r;
      if (input_done && out.pos == before && r != 0) {
        f.error = "truncated zstd data: the input ends inside a frame at compressed byte offset " +
                  std::to_string(consumed()) + " (a partial copy or an interrupted compression?)";
        return f;
      }
    }
    f.produced = out.pos;
    return f;
  }
};

/// Decompression ahead of the parser, on a thread of its own (CaptureReaderOptions::
/// decompress_thread): the thread fills buffers of kChunk bytes behind kHeadroom free bytes and
/// queues them; the reader takes each whole buffer as its input window, copying only the
/// partial line it still holds into the headroom in front (no copy of the text itself). At most
/// kBuffers buffers exist (~4 MiB), so memory stays bounded however far the parser lags.
class ZstdAhead {
 public:
  static constexpr std::size_t kHeadroom = 64 << 10;
  static constexpr std::size_t kChunk = 1 << 20;
  static constexpr std::size_t kBuffers = 4;

  struct Chunk {
    std::vector<char> buf;  ///< text at [kHeadroom, kHeadroom + size)
    std::size_t size = 0;
    bool eof = false;   ///< the input ended after this chunk's text
    std::string error;  ///< set: decompression failed after the chunks before this one
    int err_no = 0;
    std::uint64_t consumed = 0;  ///< compressed bytes taken, up to the end of this chunk
  };

  /// Takes z (given back if the thread cannot be started: std::system_error is rethrown).
  ZstdAhead(std::unique_ptr<ZstdSource>& z, int fd) : z_(std::move(z)), fd_(fd) {
    try {
      thread_ = std::thread([this] { run(); });
    } catch (...) {
      z = std::move(z_);
      throw;
    }
  }
  ~ZstdAhead() {
    {
      const std::lock_guard lock(m_);
      stop_ = true;
    }
    cv_.notify_all();
    thread_.join();
  }
  ZstdAhead(const ZstdAhead&) = delete;
  ZstdAhead& operator=(const ZstdAhead&) = delete;

  /// The next chunk, waiting for it if need be. After a chunk with eof or an error there are
  /// no more: take() must not be called again.
  Chunk take() {
    std::unique_lock lock(m_);
    cv_.wait(lock, [this] { return !ready_.empty(); });
    Chunk c = std::move(ready_.front());
    ready_.pop_front();
    return c;
  }
  /// A buffer the reader is done with, for the thread to fill again.
  void give_back(std::vector<char>&& buf) {
    if (buf.size() != kHeadroom + kChunk) return;
    {
      const std::lock_guard lock(m_);
      free_.push_back(std::move(buf));
    }
    cv_.notify_all();
  }

 private:
  void run() noexcept {
    try {
      produce();
    } catch (const std::exception& e) {  // out of memory for a buffer: the reader's error
      Chunk c;
      c.error = std::string("decompression stopped: ") + e.what();
      c.consumed = z_->consumed();
      {
        const std::lock_guard lock(m_);
        ready_.push_back(std::move(c));
      }
      cv_.notify_all();
    }
  }

  void produce() {
    std::size_t made = 0;
    for (;;) {
      std::vector<char> buf;
      {
        std::unique_lock lock(m_);
        cv_.wait(lock, [&] { return stop_ || !free_.empty() || made < kBuffers; });
        if (stop_) return;
        if (!free_.empty()) {
          buf = std::move(free_.back());
          free_.pop_back();
        }
      }
      if (buf.empty()) {
        buf.resize(kHeadroom + kChunk);
        ++made;
      }
      const ZstdSource::Fill f = z_->fill(fd_, buf.data() + kHeadroom, kChunk);
      Chunk c;
      c.size = f.error.empty() ? f.produced : 0;  // a failed fill's text is dropped, as refill's
      c.eof = f.eof;
      c.error = f.error;
      c.err_no = f.err_no;
      c.consumed = z_->consumed();
      c.buf = std::move(buf);
      const bool last = c.eof || !c.error.empty();
      {
        const std::lock_guard lock(m_);
        ready_.push_back(std::move(c));
      }
      cv_.notify_all();
      if (last) return;
    }
  }

  std::unique_ptr<ZstdSource> z_;
  int fd_;
  std::mutex m_;
  std::condition_variable cv_;
  std::deque<Chunk> ready_;
  std::vector<std::vector<char>> free_;
  bool stop_ = false;
  std::thread thread_;
};

/// Decodes the 2 nb hex digits at `hex` into nb bytes at `out`; the result has high bits set
/// (kBadNibble) if any digit is not hex. Eight bytes at a time (SSE2), else four (SWAR), else
/// byte-wise. The last few bytes are done by one more block ending at nb, overlapping the
/// previous one: it rewrites those bytes with the same values and re-checks the same characters.
/// Inlined into the reader's hot path (parse_record), as it was written there.
[[gnu::always_inline]] inline unsigned decode_hex_bytes(const char* hex, std::size_t nb,
                                                        std::uint8_t* out) noexcept {
  const auto* s = reinterpret_cast<const unsigned char*>(hex);
  unsigned bad = 0;
  std::size_t k = 0;
#if defined(__SSE2__)
  if (nb >= 8) {
    for (; k + 8 <= nb; k += 8) {
      if (!decode_sixteen_hex(hex + 2 * k, out + k)) bad = kBadNibble;
    }
    if (k < nb && !decode_sixteen_hex(hex + 2 * (nb - 8), out + nb - 8)) {
      bad = kBadNibble;
    }
    k = nb;
  }
#endif
  if constexpr (kSwar) {
    if (nb - k >= 4) {
      std::uint64_t bad_bits = 0;
      const auto four_at = [&](std::size_t at) {
        const std::uint32_t four = decode_eight_hex(load_word(hex + 2 * at), bad_bits);
        std::memcpy(out + at, &four, sizeof four);
      };
      for (; k + 4 <= nb; k += 4) four_at(k);
      if (k < nb) four_at(nb - 4);
      k = nb;
      if (bad_bits != 0) bad = kBadNibble;
    }
  }
  for (; k < nb; ++k) {
    const unsigned hi = kHex[s[2 * k]];
    const unsigned lo = kHex[s[2 * k + 1]];
    bad |= hi | lo;
    out[k] = static_cast<std::uint8_t>((hi << 4) | lo);
  }
  return bad;
}

}  // namespace

struct CaptureReader::Impl {
  std::string path;
  CaptureReaderOptions options;

  // Input window. File mode: storage holds [0, end) of which [begin, end) is unconsumed.
  // Memory mode: data points at the caller's bytes and eof is set from the start.
  int fd = -1;
  std::unique_ptr<ZstdSource> zstd;  ///< set when the input is zstd-compressed
  std::unique_ptr<ZstdAhead> ahead;  ///< decompress_thread: owns the ZstdSource instead
  bool compressed_input = false;
  std::uint64_t ahead_consumed = 0;  ///< ahead: compressed bytes behind the text taken so far
  std::vector<char> storage;
  const char* data = nullptr;
  std::size_t begin = 0;
  std::size_t end = 0;
  std::size_t scanned = 0;  ///< [begin, scanned) is known to hold no newline
  bool eof = false;

  std::size_t line = 0;
  std::uint64_t records = 0;
  std::uint64_t skipped = 0;
  std::uint64_t consumed = 0;
  bool fatal = false;
  bool torn = false;
  std::string warning;
  CaptureMetadata metadata;
  CaptureError fetch_error;  ///< set by fetch() when it returns Fetch::error
  CaptureError parse_error;  ///< set by parse_record() when it returns Parsed::error
  // Consecutive time tags share their leading digits: the first eight characters of the last
  // record's time and their value, reused when the next record starts with the same eight.
  std::uint64_t time_head_word = 0x3030'3030'3030'3030;  // "00000000", whose value is 0
  std::uint64_t time_head_value = 0;
  const bool avx2 = cpu_has_avx2();  ///< one_pass_record decodes 32 characters a step

  ~Impl() {
    ahead.reset();  // joins the thread, which reads fd
    if (fd >= 0) ::close(fd);
  }

  enum class Fetch : std::uint8_t { line, end, torn, error };

  CaptureError error_at(std::size_t at_line, std::string message, int err = 0) const {
    return CaptureError{path, at_line, err, std::move(message)};
  }

  /// Reads more input into storage; false with errno on a read error.
  bool refill(CaptureError& err) {
    if (ahead) return refill_ahead(err);
    if (begin > 0) {  // keep the partial line at the front
      std::memmove(storage.data(), storage.data() + begin, end - begin);
      end -= begin;
      scanned -= begin;
      begin = 0;
    }
    if (end == storage.size()) {
      if (storage.size() >= options.max_line_bytes) {
        err = error_at(line + 1,
                       "line longer than " + std::to_string(options.max_line_bytes) + " bytes");
        return false;
      }
      storage.resize(std::min(storage.size() * 2, options.max_line_bytes));
    }
    data = storage.data();
    if (zstd) return refill_zstd(err);
    while (end < storage.size()) {
      const ssize_t n = ::read(fd, storage.data() + end, storage.size() - end);
      if (n < 0) {
        if (errno == EINTR) continue;
        err = error_at(0, "read failed", errno);
        return false;
      }
      if (n == 0) {
        eof = true;
        break;
      }
      end += static_cast<std::size_t>(n);
    }
    return true;
  }

  /// refill() for a compressed input: decompresses into [end, storage.size()).
  bool refill_zstd(CaptureError& err) {
    const ZstdSource::Fill f = zstd->fill(fd, storage.data() + end, storage.size() - end);
    if (!f.error.empty()) {
      err = error_at(0, f.error, f.err_no);
      return false;
    }
    end += f.produced;
    if (f.eof) eof = true;
    return true;
  }

  /// refill() from the decompression thread: the next chunk becomes the input window, with the
  /// partial line still held copied in front of it (into its headroom; a line longer than that
  /// is appended to instead, as refill() grows the buffer for a long line).
  bool refill_ahead(CaptureError& err) {
    ZstdAhead::Chunk c = ahead->take();
    ahead_consumed = c.consumed;
    if (!c.error.empty()) {
      err = error_at(0, c.error, c.err_no);
      return false;
    }
    if (c.eof) eof = true;
    const std::size_t tail = end - begin;
    if (tail <= ZstdAhead::kHeadroom) {
      const std::size_t at = ZstdAhead::kHeadroom - tail;
      if (tail > 0) std::memcpy(c.buf.data() + at, data + begin, tail);
      scanned = at + (scanned - begin);
      begin = at;
      end = ZstdAhead::kHeadroom + c.size;
      storage.swap(c.buf);
      ahead->give_back(std::move(c.buf));
    } else {
      if (tail >= options.max_line_bytes) {
        err = error_at(line + 1,
                       "line longer than " + std::to_string(options.max_line_bytes) + " bytes");
        return false;
      }
      std::memmove(storage.data(), storage.data() + begin, tail);
      scanned -= begin;
      begin = 0;
      end = tail;
      if (storage.size() < tail + c.size) storage.resize(tail + c.size);
      std::memcpy(storage.data() + end, c.buf.data() + ZstdAhead::kHeadroom, c.size);
      end += c.size;
      ahead->give_back(std::move(c.buf));
    }
    data = storage.data();
    return true;
  }

  /// Switches to decompression if the input starts with a zstd frame (or a skippable frame):
  /// the bytes already read are moved to the decoder's input. fd mode: storage holds the first
  /// refill; memory mode: data is the caller's.
  void detect_zstd(bool memory) {
    if (!is_zstd_magic(data + begin, end - begin)) return;
    compressed_input = true;
    zstd = std::make_unique<ZstdSource>();
    // Our own archives are at most ~2 MiB windows; allow what `zstd --long` writes by default
    // (2^27), refusing larger windows instead of allocating them.
    (void)ZSTD_DCtx_setParameter(zstd->dctx, ZSTD_d_windowLogMax, 27);
    if (memory) {
      zstd->in = ZSTD_inBuffer{data, end, 0};
      zstd->in_eof = true;
      storage.resize(std::max<std::size_t>(options.buffer_bytes, 4096));
    } else {
      zstd->in_storage.assign(storage.begin(), storage.begin() + static_cast<std::ptrdiff_t>(end));
      zstd->in_storage.resize(std::max(zstd->in_storage.size(), ZSTD_DStreamInSize()));
      zstd->in = ZSTD_inBuffer{zstd->in_storage.data(), end, 0};
      zstd->in_eof = eof;
    }
    data = storage.data();
    begin = end = scanned = 0;
    eof = false;
  }

  std::uint64_t input_consumed() const noexcept {
    if (ahead) return ahead_consumed;
    return zstd ? zstd->consumed() : consumed;
  }

  /// decompress_thread: hands the decoder to a thread of its own once the header is read (a
  /// regular file only: a pipe's read could block the reader's destruction).
  void start_ahead() {
    if (!zstd || fd < 0 || eof) return;
    struct stat st {};
    if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) return;
    // Text the reader already holds stays in storage; the thread continues from there.
    ahead_consumed = zstd->consumed();
    try {
      ahead = std::make_unique<ZstdAhead>(zstd, fd);
    } catch (const std::exception&) {
      ahead.reset();  // no thread to be had: the reader decompresses as it goes (zstd is back)
    }
  }

  /// The next line without its newline.
  Fetch fetch(std::string_view& out, CaptureError& err) {
    for (;;) {
      const void* nl = scanned < end ? std::memchr(data + scanned, '\n', end - scanned) : nullptr;
      if (nl != nullptr) {
        const auto at = static_cast<std::size_t>(static_cast<const char*>(nl) - data);
        out = std::string_view(data + begin, at - begin);
        consumed += at + 1 - begin;
        begin = scanned = at + 1;
        ++line;
        return Fetch::line;
      }
      scanned = end;
      if (eof) {
        if (begin == end) return Fetch::end;
        out = std::string_view(data + begin, end - begin);
        consumed += end - begin;
        begin = scanned = end;
        ++line;
        return Fetch::torn;
      }
      if (!refill(err)) return Fetch::error;
    }
  }

  void note_torn(std::string_view text) {
    torn = true;
    warning = path + ":" + std::to_string(line) + ": last line has no newline (" +
              std::to_string(text.size()) + " bytes, torn write?); ignored";
  }

  void add_comment(std::string_view comment) {
    // `# key: value` with a one-word key is metadata; any other comment is free text.
    comment.remove_prefix(1);
    const std::size_t colon = comment.find(':');
    if (colon == std::string_view::npos) return;
    const std::string_view key = trim(comment.substr(0, colon));
    if (key.empty() || key.find_first_of(" \t") != std::string_view::npos) return;
    metadata.emplace_back(std::string(key), std::string(trim(comment.substr(colon + 1))));
  }

  Expected<void, CaptureError> read_header() {
    CaptureError err;
    std::string_view first;
    switch (fetch(first, err)) {
      case Fetch::end:
        return Unexpected{error_at(0, "empty file (no '# nightsky-capture 1' header)")};
      case Fetch::error:
        fatal = true;
        return Unexpected{err};
      case Fetch::torn:
        note_torn(first);
        return Unexpected{error_at(1, "truncated header: no complete first line")};
      case Fetch::line:
        break;
    }
    if (first != kCaptureMagicV1) {
      constexpr std::string_view kPrefix = "# nightsky-capture ";
      if (first.starts_with(kPrefix)) {
        return Unexpected{error_at(1, "unsupported capture version '" +
                                          std::string(first.substr(kPrefix.size())) +
                                          "' (this reader knows version 1)")};
      }
      return Unexpected{error_at(
          1, "missing header: the first line must be '" + std::string(kCaptureMagicV1) + "'")};
    }
    // The comment block that follows is the header metadata; stop before the first record.
    for (;;) {
      const std::size_t save_line = line;
      const std::uint64_t save_consumed = consumed;
      std::string_view l;
      const Fetch f = fetch(l, err);
      // An unreadable or over-long line after the header is the first record's problem:
      // next() meets it again and reports it with its line number.
      if (f == Fetch::error || f == Fetch::end) return {};
      if (f == Fetch::torn || (!l.empty() && l.front() != '#')) {
        // Give the line back to next(). fetch() does not move the buffer after it has found a
        // line, so its bytes are still at l.data().
        begin = scanned = static_cast<std::size_t>(l.data() - data);
        line = save_line;
        consumed = save_consumed;
        return {};
      }
      if (!l.empty()) add_comment(l);
    }
  }

  Expected<bool, CaptureError> next(CaptureRecord& rec) {
    for (;;) {
      if (fatal) return false;
      if (one_pass_record(rec)) {
        ++records;
        return true;
      }
      std::string_view l;
      switch (fetch(l, fetch_error)) {
        case Fetch::end:
          return false;
        case Fetch::torn:
          note_torn(l);
          return false;
        case Fetch::error:
          fatal = true;
          return Unexpected{fetch_error};
        case Fetch::line:
          break;
      }
      if (l.empty()) continue;
      if (l.front() == '#') {
        add_comment(l);
        continue;
      }
      switch (parse_record(l, rec)) {
        case Parsed::record:
          ++records;
          return true;
        case Parsed::error:
          return Unexpected{std::move(parse_error)};
        case Parsed::skipped:
          break;
      }
    }
  }

  /// The common record, a well-formed tx or rx line wholly in the window, parsed in one pass:
  /// the hex decoder finds the newline (its first non-hex character), so the line is not also
  /// scanned by memchr. false, having consumed nothing, for anything else (a comment, an event,
  /// a malformed line, a line reaching the end of the window): fetch() and parse_record() then
  /// take it, and give the same record or the error.
  bool one_pass_record(CaptureRecord& rec) {
#if defined(__SSE2__)
    if constexpr (kSwar) {
      if (scanned != begin) return false;  // a line already known to straddle a refill
      const char* const p = data + begin;
      const std::size_t n = end - begin;
      if (n < 64) return false;
      std::size_t i = 0;
      std::uint64_t t = 0;
      if (!leading_time(p, n, i, t) || i == 0 || i + 4 > n || p[i] != ' ') return false;
      const char* const ty = p + i + 1;
      CaptureRecord::Dir dir;
      if (ty[0] == 't' && ty[1] == 'x' && ty[2] == ' ') {
        dir = CaptureRecord::Dir::tx;
      } else if (ty[0] == 'r' && ty[1] == 'x' && ty[2] == ' ') {
        dir = CaptureRecord::Dir::rx;
      } else {
        return false;
      }
      const char* const hex = ty + 3;
      const std::size_t room = n - static_cast<std::size_t>(hex - p);  // characters left
      // Decoded in place: rec.bytes grows without zero-filling (CaptureRecord::Bytes), and
      // shrinks to the record's length at the end (keeping its capacity).
      CaptureRecord::Bytes& out = rec.bytes;
      std::size_t k = 0;  // bytes decoded
      for (;;) {
        if (out.size() < k + 16) out.resize(std::max<std::size_t>(2 * out.size(), k + 256));
        // 32 characters per step where the CPU has AVX2 and the window has them, else 16.
        unsigned valid;
        unsigned all;
        std::size_t width;
        if (avx2 && 2 * k + 32 <= room) {
          valid = decode_thirty_two_hex_mask(hex + 2 * k, out.data() + k);
          all = 0xFFFF'FFFFU;
          width = 16;
        } else if (2 * k + 16 <= room) {
          valid = decode_sixteen_hex_mask(hex + 2 * k, out.data() + k);
          all = 0xFFFFU;
          width = 8;
        } else {
          return false;  // the line may reach the window's end
        }
        if (valid == all) {
          k += width;
          continue;
        }
        const auto j = static_cast<std::size_t>(std::countr_zero(~valid));  // first non-hex
        if (hex[2 * k + j] != '\n' || j % 2 != 0) return false;
        k += j / 2;
        break;
      }
      if (k == 0) return false;  // no hex: the slow path's error
      out.resize(k);
      const std::size_t len = static_cast<std::size_t>(hex - p) + 2 * k;  // without the newline
      rec.t_ns = static_cast<std::int64_t>(t);
      rec.dir = dir;
      assign_type(rec.type, std::string_view(ty, 2));
      rec.text.clear();
      ++line;
      rec.line = line;
      consumed += len + 1;
      begin = scanned = begin + len + 1;
      return true;
    }
#endif
    return false;
  }

  /// The leading decimal digits of p[0, n) (the time field): their count in i and value in t
  /// (t is meaningful only for i > 0). false: more than 19 digits or above int64 max.
  bool leading_time(const char* p, std::size_t n, std::size_t& i, std::uint64_t& t) {
    constexpr auto kMax = static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max());
    i = 0;
    t = 0;
    // Up to eight digits per step while eight characters are left: as no step takes t past 19
    // digits, t < 10^19 < 2^64 cannot wrap before it is checked.
    if constexpr (kSwar) {
      if (n >= 8 && load_word(p) == time_head_word) {  // eight digits, checked when stored
        t = time_head_value;
        i = 8;
      }
      while (n - i >= 8) {
        const std::uint64_t w = load_word(p + i);
        const std::size_t d = leading_digits(w);
        if (d == 0) break;
        if (i + d > 19) return false;
        t = t * kPow10[d] + parse_leading_digits(w, d);
        if (i == 0 && d == 8) {
          time_head_word = w;
          time_head_value = t;
        }
        i += d;
        if (d < 8) break;  // p[i] is not a digit
      }
      if (t > kMax) return false;
    }
    while (i < n && p[i] >= '0' && p[i] <= '9') {
      t = t * 10 + static_cast<std::uint64_t>(p[i] - '0');
      if (t > kMax || i >= 19) return false;
      ++i;
    }
    return true;
  }

  enum class Parsed : std::uint8_t { record, skipped, error };

  /// Parsed::error with `message` about the current line kept in parse_error (the hot path
  /// returns a byte, not an Expected holding a CaptureError).
  Parsed fail(std::string message) {
    parse_error = error_at(line, std::move(message));
    return Parsed::error;
  }

  /// record: rec filled; skipped: unknown type; error: parse_error says why.
  Parsed parse_record(std::string_view l, CaptureRecord& rec) {
    const char* p = l.data();
    const std::size_t n = l.size();

    // <t_ns>: decimal digits, int64 (capture-format.md: integer ns since the POSIX epoch).
    std::size_t i = 0;
    std::uint64_t t = 0;
    if (!leading_time(p, n, i, t)) return fail("malformed time: more than int64 nanoseconds");
    if (i == 0 || (i < n && p[i] != ' ')) {
      const std::size_t sp = l.find(' ');
      return fail("malformed time '" + std::string(l.substr(0, std::min<std::size_t>(sp, 40))) +
                  "': expected decimal nanoseconds");
    }
    if (i == n) {
      return fail("missing fields after the time: expected '<t_ns> <dir> <hex>'");
    }
    ++i;  // the single space

    // <dir>
    const std::size_t type_begin = i;
    while (i < n && p[i] != ' ') ++i;
    const std::string_view type(p + type_begin, i - type_begin);
    if (type.empty()) {
      return fail("empty record type (fields must be separated by single spaces)");
    }
    const bool has_rest = i < n;
    const std::string_view rest =
        has_rest ? std::string_view(p + i + 1, n - i - 1) : std::string_view{};

    CaptureRecord::Dir dir;
    if (type == "tx") {
      dir = CaptureRecord::Dir::tx;
    } else if (type == "rx") {
      dir = CaptureRecord::Dir::rx;
    } else if (type == "ev") {
      dir = CaptureRecord::Dir::ev;
    } else {
      // Room for future record types: v1 readers skip and count them (capture-format.md).
      ++skipped;
      if (!options.return_other) return Parsed::skipped;
      rec.t_ns = static_cast<std::int64_t>(t);
      rec.dir = CaptureRecord::Dir::other;
      rec.type.assign(type);
      rec.text.assign(rest);
      rec.bytes.clear();
      rec.line = line;
      return Parsed::record;
    }

    if (rest.empty() && dir != CaptureRecord::Dir::ev) {  // an event's text may be empty
      return fail("missing hex bytes after '" + std::string(type) +
                  "': expected '<t_ns> <dir> <hex>'");
    }
    rec.t_ns = static_cast<std::int64_t>(t);
    rec.dir = dir;
    assign_type(rec.type, type);
    rec.line = line;
    if (dir == CaptureRecord::Dir::ev) {
      rec.text.assign(rest);
      rec.bytes.clear();
      return Parsed::record;
    }
    rec.text.clear();
    if (rest.size() % 2 != 0) {
      return fail("odd-length hex (" + std::to_string(rest.size()) + " digits)");
    }
    const std::size_t nb = rest.size() / 2;
    rec.bytes.resize(nb);
    const auto* s = reinterpret_cast<const unsigned char*>(rest.data());
    const unsigned bad = decode_hex_bytes(rest.data(), nb, rec.bytes.data());
    if ((bad & 0xF0U) != 0) {  // only kBadNibble has high bits set: report the first one
      std::size_t at = 0;
      while (kHex[s[at]] != kBadNibble) ++at;
      const std::size_t column = static_cast<std::size_t>(rest.data() - l.data()) + at + 1;
      return fail("non-hex character " + printable(rest[at]) + " at column " +
                  std::to_string(column));
    }
    return Parsed::record;
  }
};

CaptureReader::CaptureReader(std::unique_ptr<Impl> impl) noexcept : impl_(std::move(impl)) {}
CaptureReader::CaptureReader(CaptureReader&&) noexcept = default;
CaptureReader& CaptureReader::operator=(CaptureReader&&) noexcept = default;
CaptureReader::~CaptureReader() = default;

namespace {

/// An empty or non-capture input named like a compressed one gets a hint: the content, not the
/// name, decides whether it is decompressed.
CaptureError with_zstd_name_hint(CaptureError e, bool compressed) {
  if (!compressed && e.errno_value == 0 && e.path.ends_with(".zst")) {
    e.message += " (the name ends in .zst, but the data does not start with the zstd magic number)";
  }
  return e;
}

}  // namespace

Expected<CaptureReader, CaptureError> CaptureReader::open(const std::string& path,
                                                          const CaptureReaderOptions& options) {
  if (const int spooled = spooled_input_fd(path); spooled >= 0) {
    // A stream read once into a temporary file (stream_inputs.hpp): read from its start, by a
    // descriptor of its own (its own offset), under the input's name.
    UniqueFd fd(::open(("/proc/self/fd/" + std::to_string(spooled)).c_str(), O_RDONLY | O_CLOEXEC));
    if (!fd) return Unexpected{CaptureError{path, 0, errno, "cannot reopen its temporary copy"}};
    return from_fd(std::move(fd), path == "-" ? std::string("<stdin>") : path, options);
  }
  if (path == "-") {
    // A duplicate, so that closing the reader leaves the process's stdin open.
    const int fd = ::fcntl(STDIN_FILENO, F_DUPFD_CLOEXEC, 0);
    if (fd < 0) return Unexpected{CaptureError{"<stdin>", 0, errno, "cannot use standard input"}};
    return from_fd(UniqueFd(fd), "<stdin>", options);
  }
  // A session directory stands for its one capture file (session_capture.hpp).
  auto file = resolve_capture_path(path);
  if (!file) return Unexpected{file.error()};
  UniqueFd fd(::open(file->c_str(), O_RDONLY | O_CLOEXEC));
  if (!fd) return Unexpected{CaptureError{*file, 0, errno, "cannot open"}};
  (void)::posix_fadvise(fd.get(), 0, 0, POSIX_FADV_SEQUENTIAL);
  return from_fd(std::move(fd), *file, options);
}

Expected<CaptureReader, CaptureError> CaptureReader::from_fd(UniqueFd fd, std::string name,
                                                             const CaptureReaderOptions& options) {
  auto impl = std::make_unique<Impl>();
  impl->path = std::move(name);
  impl->options = options;
  impl->options.buffer_bytes = std::max<std::size_t>(options.buffer_bytes, 4096);
  impl->options.max_line_bytes = std::max(options.max_line_bytes, impl->options.buffer_bytes);
  impl->fd = fd.release();
  impl->storage.resize(impl->options.buffer_bytes);
  impl->data = impl->storage.data();
  // The first buffer decides between plain text and zstd (by the magic number).
  if (CaptureError err; !impl->refill(err)) {
    impl->fatal = true;
    return Unexpected{err};
  }
  impl->detect_zstd(false);
  if (auto h = impl->read_header(); !h) {
    return Unexpected{with_zstd_name_hint(h.error(), impl->compressed_input)};
  }
  if (options.decompress_thread) impl->start_ahead();
  return CaptureReader(std::move(impl));
}

Expected<CaptureReader, CaptureError> CaptureReader::from_memory(
    std::string_view data, std::string name, const CaptureReaderOptions& options) {
  auto impl = std::make_unique<Impl>();
  impl->path = std::move(name);
  impl->options = options;
  impl->data = data.data();
  impl->end = data.size();
  impl->eof = true;
  impl->detect_zstd(true);
  if (impl->zstd) {
    impl->options.buffer_bytes = std::max<std::size_t>(options.buffer_bytes, 4096);
    impl->options.max_line_bytes = std::max(options.max_line_bytes, impl->options.buffer_bytes);
  }
  if (auto h = impl->read_header(); !h) {
    return Unexpected{with_zstd_name_hint(h.error(), impl->compressed_input)};
  }
  return CaptureReader(std::move(impl));
}

Expected<bool, CaptureError> CaptureReader::next(CaptureRecord& rec) {
  return impl_->next(rec);
}
const CaptureMetadata& CaptureReader::metadata() const noexcept {
  return impl_->metadata;
}
std::optional<std::string_view> CaptureReader::metadata_value(std::string_view key) const noexcept {
  for (const auto& [k, v] : impl_->metadata) {
    if (k == key) return std::string_view(v);
  }
  return std::nullopt;
}
const std::string& CaptureReader::path() const noexcept {
  return impl_->path;
}
std::size_t CaptureReader::line() const noexcept {
  return impl_->line;
}
std::uint64_t CaptureReader::records() const noexcept {
  return impl_->records;
}
std::uint64_t CaptureReader::skipped_records() const noexcept {
  return impl_->skipped;
}
std::uint64_t CaptureReader::bytes_consumed() const noexcept {
  return impl_->input_consumed();
}
bool CaptureReader::compressed() const noexcept {
  return impl_->compressed_input;
}
bool CaptureReader::fatal() const noexcept {
  return impl_->fatal;
}
bool CaptureReader::torn_last_line() const noexcept {
  return impl_->torn;
}
const std::string& CaptureReader::warning() const noexcept {
  return impl_->warning;
}

}  // namespace nightsky
