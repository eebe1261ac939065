#include "nightsky/estimator/series_stats.hpp"

#include <algorithm>
#include <cmath>

namespace nightsky {

std::optional<SeriesStats> stats_from_sums(std::uint64_t n, double sum, double sum_sq,
                                           double max_abs) {
  if (n < 2) return std::nullopt;
  const double dn = static_cast<double>(n);
  SeriesStats s;
  s.count = n;
  s.mean_arcsec = sum / dn;
  s.rms_arcsec = std::sqrt(std::max(0.0, sum_sq / dn));
  const double var = std::max(0.0, (sum_sq - dn * s.mean_arcsec * s.mean_arcsec) / (dn - 1.0));
  s.std_arcsec = std::sqrt(var);
  s.three_sigma_arcsec = 3.0 * s.std_arcsec;
  s.max_abs_arcsec = max_abs;
  return s;
}

std::optional<double> Welford::stddev() const {
  if (n < 2) return std::nullopt;
  return std::sqrt(std::max(0.0, m2 / static_cast<double>(n - 1)));
}

std::optional<double> RunningLine::slope_sigma() const {
  if (n < 3 || m2_x <= 0.0) return std::nullopt;
  const double resid = std::max(0.0, m2_y - c_xy * c_xy / m2_x);
  return std::sqrt(resid / static_cast<double>(n - 2) / m2_x);
}

}  // namespace nightsky
