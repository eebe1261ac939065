#include "nightsky/protocol/slip.hpp"

#include "nightsky/protocol/protocol_config.hpp"

namespace nightsky::nsp {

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

SlipDecoder::SlipDecoder(std::size_t max_frame_bytes) : max_frame_bytes_(max_frame_bytes) {
  buf_.reserve(max_frame_bytes_);
}

void SlipDecoder::reset() noexcept {
  buf_.clear();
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
        while (i < n && p[i] != kFend) ++i;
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
        while (i < n && p[i] != kFend) ++i;
        if (i < n) {
          ++i;
          state_ = State::frame;  // the FEND that ends the bad frame starts the next one
        }
        break;
      }
      case State::frame: {
        // Copy the run up to the next special byte in one go: most bytes are plain data.
        std::size_t j = i;
        while (j < n && p[j] != kFend && p[j] != kFesc) ++j;
        const std::size_t run = j - i;
        if (run > max_frame_bytes_ - buf_.size()) {
          ++counters_.oversize;
          buf_.clear();
          state_ = State::discard;
          sink.on_error(SlipError::oversize);
          i = j;  // p[j] (if any) is handled by the discard state
          break;
        }
        buf_.insert(buf_.end(), p + i, p + j);
        i = j;
        if (i == n) break;
        if (p[i] == kFesc) {
          state_ = State::escape;
        } else if (!buf_.empty()) {  // FEND; empty frames (FEND FEND) are ignored
          ++counters_.frames;
          sink.on_frame(std::span<const std::uint8_t>(buf_.data(), buf_.size()));
          buf_.clear();
        }
        ++i;
        break;
      }
      case State::escape: {
        const std::uint8_t b = p[i];
        std::uint8_t decoded = 0;
        if (b == kTfend) {
          decoded = kFend;
        } else if (b == kTfesc) {
          decoded = kFesc;
        } else {
          ++counters_.bad_escapes;
          buf_.clear();
          // A FEND right after FESC still delimits: the next frame starts there.
          state_ = b == kFend ? State::frame : State::discard;
          ++i;
          sink.on_error(SlipError::bad_escape);
          break;
        }
        ++i;
        if (buf_.size() >= max_frame_bytes_) {
          ++counters_.oversize;
          buf_.clear();
          state_ = State::discard;
          sink.on_error(SlipError::oversize);
          break;
        }
        buf_.push_back(decoded);
        state_ = State::frame;
        break;
      }
    }
  }
}

}  // namespace nightsky::nsp
