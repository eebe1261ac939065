#include "nightsky/sim/sky_model.hpp"

#include <erfa.h>

#include <cmath>

#include "nightsky/core/units.hpp"

namespace nightsky::sim {

Mat3 site_C_enu_itrs(const Site& site) {
  const double phi = site.latitude_deg * kRadPerDeg;
  const double lam = site.longitude_deg * kRadPerDeg;
  // Rows: the local East, North, Up unit vectors in ITRS (geodetic normal).
  Mat3 C_enu_itrs;
  C_enu_itrs << -std::sin(lam), std::cos(lam), 0.0,                                   //
      -std::sin(phi) * std::cos(lam), -std::sin(phi) * std::sin(lam), std::cos(phi),  //
      std::cos(phi) * std::cos(lam), std::cos(phi) * std::sin(lam), std::sin(phi);
  return C_enu_itrs;
}

Mat3 mounting_C_body_itrs(const Site& site, const Mounting& m) {
  const Mat3 C_enu_itrs = site_C_enu_itrs(site);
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
      rng_(cfg.seed) {
  if (cfg.mount) mount_.emplace(*cfg.mount, site_C_enu_itrs(cfg.site));
}

Mat3 SkyModel::true_C_body_gcrs(UtcNs t_true) const {
  return C_body_itrs_ * earth_.C_itrs_gcrs_full(t_true);
}

double TemperatureProfile::at(double t_s) const {
  switch (kind) {
    case Kind::cooling:
      // In hours, as the simulator always computed it (its telemetry stays bit-identical).
      return end_degC +
             (start_degC - end_degC) * std::exp(-(t_s / 3600.0) / (time_constant_s / 3600.0));
    case Kind::sine:
      return start_degC + amplitude_degC * std::sin(2.0 * kPi * t_s / period_s);
    case Kind::ramp:
      return start_degC + rate_degC_per_h * t_s / 3600.0;
  }
  return start_degC;
}

std::optional<TemperatureProfile::Kind> parse_temperature_kind(const std::string& s) {
  if (s == "cooling") return TemperatureProfile::Kind::cooling;
  if (s == "sine") return TemperatureProfile::Kind::sine;
  if (s == "ramp") return TemperatureProfile::Kind::ramp;
  return std::nullopt;
}

const char* to_string(TemperatureProfile::Kind k) {
  switch (k) {
    case TemperatureProfile::Kind::cooling:
      return "cooling";
    case TemperatureProfile::Kind::sine:
      return "sine";
    case TemperatureProfile::Kind::ramp:
      return "ramp";
  }
  return "?";
}

void SkyModel::ComponentSums::add(const Vec3& v, bool first_sample) {
  if (first_sample) first = v;
  const Vec3 d = v - first;
  sum += d;
  sum_sq += d.cwiseProduct(d);
}

Vec3 SkyModel::ComponentSums::std_dev(std::uint64_t n) const {
  if (n < 2) return Vec3::Zero();
  const double dn = static_cast<double>(n);
  return ((sum_sq - sum.cwiseProduct(sum) / dn) / (dn - 1.0)).cwiseMax(0.0).cwiseSqrt();
}

UtcNs SkyModel::true_time(UtcNs t_tag) const {
  const UtcNs t{t_tag.ns - static_cast<std::int64_t>(std::llround(cfg_.clock_offset_s * 1e9))};
  if (cfg_.clock_rate_ppm == 0.0) return t;
  // tag = t + rate (t - epoch): t = epoch + (tag' - epoch) / (1 + rate), tag' without the offset.
  const double since = seconds_between(cfg_.clock_epoch, t);
  const double rate = cfg_.clock_rate_ppm * 1e-6;
  return UtcNs{t.ns - static_cast<std::int64_t>(std::llround(since * rate / (1.0 + rate) * 1e9))};
}

double SkyModel::elapsed_s(UtcNs t_true) {
  if (!t0_) t0_ = t_true;
  return seconds_between(*t0_, t_true);
}

double SkyModel::detector_temp_degC(UtcNs t_tag) {
  return cfg_.temperature.at(elapsed_s(true_time(t_tag)));
}

Vec3 SkyModel::draw_error_rad(UtcNs t_true) {
  const double t_s = elapsed_s(t_true);
  const NoiseModel& m = cfg_.noise;
  Vec3 white, slow;
  const double phase = 2.0 * kPi * t_s / m.slow_period_s;
  for (int k = 0; k < 3; ++k) {
    white[k] = m.white_arcsec[k] * normal_(rng_);
    slow[k] = m.slow_arcsec[k] * std::sin(phase);
  }
  Vec3 n = white + slow;
  // Each further term only when configured, so that nights without it stay bit-identical.
  if (m.drift_arcsec_per_h != Vec3::Zero()) {
    const Vec3 drift = m.drift_arcsec_per_h * (t_s / 3600.0);
    n += drift;
    slow += drift;
  }
  Vec3 pixel = Vec3::Zero(), fov = Vec3::Zero(), thermal = Vec3::Zero();
  if (m.pixel_arcsec != Vec3::Zero()) {
    pixel = m.pixel_arcsec * std::sin(2.0 * kPi * t_s / m.pixel_period_s);
    n += pixel;
  }
  if (m.fov_arcsec != Vec3::Zero()) {
    fov = m.fov_arcsec * std::sin(2.0 * kPi * t_s / m.fov_period_s);
    n += fov;
  }
  if (m.thermal_arcsec_per_degC != Vec3::Zero()) {
    thermal = m.thermal_arcsec_per_degC * (cfg_.temperature.at(t_s) - cfg_.temperature.at(0.0));
    n += thermal;
    slow += thermal;
  }
  const bool first = parts_n_ == 0;
  parts_[0].add(white, first);
  parts_[1].add(pixel, first);
  parts_[2].add(fov, first);
  parts_[3].add(slow, first);
  parts_[4].add(n, first);
  parts_[5].add(thermal, first);
  ++parts_n_;
  return n * kRadPerArcsec;
}

InjectedClassStats SkyModel::injected_class_stats() const {
  InjectedClassStats s;
  s.count = parts_n_;
  for (std::size_t c = 0; c < parts_.size(); ++c) s.std_arcsec[c] = parts_[c].std_dev(parts_n_);
  return s;
}

nlohmann::json InjectedClassStats::to_json() const {
  static constexpr const char* kKeys[] = {"temporal_noise", "pixel_spatial", "fov_spatial",
                                          "slow",           "total",         "thermal"};
  nlohmann::json j = {{"samples", count}};
  for (std::size_t c = 0; c < std_arcsec.size(); ++c)
    j[kKeys[c]] = {std_arcsec[c].x(), std_arcsec[c].y(), std_arcsec[c].z()};
  return j;
}

Mat3 SkyModel::reported_C_body_inertial(UtcNs t_tag) {
  const UtcNs t_true = true_time(t_tag);
  // The tracker's error is part of its attitude relative to the apparent sky; it then reports
  // that attitude against catalogue places, i.e. with the aberration of where it (noisily)
  // points. (Evaluating the aberration at the noise-free boresight instead differs by
  // 20" x |noise| ~ 5e-4" per sample: docs/method-notes.md.)
  const Vec3 n = draw_error_rad(t_true);
  Mat3 C = mount_ ? Mat3(so3_exp(-n) * C_body_itrs_ * so3_exp(-mount_->rotation_itrs_rad(t_true)) *
                         earth_.C_itrs_gcrs_full(t_true))
                  : Mat3(so3_exp(-n) * true_C_body_gcrs(t_true));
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
  const NoiseModel& m = cfg_.noise;
  if (m.pixel_arcsec != Vec3::Zero())
    j["noise_arcsec"]["pixel"] = {
        {"amplitude", {m.pixel_arcsec.x(), m.pixel_arcsec.y(), m.pixel_arcsec.z()}},
        {"period_s", m.pixel_period_s}};
  if (m.fov_arcsec != Vec3::Zero())
    j["noise_arcsec"]["fov"] = {
        {"amplitude", {m.fov_arcsec.x(), m.fov_arcsec.y(), m.fov_arcsec.z()}},
        {"period_s", m.fov_period_s}};
  if (m.thermal_arcsec_per_degC != Vec3::Zero())
    j["noise_arcsec"]["thermal_per_degC"] = {m.thermal_arcsec_per_degC.x(),
                                             m.thermal_arcsec_per_degC.y(),
                                             m.thermal_arcsec_per_degC.z()};
  const TemperatureProfile& tp = cfg_.temperature;
  j["detector_temperature"] = {{"profile", to_string(tp.kind)}, {"start_degC", tp.start_degC}};
  switch (tp.kind) {
    case TemperatureProfile::Kind::cooling:
      j["detector_temperature"]["end_degC"] = tp.end_degC;
      j["detector_temperature"]["time_constant_s"] = tp.time_constant_s;
      break;
    case TemperatureProfile::Kind::sine:
      j["detector_temperature"]["amplitude_degC"] = tp.amplitude_degC;
      j["detector_temperature"]["period_s"] = tp.period_s;
      break;
    case TemperatureProfile::Kind::ramp:
      j["detector_temperature"]["rate_degC_per_h"] = tp.rate_degC_per_h;
      break;
  }
  if (parts_n_ > 0) j["injected_std_arcsec"] = injected_class_stats().to_json();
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
