// The three-valued verdict against the specified 1-sigma accuracy (method.md section 9,
// stats-json.md "verdict"). Pure functions: no clock, no state.
//
// Per axis, with the std's two-sided interval [lower, upper] at the given confidence:
//   pass          upper <= spec
//   fail          lower >  spec
//   inconclusive  otherwise, with hours_to_conclusive: the time still needed, at the current rate
//                 of independent samples (n_eff / elapsed hours), for the interval to clear the
//                 spec assuming the std stays as it is, i.e. the n_eff at which the relevant bound
//                 reaches the spec (lower bound when std > spec, upper bound when std < spec);
//                 nullopt ("never") when the std is within 0.5 % of the spec. A tracker exactly
//                 at its spec is therefore inconclusive (lower < std = spec < upper), never fail.
//   none          nothing to judge (fewer than 2 samples, no std); `reason` says which.
// hours_to_conclusive is 0 once conclusive, nullopt for none.
// X and Y are judged against the cross-boresight spec, Z against the boresight spec; the
// top-level result is fail if any axis fails, else inconclusive if any is, else pass (none if
// every axis is none).
#pragma once

#include "nightsky/estimator/layer.hpp"

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "nightsky/estimator/variance_interval.hpp"

namespace nightsky {

enum class VerdictResult { none, pass, fail, inconclusive };

/// "none", "pass", "fail", "inconclusive" (the stats document's strings).
std::string_view to_string(VerdictResult r);

/// What one axis's verdict is judged from. Angles in any one unit, the same as the spec's
/// (arcseconds in the stats document).
struct AxisEvidence {
  std::uint64_t count = 0;        ///< samples behind the std
  std::optional<double> std_dev;  ///< the published (N-1) std; nullopt when there is none
  StdInterval ci;                 ///< its interval at the verdict's confidence
  double n_eff = 0.0;             ///< effective independent samples (variance_interval.hpp)
  double elapsed_hours = 0.0;     ///< time span that produced n_eff (span_s / 3600)
};

/// The evidence of a StdWithInterval (radians) and the elapsed time, scaled to arcseconds.
AxisEvidence evidence_arcsec(const std::optional<StdWithInterval>& figure_rad,
                             double elapsed_hours);

struct AxisVerdict {
  VerdictResult result = VerdictResult::none;
  /// 0 once conclusive; the hours still needed when inconclusive, nullopt for "never" (std
  /// within 0.5 % of spec) or when no rate of independent samples is known (elapsed_hours
  /// <= 0); nullopt for none.
  std::optional<double> hours_to_conclusive;
  std::string reason;  ///< why none; empty otherwise
};

/// Relative distance |std - spec| / spec within which hours_to_conclusive is "never".
inline constexpr double kNeverBand = 0.005;

/// One axis against its 1-sigma spec (spec > 0). confidence: that of e.ci (0.95 published).
AxisVerdict judge_axis(const AxisEvidence& e, double spec_1sigma, double confidence = 0.95);

/// The n_eff at which the interval of `std_dev` (at `confidence`) has its relevant bound at
/// spec: lower bound when std_dev > spec, upper bound when std_dev < spec. nullopt when
/// std_dev == spec (the bound approaches spec only as n_eff -> infinity).
std::optional<double> n_eff_to_clear(double std_dev, double spec_1sigma, double confidence = 0.95);

/// fail if any axis fails, else inconclusive if any is, else pass if any passes, else none.
VerdictResult combine(std::span<const AxisVerdict> axes);

/// The stats document's `verdict` block.
struct Verdict {
  double confidence = 0.95;
  double spec_cross_boresight = 0.0;  ///< 1-sigma, X and Y are judged against it
  double spec_boresight = 0.0;        ///< 1-sigma, Z is judged against it
  std::array<AxisVerdict, 3> axis;    ///< x, y, z
  VerdictResult result = VerdictResult::none;
  std::vector<std::string> reasons;  ///< "x: <reason>" for every axis that is none
};

/// Judges x and y against spec_cross_boresight, z against spec_boresight, and combines.
Verdict judge(const std::array<AxisEvidence, 3>& axes, double spec_cross_boresight,
              double spec_boresight, double confidence = 0.95);

}  // namespace nightsky
