// Settings of the estimator ([estimator] and [spec] in nightsky.toml; method.md sections 4-9).
#pragma once

#include <cstddef>
#include <vector>

#include "nightsky/earth/aberration.hpp"
#include "nightsky/estimator/error_classes.hpp"
#include "nightsky/estimator/layer.hpp"

namespace nightsky {

struct EstimatorConfig {
  AberrationMode aberration = AberrationMode::annual;  ///< [estimator.aberration] "annual"|"none"
  double outlier_gate_arcsec = 300.0;                  ///< [estimator.outlier_gate_arcsec]
  std::size_t startup_samples = 5;  ///< [estimator.startup_samples] consensus at start-up
  std::vector<double> windows_s = {600.0, 3600.0};  ///< [estimator.windows_s] rolling windows
  /// The tracker's optics, which turn its spatial error classes into time scales (docs/method.md
  /// section 10): [tracker.pixel_scale_arcsec], [tracker.fov_deg]; the ST-16RT2's by default
  /// (estimator/error_classes.hpp says where the numbers come from).
  double pixel_scale_arcsec = kSt16rt2PixelScaleArcsec;
  double fov_deg = kSt16rt2FovShortSideDeg;
  double earth_rate_tolerance =
      1e-3;  ///< [estimator.earth_rate_tolerance] relative, check fails above
};

/// The tracker's specified 1-sigma accuracy, which the verdict judges against.
struct SpecConfig {
  double cross_boresight_1sigma_arcsec = 5.0;  ///< [spec.cross_boresight_1sigma_arcsec]
  double boresight_1sigma_arcsec = 55.0;       ///< [spec.boresight_1sigma_arcsec] about +Z (roll)
};

}  // namespace nightsky
