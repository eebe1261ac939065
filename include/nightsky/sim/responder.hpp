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
                   std::string ident = "ST-16RT2 nightsky-sim 1.0");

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

  SkyModel sky_;
  FaultModel faults_;
  nsp::ProtocolConfig protocol_;
  std::string ident_;
  std::mt19937_64 rng_;
  std::uniform_real_distribution<double> uniform_{0.0, 1.0};
  std::uint32_t sequence_ = 0;
  std::optional<UtcNs> t0_;
  InjectedCounts counts_;
};

}  // namespace nightsky::sim
