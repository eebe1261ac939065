// Where the tracker stands ([site] in nightsky.toml). Only what needs the site reads it (the
// sun's altitude for [session] new_night_at_sun_altitude_deg); the figures do not depend on it
// (the method needs no site: docs/method.md), so the keys are optional and have no default.
#pragma once

#include "nightsky/earth/layer.hpp"

#include <optional>

namespace nightsky {

struct SiteConfig {
  std::optional<double> latitude_deg;   ///< [site.latitude_deg] geodetic (WGS84), north +
  std::optional<double> longitude_deg;  ///< [site.longitude_deg] east +
};

}  // namespace nightsky
