// SLIP framing of the NSP link (st16-protocol.md "Framing"; RFC 1055 byte values): FEND
// delimits frames, FESC TFEND / FESC TFESC stand for FEND / FESC inside a frame. The decoder is
// the middle of the three serial layers (style.md): bytes in, frames and errors out, no I/O, so
// that live acquisition and capture replay decode identically.
#pragma once

#include "nightsky/protocol/layer.hpp"

#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>
#include <type_traits>
#include <vector>

namespace nightsky::nsp {

/// Appends FEND, payload with FEND/FESC escaped, FEND to out.
void slip_encode_append(std::span<const std::uint8_t> payload, std::vector<std::uint8_t>& out);

/// FEND, escaped payload, FEND.
std::vector<std::uint8_t> slip_encode(std::span<const std::uint8_t> payload);

/// A framing event. Each is reported once; the decoder then resynchronises on the next FEND.
enum class SlipError : std::uint8_t {
  junk,        ///< a run of bytes before the first FEND of the stream (one event per run)
  bad_escape,  ///< FESC followed by anything but TFEND/TFESC; the frame is dropped
  oversize,    ///< more than max_frame_bytes unescaped bytes; dropped until the next FEND
};

std::string_view to_string(SlipError e) noexcept;

/// Receives decoded frames and framing errors. The frame span is valid only during the call;
/// a sink must not feed the same decoder from inside a callback.
class SlipSink {
 public:
  virtual void on_frame(std::span<const std::uint8_t> frame) = 0;
  virtual void on_error(SlipError error) = 0;

 protected:
  ~SlipSink() = default;
};

struct SlipCounters {
  std::uint64_t bytes = 0;        ///< bytes fed
  std::uint64_t frames = 0;       ///< non-empty frames delivered
  std::uint64_t junk_runs = 0;    ///< SlipError::junk events
  std::uint64_t bad_escapes = 0;  ///< SlipError::bad_escape events
  std::uint64_t oversize = 0;     ///< SlipError::oversize events
};

/// Byte-fed SLIP decoder. A frame may be split across any number of feed() calls. Memory is
/// bounded by max_frame_bytes whatever the input (noise of any length is dropped as it arrives).
class SlipDecoder {
 public:
  /// max_frame_bytes: the longest unescaped frame accepted (NSP: see nsp::max_message_bytes).
  explicit SlipDecoder(std::size_t max_frame_bytes);

  void feed(std::span<const std::uint8_t> bytes, SlipSink& sink);

  /// feed() with two callables: on_frame(std::span<const std::uint8_t>), on_error(SlipError).
  template <class OnFrame, class OnError>
  void feed(std::span<const std::uint8_t> bytes, OnFrame&& on_frame, OnError&& on_error);

  /// Forgets any partial frame and returns to the start-of-stream state (bytes before the next
  /// FEND are junk again): for a reopened port or a new capture.
  void reset() noexcept;

  /// Unescaped bytes of the frame in progress (0 between frames and while resynchronising).
  std::size_t partial_bytes() const noexcept { return len_; }
  /// Bytes of an unfinished frame have been received (what a stream cut off now would lose).
  bool has_partial_frame() const noexcept {
    return state_ == State::escape || (state_ == State::frame && len_ != 0);
  }
  /// True once a FEND has been seen since construction or reset().
  bool synchronised() const noexcept { return state_ != State::hunt; }
  std::size_t max_frame_bytes() const noexcept { return max_frame_bytes_; }
  const SlipCounters& counters() const noexcept { return counters_; }

 private:
  enum class State : std::uint8_t {
    hunt,     ///< before the first FEND: junk
    discard,  ///< after an error, until the next FEND
    frame,    ///< inside a frame
    escape,   ///< inside a frame, after FESC
  };

  template <class OnFrame, class OnError>
  class Callbacks final : public SlipSink {
   public:
    Callbacks(OnFrame& f, OnError& e) : f_(f), e_(e) {}
    void on_frame(std::span<const std::uint8_t> frame) override { f_(frame); }
    void on_error(SlipError error) override { e_(error); }

   private:
    OnFrame& f_;
    OnError& e_;
  };

  std::size_t max_frame_bytes_;
  /// Sized max_frame_bytes_ once; [0, len_) is the frame in progress. A frame that arrives whole
  /// in one feed() without escapes is handed out in place and never copied here.
  std::vector<std::uint8_t> buf_;
  std::size_t len_ = 0;
  State state_ = State::hunt;
  bool junk_reported_ = false;  ///< the current junk run has been reported
  SlipCounters counters_;
};

template <class OnFrame, class OnError>
void SlipDecoder::feed(std::span<const std::uint8_t> bytes, OnFrame&& on_frame,
                       OnError&& on_error) {
  Callbacks<std::remove_reference_t<OnFrame>, std::remove_reference_t<OnError>> sink(on_frame,
                                                                                     on_error);
  feed(bytes, sink);
}

}  // namespace nightsky::nsp
