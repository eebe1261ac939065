// The Sun's altitude as ERFA's eraAtco13 gives it (refraction off: phpa = 0), the reference the
// Sun-position and dusk tests compare nightsky's own computation with. eraAtco13 takes an ICRS
// direction at infinity: the Sun's geometric geocentric direction from eraEpv00 is passed, and
// eraAtco13 adds aberration (annual and diurnal) and the Earth's orientation itself.
#pragma once

#include <erfa.h>

#include <cmath>

#include "nightsky/core/time.hpp"
#include "nightsky/core/units.hpp"
#include "nightsky/earth/time_scales.hpp"

namespace nightsky::test {

inline double atco13_sun_altitude_deg(UtcNs t, double latitude_deg, double longitude_deg,
                                      double dut1_s = 0.0) {
  const TimeScales ts(dut1_s);
  const JulianDate utc = TimeScales::utc(t);
  const JulianDate tt = ts.tt(t);
  double pvh[2][3], pvb[2][3];
  eraEpv00(tt.jd1, tt.jd2, pvh, pvb);
  double sun[3] = {-pvh[0][0], -pvh[0][1], -pvh[0][2]};
  double ra = 0.0, dec = 0.0;
  eraC2s(sun, &ra, &dec);
  double aob, zob, hob, dob, rob, eo;
  const int j = eraAtco13(ra, dec, 0.0, 0.0, 0.0, 0.0, utc.jd1, utc.jd2, dut1_s,
                          longitude_deg * kRadPerDeg, latitude_deg * kRadPerDeg, 0.0, 0.0, 0.0, 0.0,
                          15.0, 0.5, 0.55, &aob, &zob, &hob, &dob, &rob, &eo);
  if (j < 0) return NAN;
  return 90.0 - zob / kRadPerDeg;
}

}  // namespace nightsky::test
