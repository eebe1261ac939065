// Every number of the ST-16RT2 NSP link in one place (st16-protocol.md). The vendor ICD is not
// public: these are the values that agree across public Sinclair drivers, kept as defaults that
// configuration can override, so that a correction against the ICD touches nothing else.
#pragma once

#include "nightsky/protocol/layer.hpp"

#include <cstddef>
#include <cstdint>

#include "nightsky/core/rotation.hpp"

namespace nightsky::nsp {

// SLIP framing (RFC 1055 byte values).
inline constexpr std::uint8_t kFend = 0xC0;
inline constexpr std::uint8_t kFesc = 0xDB;
inline constexpr std::uint8_t kTfend = 0xDC;
inline constexpr std::uint8_t kTfesc = 0xDD;

// Message control field bits.
inline constexpr std::uint8_t kMcfPoll = 0x80;  ///< P: reply wanted; in a reply, the final frame
inline constexpr std::uint8_t kMcfB = 0x40;
inline constexpr std::uint8_t kMcfAck = 0x20;  ///< A: in a reply, set = ACK, clear = NACK
inline constexpr std::uint8_t kMcfCommandMask = 0x1F;

// Command codes.
inline constexpr std::uint8_t kCmdPing = 0x00;
inline constexpr std::uint8_t kCmdInit = 0x01;
inline constexpr std::uint8_t kCmdPeek = 0x02;
inline constexpr std::uint8_t kCmdPoke = 0x03;
inline constexpr std::uint8_t kCmdTelemetry = 0x04;
inline constexpr std::uint8_t kCmdCrc = 0x06;
inline constexpr std::uint8_t kCmdGo = 0x0B;
inline constexpr std::uint8_t kCmdReadResult = 0x0D;
inline constexpr std::uint8_t kCmdReadImage = 0x10;
inline constexpr std::uint8_t kCmdCombination = 0x12;

// Message layout: dst, src, mcf, data..., crc16 LE.
inline constexpr std::size_t kHeaderBytes = 3;
inline constexpr std::size_t kCrcBytes = 2;
inline constexpr std::size_t kMinMessageBytes = kHeaderBytes + kCrcBytes;

// Result-selection bits (COMBINATION / READ_RESULT).
inline constexpr std::uint32_t kSelSequence = 0x001;
inline constexpr std::uint32_t kSelReturnCode = 0x002;
inline constexpr std::uint32_t kSelQuaternion = 0x004;
inline constexpr std::uint32_t kSelAngularVelocity = 0x008;
inline constexpr std::uint32_t kSelEpoch = 0x010;
inline constexpr std::uint32_t kSelHardwareTelemetry = 0x020;

// Result image offsets (operational image, little-endian).
inline constexpr std::size_t kOffSequence = 0x00;         ///< u32
inline constexpr std::size_t kOffReturnCode = 0x04;       ///< u32
inline constexpr std::size_t kOffQuaternion = 0x08;       ///< 4 x f64, scalar first per S3S manual
inline constexpr std::size_t kOffAngularVelocity = 0x28;  ///< 3 x f64, rad/s, sensor frame
inline constexpr std::size_t kOffEpoch = 0x40;            ///< f64, tracker clock seconds
inline constexpr std::size_t kOffHardwareTelemetry = 0x48;
inline constexpr std::size_t kHwDetectorTempOff = 0x0C;   ///< i16, raw units, from telemetry start
inline constexpr std::size_t kHwProcessorTempOff = 0x0E;  ///< u16, raw units
inline constexpr std::size_t kHwStatusOff = 0x10;         ///< u32
inline constexpr std::size_t kHwTelemetryBytes = 0x14;

// Return-code flags.
inline constexpr std::uint32_t kRcConsistentSolution = 0x40;

// Sizes of the result-image fields above (their types, st16-protocol.md "Result image").
inline constexpr std::size_t kSequenceBytes = 4;             ///< u32
inline constexpr std::size_t kReturnCodeBytes = 4;           ///< u32
inline constexpr std::size_t kQuaternionBytes = 4 * 8;       ///< 4 x f64
inline constexpr std::size_t kAngularVelocityBytes = 3 * 8;  ///< 3 x f64
inline constexpr std::size_t kEpochBytes = 8;                ///< f64
/// Each COMBINATION / READ_RESULT reply frame's data starts with a u16 LE image offset.
inline constexpr std::size_t kChunkOffsetBytes = 2;
/// The selection is sent as the low 3 bytes (LE) of a u32 (st16-protocol.md "Commands used here").
inline constexpr std::size_t kSelectionWireBytes = 3;
inline constexpr std::uint32_t kSelectionWireMask = 0x00FF'FFFF;
/// READ_RESULT request data, the one layout nightsky reads and sends (COSMOS's host driver:
/// docs/protocol.md "READ_RESULT"): u16 LE image address, u16 LE length.
inline constexpr std::size_t kReadResultRequestBytes = 4;

// Result-selection bits whose image offsets are not publicly known (not parsed here).
inline constexpr std::uint32_t kSelStatistics = 0x040;
inline constexpr std::uint32_t kSelImageTelemetry = 0x080;
inline constexpr std::uint32_t kSelErs = 0x100;
inline constexpr std::uint32_t kSelCentroids = 0x200;
inline constexpr std::uint32_t kSelMatching = 0x400;
inline constexpr std::uint32_t kSelSelfTest = 0x800;

// GO flags (COMBINATION request byte 0).
inline constexpr std::uint8_t kGoOn = 0x01;
inline constexpr std::uint8_t kGoLoadNand = 0x02;
inline constexpr std::uint8_t kGoNotOff = 0x04;
inline constexpr std::uint8_t kGoCommand = 0x08;
inline constexpr std::uint8_t kGoTest = 0x10;
inline constexpr std::uint8_t kGoNoReset = 0x20;

/// Unit of the hardware telemetry's detector temperature (+0x0C, signed 16 bit): 0.1 deg C per
/// count. The public material names no unit ("raw units", the protocol notes); 0.1 deg C is the
/// assumption nightsky makes (its simulator writes it, the report and the thermal slope read
/// it). Correct it here against the vendor ICD: nothing else holds the number.
inline constexpr double kDetectorTempDegCPerCount = 0.1;

// The COSMOS/core Sinclair driver's temperature conversions (its debug prints; docs/protocol.md):
// detector `(raw >> 4) / 16` deg C, processor `25 + (raw - 0x32) * 1.5` deg C.
inline constexpr int kCosmosDetectorShift = 4;
inline constexpr double kCosmosDetectorCountsPerDegC = 16.0;
inline constexpr double kCosmosProcessorBaseDegC = 25.0;
inline constexpr int kCosmosProcessorZeroCount = 0x32;
inline constexpr double kCosmosProcessorDegCPerCount = 1.5;

/// The image offsets public sources use besides 0: COSMOS's hand decoders read the result image
/// 2 bytes early in one place and 2 bytes late in another ("off by 2 bytes").
inline constexpr int kImageBaseCandidates[] = {0, -2, 2};

/// INIT -> PING delay the public drivers wait (st16-protocol.md "Start-up sequence").
inline constexpr double kInitToPingDelayMs = 10.0;

/// How a raw hardware-telemetry temperature becomes deg C ([tracker] *_temp_*).
enum class TempFormula : std::uint8_t {
  linear,  ///< scale_degC_per_count * raw + offset_degC
  cosmos,  ///< the COSMOS driver's formula for that sensor (constants above)
};
struct TempConversion {
  TempFormula formula = TempFormula::linear;
  double scale_degC_per_count = 1.0;  ///< linear only
  double offset_degC = 0.0;           ///< linear only
};

/// Link parameters that configuration may override (config key in brackets).
struct ProtocolConfig {
  std::uint8_t host_address = 0x11;     ///< [protocol.host_address]
  std::uint8_t tracker_address = 0x0E;  ///< [protocol.tracker_address]
  /// [protocol.go_flags] the operational set (docs/protocol.md)
  std::uint8_t go_flags = kGoOn | kGoLoadNand | kGoNotOff | kGoCommand | kGoNoReset;
  /// [protocol.selection] 24-bit result selection
  std::uint32_t selection =
      kSelSequence | kSelReturnCode | kSelQuaternion | kSelAngularVelocity | kSelEpoch;
  std::uint32_t valid_mask = kRcConsistentSolution;  ///< [protocol.valid_mask] all bits must be set
  std::uint32_t init_address = 0x00002000;  ///< [protocol.init_address] INIT application start
  std::size_t max_data_bytes = 2048;        ///< [protocol.max_data_bytes] longer frames are errors
  std::int64_t latency_ns = 0;              ///< [protocol.latency_ns] added to each time tag
  /// [protocol.image_base_offset] the reply-chunk offset at which the result image starts: a
  /// field documented at offset F arrives at chunk offset F + image_base_offset (u16 arithmetic).
  /// 0 per st16-protocol.md; COSMOS's decoders imply -2 or +2 (docs/protocol.md).
  int image_base_offset = 0;
  /// [protocol.init_to_ping_delay_ms] wait after the INIT reply (or its timeout) before PING.
  double init_to_ping_delay_ms = kInitToPingDelayMs;
};

}  // namespace nightsky::nsp

namespace nightsky {

/// How to talk to the tracker and read its quaternions: [tracker.*] and [protocol.*].
struct TrackerConfig {
  TrackerConvention convention;  ///< [tracker.quaternion_order], [tracker.quaternion_direction]
  nsp::ProtocolConfig protocol;  ///< [protocol.*]
  /// [tracker.detector_temp_*]: default nightsky's assumption, kDetectorTempDegCPerCount.
  nsp::TempConversion detector_temp{nsp::TempFormula::linear, nsp::kDetectorTempDegCPerCount, 0.0};
  /// [tracker.processor_temp_*]: default raw units (1 per count; nightsky does not use it).
  nsp::TempConversion processor_temp{};
};

}  // namespace nightsky
