// Simulated nights for the maths tests: the simulator's sky model produces the reported attitude
// of each sample directly (no protocol), so a test controls every injected error.
#pragma once

#include <vector>

#include "nightsky/core/time.hpp"
#include "nightsky/sim/sky_model.hpp"

namespace nightsky::testing {

struct NightSample {
  UtcNs t;
  Mat3 C_body_gcrs;  ///< as reported (nightsky's convention: sky config keeps the default one)
};

inline UtcNs utc(const char* iso) {
  return *parse_utc_iso(iso);
}

/// `n` samples every `period_s` from `start`, reported by a SkyModel of `cfg`; every
/// `outlier_every`-th sample (if > 0) is a misidentification (turned by 0.2-5 deg).
inline std::vector<NightSample> simulate_night(const sim::SkyConfig& cfg, UtcNs start,
                                               std::size_t n, double period_s,
                                               std::size_t outlier_every = 0,
                                               std::size_t outlier_phase = 0) {
  sim::SkyModel sky(cfg);
  std::vector<NightSample> out;
  out.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    const UtcNs t{start.ns + static_cast<std::int64_t>(static_cast<double>(i) * period_s * 1e9)};
    const bool outlier = outlier_every > 0 && i % outlier_every == outlier_phase;
    const auto q = outlier ? sky.outlier_quaternion(t) : sky.reported_quaternion(t);
    out.push_back({t, *tracker_to_C_body_gcrs(q, cfg.convention)});
  }
  return out;
}

}  // namespace nightsky::testing
