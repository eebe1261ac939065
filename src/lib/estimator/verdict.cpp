#include "nightsky/estimator/verdict.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>

#include "nightsky/core/units.hpp"

namespace nightsky {

std::string_view to_string(VerdictResult r) {
  switch (r) {
    case VerdictResult::pass:
      return "pass";
    case VerdictResult::fail:
      return "fail";
    case VerdictResult::inconclusive:
      return "inconclusive";
    case VerdictResult::none:
      break;
  }
  return "none";
}

AxisEvidence evidence_arcsec(const std::optional<StdWithInterval>& f, double elapsed_hours) {
  AxisEvidence e;
  e.elapsed_hours = elapsed_hours;
  if (!f) return e;
  e.count = f->count;
  e.std_dev = rad_to_arcsec(f->std_dev);
  e.ci = {rad_to_arcsec(f->ci95.lower), rad_to_arcsec(f->ci95.upper)};
  e.n_eff = f->n_eff;
  return e;
}

std::optional<double> n_eff_to_clear(double std_dev, double spec, double confidence) {
  assert(std_dev > 0.0 && spec > 0.0 && confidence > 0.0 && confidence < 1.0);
  if (std_dev == spec) return std::nullopt;
  // The bound is std sqrt(nu / chi2_p(nu)) with p = (1 + conf) / 2 for the lower bound (std >
  // spec), (1 - conf) / 2 for the upper; nu / chi2_p(nu) is monotone in nu and tends to 1 as
  // 1 -/+ z sqrt(2 / nu), so in u = nu^(-1/2) the equation g(u) = nu / chi2_p(nu) - (spec/std)^2
  // is nearly linear, with the exact limit g(0) = 1 - (spec/std)^2: regula falsi (Illinois)
  // on u converges in a few steps.
  const bool lower_bound = std_dev > spec;
  const double tail = 0.5 * (1.0 - confidence);
  const double p = lower_bound ? 1.0 - tail : tail;
  const double target = (spec / std_dev) * (spec / std_dev);
  const auto g = [&](double u) {
    if (u <= 0.0) return 1.0 - target;
    const double nu = 1.0 / (u * u);
    return nu / chi2_quantile(p, nu) - target;
  };
  // Bracket [0, 1] in u (nu >= 1): g is monotone, so without a sign change the bound is past
  // the spec already at nu = 1, and nu = 1 (n_eff = 2) is the least reported.
  double ua = 0.0, ga = g(0.0);
  double ub = 1.0, gb = g(ub);
  if ((gb > 0.0) == (ga > 0.0)) return 2.0;
  int side = 0;
  double u = ub;
  for (int it = 0; it < 200; ++it) {
    u = (ua * gb - ub * ga) / (gb - ga);
    const double gu = g(u);
    if (gu == 0.0 || std::abs(ub - ua) <= 1e-13 * std::abs(u)) break;
    if ((gu > 0.0) == (ga > 0.0)) {
      ua = u;
      ga = gu;
      if (side == -1) gb *= 0.5;
      side = -1;
    } else {
      ub = u;
      gb = gu;
      if (side == 1) ga *= 0.5;
      side = 1;
    }
  }
  return 1.0 / (u * u) + 1.0;
}

AxisVerdict judge_axis(const AxisEvidence& e, double spec, double confidence) {
  assert(spec > 0.0);
  AxisVerdict v;
  if (e.count < 2) {
    v.reason = "fewer than 2 samples";
    return v;
  }
  if (!e.std_dev || !std::isfinite(*e.std_dev) || !(e.n_eff > 1.0)) {
    v.reason = "no standard deviation";
    return v;
  }
  if (e.ci.upper <= spec) {
    v.result = VerdictResult::pass;
    v.hours_to_conclusive = 0.0;
    return v;
  }
  if (e.ci.lower > spec) {
    v.result = VerdictResult::fail;
    v.hours_to_conclusive = 0.0;
    return v;
  }
  v.result = VerdictResult::inconclusive;
  const double s = *e.std_dev;
  if (std::abs(s - spec) <= kNeverBand * spec || !(e.elapsed_hours > 0.0) || !(s > 0.0))
    return v;  // never (or no rate to project with)
  const std::optional<double> needed = n_eff_to_clear(s, spec, confidence);
  if (!needed) return v;
  const double rate_per_hour = e.n_eff / e.elapsed_hours;
  v.hours_to_conclusive = std::max(0.0, (*needed - e.n_eff) / rate_per_hour);
  return v;
}

VerdictResult combine(std::span<const AxisVerdict> axes) {
  const auto any = [&](VerdictResult r) {
    return std::any_of(axes.begin(), axes.end(),
                       [r](const AxisVerdict& a) { return a.result == r; });
  };
  if (any(VerdictResult::fail)) return VerdictResult::fail;
  if (any(VerdictResult::inconclusive)) return VerdictResult::inconclusive;
  if (any(VerdictResult::pass)) return VerdictResult::pass;
  return VerdictResult::none;
}

Verdict judge(const std::array<AxisEvidence, 3>& axes, double spec_cross_boresight,
              double spec_boresight, double confidence) {
  Verdict v;
  v.confidence = confidence;
  v.spec_cross_boresight = spec_cross_boresight;
  v.spec_boresight = spec_boresight;
  static constexpr std::array<std::string_view, 3> kNames = {"x", "y", "z"};
  for (std::size_t k = 0; k < 3; ++k) {
    const double spec = k < 2 ? spec_cross_boresight : spec_boresight;
    v.axis[k] = judge_axis(axes[k], spec, confidence);
    if (v.axis[k].result == VerdictResult::none)
      v.reasons.push_back(std::string(kNames[k]) + ": " + v.axis[k].reason);
  }
  v.result = combine(v.axis);
  return v;
}

}  // namespace nightsky
