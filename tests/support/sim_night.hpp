// Simulated nights for the maths tests: the simulator's sky model produces the reported attitude
// of each sample directly (no protocol), so a test controls every injected error.
#pragma once

#include <optional>
#include <vector>

#include "nightsky/core/time.hpp"
#include "nightsky/sim/sky_model.hpp"
#include "support/utc.hpp"

namespace nightsky::test {

struct NightSample {
  UtcNs t;
  Mat3 C_body_gcrs;  ///< as reported (nightsky's convention: sky config keeps the default one)
  /// TAI - (t + eraDat(day of t)), s: 1 for a sample taken during an inserted leap second,
  /// whose POSIX tag repeats the day's last second (Linux), else 0. The truth the test knows.
  double leap_extra_s = 0.0;
  /// The detector temperature the tracker reported with it (sky config's TemperatureProfile),
  /// deg C: the temperature the thermo-elastic error (noise.thermal_arcsec_per_degC) follows.
  double detector_temp_degC = 0.0;
};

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

/// A night with the options simulate_night has not: a long gap and an inserted leap second. The
/// error classes (pixel, FOV, drift, thermal with its temperature profile) come from cfg.noise
/// and cfg.temperature, as in nightsky-sim.
struct NightPlan {
  UtcNs start;
  std::size_t n = 0;  ///< request slots (those inside the gap are skipped)
  double period_s = 1.0;
  double gap_start_s = 0.0;  ///< no samples in [gap_start_s, gap_start_s + gap_s) after start
  double gap_s = 0.0;
  /// POSIX instant of the 0h UTC that follows an inserted leap second (e.g. 2017-01-01), if
  /// the night spans one. Samples are taken at true instants `period_s` apart; the POSIX tag
  /// of one taken during 23:59:60 repeats 23:59:59 (what Linux's CLOCK_REALTIME reports, with
  /// STA_INS / TIME_OOP set), and every later tag is 1 s behind the true elapsed time.
  std::optional<UtcNs> leap_midnight;
};

inline std::vector<NightSample> simulate_night(const sim::SkyConfig& cfg, const NightPlan& plan) {
  sim::SkyModel sky(cfg);
  std::vector<NightSample> out;
  out.reserve(plan.n);
  constexpr std::int64_t kSecond = 1'000'000'000;
  for (std::size_t i = 0; i < plan.n; ++i) {
    const double rel_s = static_cast<double>(i) * plan.period_s;
    if (plan.gap_s > 0.0 && rel_s >= plan.gap_start_s && rel_s < plan.gap_start_s + plan.gap_s)
      continue;
    // u: the true instant, counted in POSIX seconds as if no leap second had been inserted.
    const std::int64_t u = plan.start.ns + static_cast<std::int64_t>(rel_s * 1e9);
    UtcNs t{u};
    double extra = 0.0;
    if (plan.leap_midnight && u >= plan.leap_midnight->ns) {
      t = UtcNs{u - kSecond};
      if (u < plan.leap_midnight->ns + kSecond) extra = 1.0;
    }
    const Mat3 C = *tracker_to_C_body_gcrs(sky.reported_quaternion(t), cfg.convention);
    out.push_back({t, C, extra, sky.detector_temp_degC(t)});
  }
  return out;
}

}  // namespace nightsky::test
