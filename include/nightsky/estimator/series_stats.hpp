// Statistics of one error series, as stats-json.md publishes them (method.md section 4):
// count, mean, RMS, standard deviation (N-1), 3-sigma = 3 std, max |value|. Arcseconds.
#pragma once

#include "nightsky/estimator/layer.hpp"

#include <cstdint>
#include <optional>

namespace nightsky {

struct SeriesStats {
  std::uint64_t count = 0;
  double mean_arcsec = 0.0;
  double rms_arcsec = 0.0;
  double std_arcsec = 0.0;
  double three_sigma_arcsec = 0.0;
  double max_abs_arcsec = 0.0;
};

/// From sums over n values (arcsec): sum, sum of squares, max |value|. nullopt when n < 2.
std::optional<SeriesStats> stats_from_sums(std::uint64_t n, double sum, double sum_sq,
                                           double max_abs);

/// Welford's running mean/variance (exact incremental, numerically stable).
struct Welford {
  std::uint64_t n = 0;
  double mean = 0.0;
  double m2 = 0.0;
  void add(double x) {
    ++n;
    const double d = x - mean;
    mean += d / static_cast<double>(n);
    m2 += d * (x - mean);
  }
  std::optional<double> stddev() const;
};

/// Running least-squares line y = a + b x (co-moment form, stable for large x offsets).
struct RunningLine {
  std::uint64_t n = 0;
  double mean_x = 0.0, mean_y = 0.0, m2_x = 0.0, m2_y = 0.0, c_xy = 0.0;
  void add(double x, double y) {
    ++n;
    const double dx = x - mean_x;
    const double dy = y - mean_y;
    mean_x += dx / static_cast<double>(n);
    mean_y += dy / static_cast<double>(n);
    m2_x += dx * (x - mean_x);
    m2_y += dy * (y - mean_y);
    c_xy += dx * (y - mean_y);
  }
  /// Standard error of the slope from the residual scatter (n > 2).
  std::optional<double> slope_sigma() const;
  std::optional<double> slope() const {
    if (n < 2 || m2_x <= 0.0) return std::nullopt;
    return c_xy / m2_x;
  }
};

}  // namespace nightsky
