// COMBINATION / READ_RESULT replies (st16-protocol.md "Commands used here", "Result image"):
// the tracker sends the selected fields of its result image in one or more frames, each a u16 LE
// image offset followed by image bytes; every frame but the last has P clear. This header places
// the chunks, decides completeness, and reads the fields as sent. The quaternion is kept raw:
// its order and direction are converted once, at the protocol boundary, by the caller
// (core/rotation.hpp, TrackerConvention), never here.
#pragma once

#include "nightsky/protocol/layer.hpp"

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "nightsky/protocol/protocol_config.hpp"

namespace nightsky::nsp {

struct HardwareTelemetry {
  std::int16_t detector_temp_raw = 0;    ///< raw units (telemetry +0x0C)
  std::uint16_t processor_temp_raw = 0;  ///< raw units (telemetry +0x0E)
  std::uint32_t status = 0;              ///< raw (telemetry +0x10)
  friend bool operator==(const HardwareTelemetry&, const HardwareTelemetry&) = default;
};

/// One result image as sent. Fields not selected are zero (hw: nullopt).
struct TrackerSolution {
  std::uint32_t sequence = 0;     ///< tracker's sequence number
  std::uint32_t return_code = 0;  ///< bit flags; valid attitude when ProtocolConfig::valid_mask set
  std::array<double, 4>
      q_raw{};  ///< as sent (S3S manual: J2000 -> sensor, scalar first; unconverted)
  std::array<double, 3> omega_rad_s{};  ///< angular velocity, sensor frame, rad/s
  double epoch_s = 0.0;  ///< tracker's time tag, seconds on its own clock (origin undocumented)
  std::optional<HardwareTelemetry> hw;  ///< present when kSelHardwareTelemetry was selected
  friend bool operator==(const TrackerSolution&, const TrackerSolution&) = default;
};

/// A result-image field this module knows: its selection bit and where it lives.
struct ResultField {
  std::uint32_t selection_bit;
  std::size_t offset;  ///< bytes from the image start
  std::size_t bytes;
};

inline constexpr std::array<ResultField, 6> kResultFields = {{
    {kSelSequence, kOffSequence, kSequenceBytes},
    {kSelReturnCode, kOffReturnCode, kReturnCodeBytes},
    {kSelQuaternion, kOffQuaternion, kQuaternionBytes},
    {kSelAngularVelocity, kOffAngularVelocity, kAngularVelocityBytes},
    {kSelEpoch, kOffEpoch, kEpochBytes},
    {kSelHardwareTelemetry, kOffHardwareTelemetry, kHwTelemetryBytes},
}};

/// Bytes of the image this module reads (0x00 .. end of hardware telemetry). Selection bits
/// beyond these (statistics, centroids, ...) have no public offsets: their bytes are accepted
/// and ignored, and they do not count towards completeness.
inline constexpr std::size_t kKnownResultImageBytes = kOffHardwareTelemetry + kHwTelemetryBytes;

/// End offset of the last known field the selection asks for (0 when none).
std::size_t result_image_bytes(std::uint32_t selection) noexcept;

/// Reassembles one reply. Chunks may arrive in any order and overlap (a later chunk overwrites);
/// complete() once the final (P set) frame has arrived and every selected known field is covered.
class ResultAssembler {
 public:
  enum class ChunkStatus : std::uint8_t {
    accepted,
    malformed,  ///< shorter than the u16 offset: nothing placed
  };

  explicit ResultAssembler(std::uint32_t selection = 0) noexcept { reset(selection); }

  /// Starts a new reply for the selection the request asked for.
  void reset(std::uint32_t selection) noexcept;
  /// The chunk offset of image byte 0 (ProtocolConfig::image_base_offset); kept across reset().
  void set_image_base(int image_base_offset) noexcept { image_base_ = image_base_offset; }

  /// One reply frame's data (u16 LE offset, then image bytes); final_frame = the frame's P bit.
  ChunkStatus add_chunk(std::span<const std::uint8_t> data, bool final_frame) noexcept;

  bool final_seen() const noexcept { return final_seen_; }
  /// Every selected known field fully covered (whether or not the final frame has arrived).
  bool fields_covered() const noexcept {
    return (covered_[0] & required_[0]) == required_[0] &&
           (covered_[1] & required_[1]) == required_[1];
  }
  bool complete() const noexcept { return final_seen_ && fields_covered(); }
  std::uint32_t selection() const noexcept { return selection_; }
  std::size_t chunks() const noexcept { return chunks_; }
  /// The known part of the image (kKnownResultImageBytes); uncovered bytes are zero.
  std::span<const std::uint8_t> image() const noexcept { return image_; }

 private:
  // One bit per image byte (bit i % 64 of word i / 64), so that a chunk marks its bytes and
  // completeness is checked with a few word operations rather than a loop over bytes.
  using ByteMask = std::array<std::uint64_t, (kKnownResultImageBytes + 63) / 64>;
  static_assert(kKnownResultImageBytes <= 128, "fields_covered() checks two words");
  /// Sets the bits of bytes [begin, end), end <= 128.
  static void mark(ByteMask& mask, std::size_t begin, std::size_t end) noexcept;

  std::array<std::uint8_t, kKnownResultImageBytes> image_{};
  ByteMask covered_{};   ///< bytes placed by a chunk
  ByteMask required_{};  ///< bytes of the selected known fields (none for selection_ 0)
  std::uint32_t selection_ = 0;
  std::size_t chunks_ = 0;
  int image_base_ = 0;
  bool final_seen_ = false;
};

/// Reads the selected known fields of an image. nullopt when the image is too short for one.
std::optional<TrackerSolution> parse_result_image(std::span<const std::uint8_t> image,
                                                  std::uint32_t selection) noexcept;

// Simulator side: the inverse of the above.

/// The image holding the selected known fields of s, result_image_bytes(selection) long.
std::vector<std::uint8_t> encode_result_image(const TrackerSolution& s, std::uint32_t selection);

/// Wire bytes of each reply frame for a COMBINATION (or READ_RESULT: command) request. With ack,
/// the selected fields are sent as chunks of at most max_chunk image bytes (clamped to
/// 1 .. cfg.max_data_bytes - 2), all frames but the last with P clear. Without ack: one NACK frame
/// (A clear, P set, no data). Chunk offsets are sent as image offset + cfg.image_base_offset
/// (u16 arithmetic): a simulated tracker with another image base.
std::vector<std::vector<std::uint8_t>> make_combination_reply_frames(
    const ProtocolConfig& cfg, const TrackerSolution& s, std::uint32_t selection,
    std::size_t max_chunk, bool ack, std::uint8_t command = kCmdCombination);

/// Reply frames for a READ_RESULT request as COSMOS sends it (docs/protocol.md "READ_RESULT"):
/// `length` bytes of the stored result image from image offset `address`, echoing kCmdReadResult,
/// in chunks of at most max_chunk bytes; bytes beyond the known image are zero.
std::vector<std::vector<std::uint8_t>> make_read_result_reply_frames(
    const ProtocolConfig& cfg, std::span<const std::uint8_t> image, std::size_t address,
    std::size_t length, std::size_t max_chunk);

}  // namespace nightsky::nsp
