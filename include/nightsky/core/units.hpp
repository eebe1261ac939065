// Physical and angular constants. SI and radians inside; arcseconds only where a person reads.
#pragma once

#include "nightsky/core/layer.hpp"

#include <numbers>

namespace nightsky {

inline constexpr double kPi = std::numbers::pi;
inline constexpr double kArcsecPerRad = 180.0 * 3600.0 / std::numbers::pi;
inline constexpr double kRadPerArcsec = 1.0 / kArcsecPerRad;
inline constexpr double kRadPerDeg = std::numbers::pi / 180.0;
inline constexpr double kSecondsPerDay = 86400.0;

/// Earth rotation angle rate (IAU 2000 ERA definition, method.md section 6), rad/s (UT1).
inline constexpr double kEraRateRadPerS = 2.0 * std::numbers::pi * 1.00273781191135448 / 86400.0;

constexpr double arcsec_to_rad(double a) {
  return a * kRadPerArcsec;
}
constexpr double rad_to_arcsec(double r) {
  return r * kArcsecPerRad;
}

}  // namespace nightsky
