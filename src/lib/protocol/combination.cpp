#include "nightsky/protocol/combination.hpp"

#include <algorithm>

#include "nightsky/protocol/little_endian.hpp"
#include "nightsky/protocol/nsp.hpp"

namespace nightsky::nsp {

std::size_t result_image_bytes(std::uint32_t selection) noexcept {
  std::size_t end = 0;
  for (const ResultField& f : kResultFields) {
    if ((selection & f.selection_bit) != 0) end = std::max(end, f.offset + f.bytes);
  }
  return end;
}

namespace {

/// Bits [b, e) of a word, 0 <= b, e <= 64 (none when b >= e).
constexpr std::uint64_t bit_range(std::size_t b, std::size_t e) noexcept {
  if (b >= e) return 0;
  const std::uint64_t below_e = e == 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << e) - 1;
  return below_e & ~((std::uint64_t{1} << b) - 1);  // b < e <= 64, so b < 64
}

}  // namespace

void ResultAssembler::mark(ByteMask& mask, std::size_t begin, std::size_t end) noexcept {
  // Bytes [begin, end) of the image are bits [begin, end) of the two words, split at 64.
  mask[0] |= bit_range(std::min<std::size_t>(begin, 64), std::min<std::size_t>(end, 64));
  mask[1] |= bit_range(std::max<std::size_t>(begin, 64) - 64, std::max<std::size_t>(end, 64) - 64);
}

void ResultAssembler::reset(std::uint32_t selection) noexcept {
  image_.fill(0);
  covered_ = {};
  if (selection != selection_) {  // a link asks for the same fields every time: keep required_
    required_ = {};
    for (const ResultField& f : kResultFields) {
      if ((selection & f.selection_bit) != 0) mark(required_, f.offset, f.offset + f.bytes);
    }
  }
  selection_ = selection;
  chunks_ = 0;
  final_seen_ = false;
}

ResultAssembler::ChunkStatus ResultAssembler::add_chunk(std::span<const std::uint8_t> data,
                                                        bool final_frame) noexcept {
  if (data.size() < kChunkOffsetBytes) return ChunkStatus::malformed;
  // The image starts at chunk offset image_base_ (u16 arithmetic: a base of -2 puts image byte 0
  // at chunk offset 0xFFFE).
  const std::size_t offset = static_cast<std::uint16_t>(le::load_u16(data.data()) - image_base_);
  const auto bytes = data.subspan(kChunkOffsetBytes);
  // Only the known part is kept; bytes of fields without public offsets are dropped here.
  if (offset < kKnownResultImageBytes) {
    const std::size_t n = std::min(bytes.size(), kKnownResultImageBytes - offset);
    std::copy_n(bytes.begin(), n, image_.begin() + static_cast<std::ptrdiff_t>(offset));
    mark(covered_, offset, offset + n);
  }
  ++chunks_;
  if (final_frame) final_seen_ = true;
  return ChunkStatus::accepted;
}

std::optional<TrackerSolution> parse_result_image(std::span<const std::uint8_t> image,
                                                  std::uint32_t selection) noexcept {
  if (image.size() < result_image_bytes(selection)) return std::nullopt;
  const std::uint8_t* p = image.data();
  TrackerSolution s;
  if ((selection & kSelSequence) != 0) s.sequence = le::load_u32(p + kOffSequence);
  if ((selection & kSelReturnCode) != 0) s.return_code = le::load_u32(p + kOffReturnCode);
  if ((selection & kSelQuaternion) != 0) {
    for (std::size_t i = 0; i < 4; ++i) s.q_raw[i] = le::load_f64(p + kOffQuaternion + 8 * i);
  }
  if ((selection & kSelAngularVelocity) != 0) {
    for (std::size_t i = 0; i < 3; ++i) {
      s.omega_rad_s[i] = le::load_f64(p + kOffAngularVelocity + 8 * i);
    }
  }
  if ((selection & kSelEpoch) != 0) s.epoch_s = le::load_f64(p + kOffEpoch);
  if ((selection & kSelHardwareTelemetry) != 0) {
    const std::uint8_t* hw = p + kOffHardwareTelemetry;
    s.hw =
        HardwareTelemetry{static_cast<std::int16_t>(le::load_u16(hw + kHwDetectorTempOff)),
                          le::load_u16(hw + kHwProcessorTempOff), le::load_u32(hw + kHwStatusOff)};
  }
  return s;
}

