#include "nightsky/sim/sky_model.hpp"

#include <erfa.h>

#include <cmath>

#include "nightsky/core/units.hpp"

namespace nightsky::sim {

Mat3 mounting_C_body_itrs(const Site& site, const Mounting& m) {
  const double phi = site.latitude_deg * kRadPerDeg;
  const double lam = site.longitude_deg * kRadPerDeg;
  // Rows: the local East, North, Up unit vectors in ITRS (geodetic normal).
  Mat3 C_enu_itrs;
  C_enu_itrs << -std::sin(lam), std::cos(lam), 0.0,                                   //
      -std::sin(phi) * std::cos(lam), -std::sin(phi) * std::sin(lam), std::cos(phi),  //
      std::cos(phi) * std::cos(lam), std::cos(phi) * std::sin(lam), std::sin(phi);
  const double az = m.azimuth_deg * kRadPerDeg;
  const double el = m.elevation_deg * kRadPerDeg;
  const Vec3 z(std::cos(el) * std::sin(az), std::cos(el) * std::cos(az), std::sin(el));
  // y0: the direction "up the sky" from the boresight, toward the zenith, or, at the zenith, the
  // horizontal direction of the azimuth; x0 completes a right-handed frame.
  Vec3 y0 = Vec3::UnitZ() - z.z() * z;
  if (y0.norm() < 1e-9) y0 = Vec3(std::sin(az), std::cos(az), 0.0);
  y0.normalize();
  const Vec3 x0 = y0.cross(z);
  const double r = m.roll_deg * kRadPerDeg;
  const Vec3 x = std::cos(r) * x0 + std::sin(r) * y0;
  const Vec3 y = z.cross(x);
  Mat3 C_body_enu;
  C_body_enu.row(0) = x.transpose();
  C_body_enu.row(1) = y.transpose();
  C_body_enu.row(2) = z.transpose();
  return C_body_enu * C_enu_itrs;
}

namespace {
EarthConfig true_earth(const SkyConfig& c) {
  EarthConfig e;
  e.dut1_s = c.dut1_true_s;
  e.xp_arcsec = c.xp_true_arcsec;
  e.yp_arcsec = c.yp_true_arcsec;
  return e;
}
}  // namespace

SkyModel::SkyModel(const SkyConfig& cfg)
    : cfg_(cfg),
      C_body_itrs_(mounting_C_body_itrs(cfg.site, cfg.mounting)),
      earth_(true_earth(cfg)),
      aberration_(cfg.dut1_true_s),
      rng_(cfg.seed) {}

Mat3 SkyModel::true_C_body_gcrs(UtcNs t_true) const {
  return C_body_itrs_ * earth_.C_itrs_gcrs_full(t_true);
}

Vec3 SkyModel::draw_error_rad(UtcNs t_true) {
  if (!t0_) t0_ = t_true;
  Vec3 n;
  const double phase = 2.0 * kPi * seconds_between(*t0_, t_true) / cfg_.noise.slow_period_s;
  for (int k = 0; k < 3; ++k) {
    n[k] = cfg_.noise.white_arcsec[k] * normal_(rng_) + cfg_.noise.slow_arcsec[k] * std::sin(phase);
  }
  // Only when configured, so that nights without a drift stay bit-identical.
  if (cfg_.noise.drift_arcsec_per_h != Vec3::Zero())
    n += cfg_.noise.drift_arcsec_per_h * (seconds_between(*t0_, t_true) / 3600.0);
  return n * kRadPerArcsec;
}

Mat3 SkyModel::reported_C_body_inertial(UtcNs t_tag) {
  const UtcNs t_true{t_tag.ns - static_cast<std::int64_t>(std::llround(cfg_.clock_offset_s * 1e9))};
  // The tracker's error is part of its attitude relative to the apparent sky; it then reports
  // that attitude against catalogue places, i.e. with the aberration of where it (noisily)
  // points. (Evaluating the aberration at the noise-free boresight instead differs by
  // 20" x |noise| ~ 5e-4" per sample: docs/method-notes.md.)
  Mat3 C = so3_exp(-draw_error_rad(t_true)) * true_C_body_gcrs(t_true);
  if (cfg_.aberration) C = AnnualAberration::inject(C, aberration_.state_full(t_true));
  return C;
}

std::array<double, 4> SkyModel::reported_quaternion(UtcNs t_tag) {
  return C_body_gcrs_to_tracker(reported_C_body_inertial(t_tag), cfg_.convention);
}

std::array<double, 4> SkyModel::outlier_quaternion(UtcNs t_tag) {
  Mat3 C = reported_C_body_inertial(t_tag);
  std::uniform_real_distribution<double> angle(0.2, 5.0);
  Vec3 axis(normal_(rng_), normal_(rng_), normal_(rng_));
  axis.normalize();
  C = so3_exp(axis * angle(rng_) * kRadPerDeg) * C;
  return C_body_gcrs_to_tracker(C, cfg_.convention);
}

std::array<double, 3> SkyModel::angular_velocity_body() const {
  // omega of ITRS w.r.t. GCRS is ERA rate about the CIP (~ ITRS +Z); in body axes:
  const Vec3 w = C_body_itrs_ * Vec3(0.0, 0.0, kEraRateRadPerS);
  return {w.x(), w.y(), w.z()};
}

nlohmann::json SkyModel::truth_json() const {
  const Quat q = quat_from_dcm(C_body_itrs_);
  nlohmann::json j;
  j["site"] = {{"latitude_deg", cfg_.site.latitude_deg},
               {"longitude_deg", cfg_.site.longitude_deg},
               {"height_m", cfg_.site.height_m}};
  j["mounting"] = {{"azimuth_deg", cfg_.mounting.azimuth_deg},
                   {"elevation_deg", cfg_.mounting.elevation_deg},
                   {"roll_deg", cfg_.mounting.roll_deg}};
  j["q_body_itrs"] = {q.q0, q.q1, q.q2, q.q3};
  j["noise_arcsec"] = {
      {"white",
       {cfg_.noise.white_arcsec.x(), cfg_.noise.white_arcsec.y(), cfg_.noise.white_arcsec.z()}},
      {"slow_amplitude",
       {cfg_.noise.slow_arcsec.x(), cfg_.noise.slow_arcsec.y(), cfg_.noise.slow_arcsec.z()}},
      {"slow_period_s", cfg_.noise.slow_period_s}};
  if (cfg_.noise.drift_arcsec_per_h != Vec3::Zero())
    j["noise_arcsec"]["drift_per_h"] = {cfg_.noise.drift_arcsec_per_h.x(),
                                        cfg_.noise.drift_arcsec_per_h.y(),
                                        cfg_.noise.drift_arcsec_per_h.z()};
  j["aberration"] = cfg_.aberration ? "annual" : "none";
  j["inertial_frame"] = to_string(cfg_.convention.frame);
  j["dut1_true_s"] = cfg_.dut1_true_s;
  j["polar_motion_true_arcsec"] = {cfg_.xp_true_arcsec, cfg_.yp_true_arcsec};
  j["clock_offset_s"] = cfg_.clock_offset_s;
  j["quaternion_order"] = to_string(cfg_.convention.order);
  j["quaternion_direction"] = to_string(cfg_.convention.direction);
  j["seed"] = cfg_.seed;
  return j;
}

}  // namespace nightsky::sim
