// The simulated ST-16RT2's side of the link: given a request (already decoded) and the instant it
// arrived, the wire bytes it answers with. Shared by the capture generator and the live
// pseudo-terminal simulator, so both use the same truth, noise and fault model.
#pragma once

#include "nightsky/sim/layer.hpp"

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "nightsky/protocol/nsp.hpp"
#include "nightsky/protocol/protocol_config.hpp"
#include "nightsky/sim/sky_model.hpp"

namespace nightsky::sim {

/// Probabilities per COMBINATION request (each sample suffers at most one fault).
struct FaultModel {
  double outlier = 0.0;  ///< misidentified solution (valid flags, wrong attitude)
  double invalid = 0.0;  ///< solution without the consistent-solution flag
  double crc = 0.0;      ///< one reply byte corrupted (CRC failure)
  double timeout = 0.0;  ///< no reply at all (dropped)
  double nack = 0.0;     ///< NACK reply
  double junk = 0.0;     ///< a burst of junk bytes before the reply (a link event, not a fault)
  std::size_t max_chunk = 0;  ///< image bytes per reply frame; 0 = whole image in one frame
};

/// Which reading of the public sources the simulated tracker follows (docs/protocol.md): each is
/// a tracker nightsky might meet, for nightsky-probe's tests. Defaults: nightsky's own reading.
/// The quaternion order and direction are the sky model's (SkyConfig::convention).
struct TrackerVariant {
  int image_base_offset = 0;  ///< chunk offset of image byte 0 (--image-base-shift)
  /// How the telemetry encodes temperatures (--temperature-formula cosmos: COSMOS's formulas).
  nsp::TempConversion detector_temp{nsp::TempFormula::linear, nsp::kDetectorTempDegCPerCount, 0.0};
  nsp::TempConversion processor_temp{};
  /// COMBINATION requests with one of these GO bytes are NACKed (--nack-go-flags 0x2F: a tracker
  /// that refuses NOT_OFF, as COSMOS's agent found).
  std::vector<std::uint8_t> nack_go_flags;
  /// A slow INIT: requests arriving within this many ms after an INIT are not answered (the
  /// tracker is still leaving its boot loader; --init-boot-ms).
  double init_boot_ms = 0.0;
};

/// What the responder did, by kind, for the sidecar and the tests' expectations.
struct InjectedCounts {
  std::uint64_t requests = 0, good = 0, outlier = 0, invalid = 0, crc = 0, timeout = 0, nack = 0,
                junk_bursts = 0;
  nlohmann::json to_json() const;
};

struct Reply {
  std::vector<std::vector<std::uint8_t>> frames;  ///< wire bytes per frame (possibly corrupted)
  std::vector<std::uint8_t> junk;                 ///< junk bytes sent before the frames
};

class TrackerResponder {
 public:
  TrackerResponder(const SkyConfig& sky, const FaultModel& faults,
                   const nsp::ProtocolConfig& protocol,
                   std::string ident = "ST-16RT2 nightsky-sim 1.0", TrackerVariant variant = {});

  /// The reply to `request`, received at true host time t (the attitude is computed for t).
  Reply respond(UtcNs t, const nsp::Message& request);

  const InjectedCounts& counts() const { return counts_; }
  SkyModel& sky() { return sky_; }
  /// The detector temperature at request time t in telemetry counts
  /// (nsp::kDetectorTempDegCPerCount): the sky model's TemperatureProfile (by default it cools
  /// from 12 toward 2 deg C with a 3 h time constant).
  std::int16_t detector_temp_raw(UtcNs t);

 private:
  Reply combination(UtcNs t, std::uint32_t selection);
  /// READ_RESULT (u16 address, u16 length): the stored result image, echoing kCmdReadResult.
  Reply read_result(const nsp::Message& request);

  SkyModel sky_;
  FaultModel faults_;
  nsp::ProtocolConfig protocol_;
  std::string ident_;
  TrackerVariant variant_;
  std::optional<UtcNs> booting_until_;      ///< a slow INIT: silent until then
  std::vector<std::uint8_t> stored_image_;  ///< the last solution's whole known image
  std::mt19937_64 rng_;
  std::uniform_real_distribution<double> uniform_{0.0, 1.0};
  std::uint32_t sequence_ = 0;
  std::optional<UtcNs> t0_;
  InjectedCounts counts_;
};

}  // namespace nightsky::sim