std::vector<std::uint8_t> encode_result_image(const TrackerSolution& s, std::uint32_t selection) {
  std::vector<std::uint8_t> image(result_image_bytes(selection), 0);
  std::uint8_t* p = image.data();
  if ((selection & kSelSequence) != 0) le::store_u32(p + kOffSequence, s.sequence);
  if ((selection & kSelReturnCode) != 0) le::store_u32(p + kOffReturnCode, s.return_code);
  if ((selection & kSelQuaternion) != 0) {
    for (std::size_t i = 0; i < 4; ++i) le::store_f64(p + kOffQuaternion + 8 * i, s.q_raw[i]);
  }
  if ((selection & kSelAngularVelocity) != 0) {
    for (std::size_t i = 0; i < 3; ++i) {
      le::store_f64(p + kOffAngularVelocity + 8 * i, s.omega_rad_s[i]);
    }
  }
  if ((selection & kSelEpoch) != 0) le::store_f64(p + kOffEpoch, s.epoch_s);
  if ((selection & kSelHardwareTelemetry) != 0) {
    const HardwareTelemetry hw = s.hw.value_or(HardwareTelemetry{});
    std::uint8_t* t = p + kOffHardwareTelemetry;
    le::store_u16(t + kHwDetectorTempOff, static_cast<std::uint16_t>(hw.detector_temp_raw));
    le::store_u16(t + kHwProcessorTempOff, hw.processor_temp_raw);
    le::store_u32(t + kHwStatusOff, hw.status);
  }
  return image;
}

std::vector<std::vector<std::uint8_t>> make_combination_reply_frames(
    const ProtocolConfig& cfg, const TrackerSolution& s, std::uint32_t selection,
    std::size_t max_chunk, bool ack, std::uint8_t command) {
  std::vector<std::vector<std::uint8_t>> frames;
  if (!ack) {
    frames.push_back(make_reply(cfg, command, /*ack=*/false, /*final_frame=*/true, {}));
    return frames;
  }
  const std::vector<std::uint8_t> image = encode_result_image(s, selection);

  // Byte ranges of the selected fields, contiguous ones merged (kResultFields is in offset order).
  struct Range {
    std::size_t begin, end;
  };
  std::vector<Range> ranges;
  for (const ResultField& f : kResultFields) {
    if ((selection & f.selection_bit) == 0) continue;
    if (!ranges.empty() && ranges.back().end == f.offset) {
      ranges.back().end = f.offset + f.bytes;
    } else {
      ranges.push_back({f.offset, f.offset + f.bytes});
    }
  }
  if (ranges.empty()) ranges.push_back({0, 0});  // nothing known selected: one empty chunk

  const std::size_t data_limit =
      cfg.max_data_bytes > kChunkOffsetBytes ? cfg.max_data_bytes - kChunkOffsetBytes : 1;
  const std::size_t chunk = std::clamp<std::size_t>(max_chunk, 1, data_limit);

  struct Piece {
    std::size_t offset, bytes;
  };
  std::vector<Piece> pieces;
  for (const Range& r : ranges) {
    std::size_t at = r.begin;
    do {
      const std::size_t n = std::min(chunk, r.end - at);
      pieces.push_back({at, n});
      at += n;
    } while (at < r.end);
  }

  std::vector<std::uint8_t> data;
  for (std::size_t i = 0; i < pieces.size(); ++i) {
    data.assign(kChunkOffsetBytes, 0);
    le::store_u16(data.data(), static_cast<std::uint16_t>(static_cast<int>(pieces[i].offset) +
                                                          cfg.image_base_offset));
    const auto from = image.begin() + static_cast<std::ptrdiff_t>(pieces[i].offset);
    data.insert(data.end(), from, from + static_cast<std::ptrdiff_t>(pieces[i].bytes));
    frames.push_back(make_reply(cfg, command, /*ack=*/true, i + 1 == pieces.size(), data));
  }
  return frames;
}

std::vector<std::vector<std::uint8_t>> make_read_result_reply_frames(
    const ProtocolConfig& cfg, std::span<const std::uint8_t> image, std::size_t address,
    std::size_t length, std::size_t max_chunk) {
  std::vector<std::vector<std::uint8_t>> frames;
  const std::size_t data_limit =
      cfg.max_data_bytes > kChunkOffsetBytes ? cfg.max_data_bytes - kChunkOffsetBytes : 1;
  const std::size_t chunk = std::clamp<std::size_t>(max_chunk, 1, data_limit);
  std::size_t at = address;
  const std::size_t end = address + length;
  std::vector<std::uint8_t> data;
  do {
    const std::size_t n = std::min(chunk, end - at);
    data.assign(kChunkOffsetBytes, 0);
    le::store_u16(data.data(),
                  static_cast<std::uint16_t>(static_cast<int>(at) + cfg.image_base_offset));
    for (std::size_t i = at; i < at + n; ++i)
      data.push_back(i < image.size() ? image[i] : std::uint8_t{0});
    at += n;
    frames.push_back(make_reply(cfg, kCmdReadResult, /*ack=*/true, at >= end, data));
  } while (at < end);
  return frames;
}

}  // namespace nightsky::nsp
