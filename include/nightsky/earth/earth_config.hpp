// Settings of the Earth-orientation model ([earth] in nightsky.toml; method.md section 2-3).
#pragma once

#include "nightsky/earth/layer.hpp"

namespace nightsky {

struct EarthConfig {
  double dut1_s = 0.0;     ///< [earth.dut1_s] UT1 - UTC at the first sample, seconds (|dut1| < 0.9)
  double xp_arcsec = 0.0;  ///< [earth.xp_arcsec] polar motion x
  double yp_arcsec = 0.0;  ///< [earth.yp_arcsec] polar motion y
  double bpn_node_interval_s = 600.0;  ///< [earth.bpn_node_interval_s] precession-nutation cache
};

}  // namespace nightsky
