// A simulated mount in memory (docs/method.md section 11), for the joint estimator's maths tests:
// per epoch, each tracker's M_k = exp(-[n_k x]) C_body_itrs,k exp(-[c x]) with n_k white Gaussian
// (its own sigmas per body axis) and c the common motion (sim::MountMotion: tilt + random walk)
// plus a clock rate term about ITRS z. No capture, no Earth rotation: the errors are what a
// pipeline hands the joint estimator (its Earth-fixed M_i).
#pragma once

#include <Eigen/SVD>
#include <cstdint>
#include <random>
#include <vector>

#include "nightsky/core/linalg.hpp"
#include "nightsky/core/units.hpp"
#include "nightsky/sim/mount_motion.hpp"
#include "nightsky/sim/sky_model.hpp"

namespace nightsky::test {

struct MountNightSpec {
  std::vector<sim::Mounting> mountings;
  std::vector<Vec3> sigma_arcsec;  ///< own white noise per body axis, per tracker
  sim::MountMotionConfig motion;   ///< its epoch is set to the night's start
  double clock_rate_ppm = 0.5;
  double rate_hz = 1.0;
  double duration_s = 8.0 * 3600.0;
  std::uint64_t seed = 1;
  sim::Site site;
};

/// Three co-aligned trackers (boresights within 3 deg, rolls 40 deg apart) of 5/5/55", 3/3/30" and
/// 8/8/80" (the issue's acceptance plate).
inline MountNightSpec coaligned_three() {
  MountNightSpec s;
  s.mountings = {{0.0, 90.0, 0.0}, {120.0, 88.5, 40.0}, {240.0, 88.5, 80.0}};
  s.sigma_arcsec = {Vec3(5, 5, 55), Vec3(3, 3, 30), Vec3(8, 8, 80)};
  return s;
}

/// Calls on_epoch(M, t) for every epoch; returns the realised std of the common part per
/// ITRS (0-2) and east/north/up (3-5) axis, arcsec.
template <class F>
std::array<double, 6> simulate_mount_night(const MountNightSpec& spec, F&& on_epoch) {
  const std::size_t nt = spec.mountings.size();
  std::vector<Mat3> R0(nt);
  for (std::size_t k = 0; k < nt; ++k)
    R0[k] = sim::mounting_C_body_itrs(spec.site, spec.mountings[k]);
  const Mat3 C_enu_itrs = sim::site_C_enu_itrs(spec.site);
  sim::MountMotionConfig mc = spec.motion;
  mc.epoch = UtcNs{1797620400000000000};
  mc.seed = spec.seed;
  sim::MountMotion motion(mc, C_enu_itrs);
  std::mt19937_64 rng(spec.seed * 7 + 3);
  std::normal_distribution<double> normal;
  const auto n = static_cast<std::uint64_t>(spec.duration_s * spec.rate_hz);
  std::vector<Mat3> M(nt);
  std::vector<UtcNs> t(nt);
  Vec3 s1 = Vec3::Zero(), s2 = Vec3::Zero(), e1 = Vec3::Zero(), e2 = Vec3::Zero();
  for (std::uint64_t i = 0; i < n; ++i) {
    const double ts = static_cast<double>(i) / spec.rate_hz;
    const UtcNs ti{mc.epoch.ns + static_cast<std::int64_t>(ts * 1e9)};
    const Vec3 c = motion.rotation_itrs_rad(ti) -
                   kEraRateRadPerS * spec.clock_rate_ppm * 1e-6 * ts * Vec3::UnitZ();
    const Mat3 Cc = so3_exp(-c);
    for (std::size_t k = 0; k < nt; ++k) {
      Vec3 nk;
      for (int a = 0; a < 3; ++a) nk[a] = spec.sigma_arcsec[k][a] * kRadPerArcsec * normal(rng);
      M[k] = so3_exp(-nk) * R0[k] * Cc;
      t[k] = UtcNs{ti.ns + static_cast<std::int64_t>(k) * 1000000};  // 1 ms apart: link latency
    }
    on_epoch(M, t);
    const Vec3 ca = c * kArcsecPerRad, ce = C_enu_itrs * ca;
    s1 += ca;
    s2 += ca.cwiseProduct(ca);
    e1 += ce;
    e2 += ce.cwiseProduct(ce);
  }
  const double dn = static_cast<double>(n);
  std::array<double, 6> out{};
  for (int a = 0; a < 3; ++a) {
    out[static_cast<std::size_t>(a)] = std::sqrt((s2[a] - s1[a] * s1[a] / dn) / (dn - 1.0));
    out[static_cast<std::size_t>(a) + 3] = std::sqrt((e2[a] - e1[a] * e1[a] / dn) / (dn - 1.0));
  }
  return out;
}

/// The optimal fixed frame of a set of M (method.md section 4): the polar factor of their sum.
inline Mat3 polar_factor(const Mat3& B) {
  Eigen::JacobiSVD<Mat3> svd(B, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Mat3 D = Mat3::Identity();
  D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
  return svd.matrixU() * D * svd.matrixV().transpose();
}

}  // namespace nightsky::test
