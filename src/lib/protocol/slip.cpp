#include "nightsky/protocol/slip.hpp"

#include <bit>
#include <cstring>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "nightsky/protocol/protocol_config.hpp"

namespace nightsky::nsp {
namespace {

constexpr std::uint64_t kOnes = 0x0101'0101'0101'0101;
constexpr std::uint64_t kLow7 = 0x7F * kOnes;

/// The high bit of each zero byte of x, exactly: a byte's low seven bits plus 0x7F reach its
/// high bit (never the next byte) unless they are all zero, and OR-ing in the byte itself
/// covers its own high bit; the bytes whose high bit is still clear were zero.
constexpr std::uint64_t zero_bytes(std::uint64_t x) noexcept {
  return ~(((x & kLow7) + kLow7) | x | kLow7);
}

/// High bits of the FEND and FESC bytes of w.
constexpr std::uint64_t special_bytes(std::uint64_t w) noexcept {
  return zero_bytes(w ^ (kFend * kOnes)) | zero_bytes(w ^ (kFesc * kOnes));
}

std::uint64_t load_word(const std::uint8_t* p) noexcept {
  std::uint64_t w;
  std::memcpy(&w, p, sizeof w);
  return w;
}

/// Index of the first FEND or FESC in p[i, n), or n. Plain data is most of every frame, so it
/// is scanned sixteen (SSE2) or eight (a little-endian word: p[i] in the low byte, so the lowest
/// flagged byte is the first special one) bytes per step.
std::size_t find_special(const std::uint8_t* p, std::size_t i, std::size_t n) noexcept {
#if defined(__SSE2__)
  for (; n - i >= 16; i += 16) {
    const __m128i v = _mm_loadu_si128(reinterpret_cast<const __m128i*>(p + i));
    const __m128i hit = _mm_or_si128(_mm_cmpeq_epi8(v, _mm_set1_epi8(static_cast<char>(kFend))),
                                     _mm_cmpeq_epi8(v, _mm_set1_epi8(static_cast<char>(kFesc))));
    const auto mask = static_cast<unsigned>(_mm_movemask_epi8(hit));  // bit k: p[i + k]
    if (mask != 0) return i + static_cast<std::size_t>(std::countr_zero(mask));
  }
#endif
  if constexpr (std::endian::native == std::endian::little) {
    for (; n - i >= 8; i += 8) {
      const std::uint64_t hits = special_bytes(load_word(p + i));
      if (hits != 0) return i + static_cast<std::size_t>(std::countr_zero(hits)) / 8;
    }
    if (i < n && n >= 8) {
      // Fewer than eight left: reload the last eight bytes of the input and shift out those
      // before i, which were scanned already (zero_bytes is exact per byte, so they cannot
      // disturb the others).
      const std::size_t skip = 8 - (n - i);
      const std::uint64_t hits = special_bytes(load_word(p + n - 8)) >> (8 * skip);
      return hits != 0 ? i + static_cast<std::size_t>(std::countr_zero(hits)) / 8 : n;
    }
  }
  while (i < n && p[i] != kFend && p[i] != kFesc) ++i;
  return i;
}

/// Index of the first FEND in p[i, n), or n.
std::size_t find_fend(const std::uint8_t* p, std::size_t i, std::size_t n) noexcept {
  if (i == n) return n;
  const void* at = std::memchr(p + i, kFend, n - i);
  return at == nullptr ? n : static_cast<std::size_t>(static_cast<const std::uint8_t*>(at) - p);
}

/// The byte that FESC followed by b stands for (TFEND: FEND, TFESC: FESC), or -1 for a bad escape.
int unescaped(std::uint8_t b) noexcept {
  return b == kTfend ? kFend : b == kTfesc ? kFesc : -1;
}

}  // namespace

void slip_encode_append(std::span<const std::uint8_t> payload, std::vector<std::uint8_t>& out) {
  out.reserve(out.size() + payload.size() + 2 + payload.size() / 16);
  out.push_back(kFend);
  for (std::uint8_t b : payload) {
    if (b == kFend) {
      out.push_back(kFesc);
      out.push_back(kTfend);
    } else if (b == kFesc) {
      out.push_back(kFesc);
      out.push_back(kTfesc);
    } else {
      out.push_back(b);
    }
  }
  out.push_back(kFend);
}

std::vector<std::uint8_t> slip_encode(std::span<const std::uint8_t> payload) {
  std::vector<std::uint8_t> out;
  slip_encode_append(payload, out);
  return out;
}

std::string_view to_string(SlipError e) noexcept {
  switch (e) {
    case SlipError::junk:
      return "junk";
    case SlipError::bad_escape:
      return "bad_escape";
    case SlipError::oversize:
      return "oversize";
  }
  return "unknown";
}

SlipDecoder::SlipDecoder(std::size_t max_frame_bytes)
    : max_frame_bytes_(max_frame_bytes), buf_(max_frame_bytes) {}

void SlipDecoder::reset() noexcept {
  len_ = 0;
  state_ = State::hunt;
  junk_reported_ = false;
}

void SlipDecoder::feed(std::span<const std::uint8_t> bytes, SlipSink& sink) {
  const std::uint8_t* p = bytes.data();
  const std::size_t n = bytes.size();
  counters_.bytes += n;
  std::size_t i = 0;
  while (i < n) {
    switch (state_) {
      case State::hunt: {
        // Bytes before the first FEND (e.g. the tail of a frame sent before the port was
        // opened) cannot be framed; one event for the whole run, however it is split.
        const std::size_t start = i;
        i = find_fend(p, i, n);
        if (!junk_reported_ && i > start) {
          junk_reported_ = true;
          ++counters_.junk_runs;
          sink.on_error(SlipError::junk);
        }
        if (i < n) {
          ++i;  // the FEND opens the first frame
          state_ = State::frame;
          junk_reported_ = false;
        }
        break;
      }
      case State::discard: {
        i = find_fend(p, i, n);
        if (i < n) {
          ++i;
          state_ = State::frame;  // the FEND that ends the bad frame starts the next one
        }
        break;
      }
      case State::frame: {
        // Take the run up to the next special byte in one go: most bytes are plain data.
        const std::size_t j = find_special(p, i, n);
        const std::size_t run = j - i;
        if (run > max_frame_bytes_ - len_) {
          ++counters_.oversize;
          len_ = 0;
          state_ = State::discard;
          sink.on_error(SlipError::oversize);
          i = j;  // p[j] (if any) is handled by the discard state
          break;
        }
        if (len_ == 0 && j < n && p[j] == kFend) {
          // A whole unescaped frame inside this input: the sink sees it in place, exactly the
          // bytes the copy below would have assembled. Empty frames (FEND FEND) are ignored.
          if (run != 0) {
            ++counters_.frames;
            sink.on_frame(std::span<const std::uint8_t>(p + i, run));
          }
          i = j + 1;
          break;
        }
        if (run != 0) {
          std::memcpy(buf_.data() + len_, p + i, run);
          len_ += run;
        }
        i = j;
        if (i == n) break;
        if (p[i] == kFesc) {
          state_ = State::escape;
        } else if (len_ != 0) {  // FEND; empty frames (FEND FEND) are ignored
          ++counters_.frames;
          sink.on_frame(std::span<const std::uint8_t>(buf_.data(), len_));
          len_ = 0;
        }
        ++i;
        break;
      }
      case State::escape: {
        const std::uint8_t b = p[i];
        const int decoded = unescaped(b);
        if (decoded < 0) {
          ++counters_.bad_escapes;
          len_ = 0;
          // A FEND right after FESC still delimits: the next frame starts there.
          state_ = b == kFend ? State::frame : State::discard;
          ++i;
          sink.on_error(SlipError::bad_escape);
          break;
        }
        ++i;
        if (len_ >= max_frame_bytes_) {
          ++counters_.oversize;
          len_ = 0;
          state_ = State::discard;
          sink.on_error(SlipError::oversize);
          break;
        }
        buf_[len_++] = static_cast<std::uint8_t>(decoded);
        state_ = State::frame;
        break;
      }
    }
  }
}

}  // namespace nightsky::nsp
