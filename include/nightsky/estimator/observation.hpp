// One accepted attitude, carried into Earth-fixed axes (method.md section 3):
//   C_body_gcrs  reported by the tracker (converted at the protocol boundary)
//   -> annual aberration removed (section 5, optional)
//   -> M = C_body_itrs = C_body_gcrs * C_itrs_gcrs(t)^T       (eq. 16-17; ideally constant)
//   and C_body_cirs = C_body_gcrs * C_cirs_gcrs(t)^T for the RA/Dec checks (eq. 7-15).
#pragma once

#include "nightsky/estimator/layer.hpp"

#include <array>

#include "nightsky/core/linalg.hpp"
#include "nightsky/core/time.hpp"
#include "nightsky/earth/aberration.hpp"
#include "nightsky/earth/earth_config.hpp"
#include "nightsky/earth/earth_orientation.hpp"

namespace nightsky {

/// RA and Dec (rad) of body axis k in CIRS: atan2(y, x), atan2(z, hypot(x, y)) of row k.
struct RaDec {
  double ra_rad;
  double dec_rad;
};
RaDec axis_ra_dec(const Mat3& C_body_cirs, int k);

struct Observation {
  UtcNs t;
  Mat3 C_body_itrs;  ///< M_i
  Mat3 C_body_cirs;  ///< row k = body axis k in CIRS (RA/Dec, eq. 7-15: axis_ra_dec)
};

class ObservationBuilder {
 public:
  ObservationBuilder(const EarthConfig& earth, AberrationMode aberration);
  Observation build(UtcNs t, const Mat3& C_body_gcrs_reported);
  /// The same with the full (uncached) IAU 2006/2000A computation per sample: the naive path.
  Observation build_full(UtcNs t, const Mat3& C_body_gcrs_reported);
  EarthOrientation& earth() { return earth_; }
  AberrationMode aberration_mode() const { return mode_; }

 private:
  EarthOrientation earth_;
  AnnualAberration aberration_;
  AberrationMode mode_;
};

}  // namespace nightsky
