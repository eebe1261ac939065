#include "nightsky/estimator/observation.hpp"

#include <cmath>

namespace nightsky {

RaDec axis_ra_dec(const Mat3& C_body_cirs, int k) {
  const Vec3 a = C_body_cirs.row(k).transpose();
  return {std::atan2(a.y(), a.x()), std::atan2(a.z(), std::hypot(a.x(), a.y()))};
}

ObservationBuilder::ObservationBuilder(const EarthConfig& earth, AberrationMode aberration)
    : earth_(earth), aberration_(earth.dut1_s), mode_(aberration) {}

Observation ObservationBuilder::build(UtcNs t, const Mat3& C_reported) {
  const Mat3 C_body_gcrs =
      mode_ == AberrationMode::annual ? aberration_.correct(C_reported, t) : C_reported;
  const Mat3 C_cirs_gcrs = earth_.C_cirs_gcrs(t);
  const Mat3 C_body_cirs = C_body_gcrs * C_cirs_gcrs.transpose();
  return {t, earth_.C_body_itrs(C_body_cirs, t), C_body_cirs};
}

Observation ObservationBuilder::build_full(UtcNs t, const Mat3& C_reported) {
  const Mat3 C_body_gcrs = mode_ == AberrationMode::annual
                               ? AnnualAberration::correct(C_reported, aberration_.state_full(t))
                               : C_reported;
  // One full eraC2i06a per sample (no cache), exact ERA and polar motion.
  const Mat3 C_cirs_gcrs = earth_.C_cirs_gcrs_full(t);
  const Mat3 C_body_cirs = C_body_gcrs * C_cirs_gcrs.transpose();
  return {t, C_body_cirs * earth_.C_itrs_cirs(t).transpose(), C_body_cirs};
}

}  // namespace nightsky
