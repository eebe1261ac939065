// An independent, exact two-pass implementation of method.md sections 3-4, written for the tests
// only: it calls ERFA directly (eraC2t06a, eraEpv00/eraAb) and Eigen's own rotation code, sharing
// nothing with the library's Earth-orientation, aberration or estimator code.
#pragma once

#include <erfa.h>
#include <erfam.h>

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

namespace nightsky::test {

using M3 = Eigen::Matrix3d;
using V3 = Eigen::Vector3d;

inline constexpr double kAs = 180.0 * 3600.0 / 3.14159265358979323846;

struct RefSample {
  std::int64_t t_ns;
  M3 C_body_gcrs;           // as reported
  double leap_extra_s = 0;  // 1 during an inserted leap second (its POSIX tag repeats 23:59:59)
};

/// How UT1 is tied to the time tags (method.md section 2): dut1 is UT1 - UTC at the reference
/// (first) sample, whose TAI - UTC is dat_ref; after it UT1 - TAI is held constant. dat_ref < 0:
/// every sample's own TAI - UTC (the same thing on a night without a leap second).
struct RefTime {
  double dut1 = 0.0;
  double dat_ref = -1.0;
};

struct RefStats {
  double mean = 0, rms = 0, std = 0, three_sigma = 0, max_abs = 0;
};

struct RefResult {
  std::size_t n = 0;
  M3 R;
  std::array<RefStats, 3> err, ang;
  double cross_rms = 0, cross_3s = 0;
  std::vector<V3> e;  // per sample, arcsec
};

inline void jd_parts(std::int64_t t_ns, double extra_s, double& d1, double& d2) {
  const std::int64_t day = t_ns >= 0 ? t_ns / 86400000000000LL : (t_ns + 1) / 86400000000000LL - 1;
  d1 = 2440587.5 + static_cast<double>(day);
  d2 = (static_cast<double>(t_ns - day * 86400000000000LL) * 1e-9 + extra_s) / 86400.0;
}

/// TAI - UTC (eraDat) of the UTC day of a POSIX time tag.
inline double ref_dat(std::int64_t t_ns) {
  double u1, u2;
  jd_parts(t_ns, 0.0, u1, u2);
  int iy, im, id;
  double fd, dat;
  eraJd2cal(u1, u2, &iy, &im, &id, &fd);
  eraDat(iy, im, id, 0.0, &dat);
  return dat;
}

/// TT (t1 + t2) and UT1 (ut1a + ut1b) of a UTC time tag, leap seconds from eraDat; `extra_s`
/// is the leap second in progress (RefSample::leap_extra_s), UT1 per RefTime.
inline void ref_dates(std::int64_t t_ns, const RefTime& time, double extra_s, double& t1,
                      double& t2, double& ut1a, double& ut1b) {
  const double tai_minus_tag = ref_dat(t_ns) + extra_s;
  jd_parts(t_ns, tai_minus_tag + 32.184, t1, t2);
  const double dat_ref = time.dat_ref < 0 ? tai_minus_tag : time.dat_ref;
  jd_parts(t_ns, time.dut1 + (tai_minus_tag - dat_ref), ut1a, ut1b);
}
inline void ref_dates(std::int64_t t_ns, double dut1, double& t1, double& t2, double& ut1a,
                      double& ut1b) {
  ref_dates(t_ns, RefTime{dut1, -1.0}, 0.0, t1, t2, ut1a, ut1b);
}

/// M_i = C_body_gcrs(corrected) * C_itrs_gcrs^T with ERFA's one-call IAU 2006/2000A matrix.
inline M3 ref_M(const RefSample& s, bool aberration, double dut1 = 0.0, double xp_as = 0.0,
                double yp_as = 0.0, double dat_ref = -1.0) {
  double t1, t2, ut1a, ut1b;
  ref_dates(s.t_ns, RefTime{dut1, dat_ref}, s.leap_extra_s, t1, t2, ut1a, ut1b);
  double rc2t[3][3];
  eraC2t06a(t1, t2, ut1a, ut1b, xp_as / kAs, yp_as / kAs, rc2t);
  M3 C_itrs_gcrs;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) C_itrs_gcrs(i, j) = rc2t[i][j];
  M3 C = s.C_body_gcrs;
  if (aberration) {
    double pvh[2][3], pvb[2][3];
    eraEpv00(t1, t2, pvh, pvb);
    double v[3];
    for (int i = 0; i < 3; ++i) v[i] = pvb[1][i] * ERFA_DAU / ERFA_DAYSEC / ERFA_CMPS;
    const double em =
        std::sqrt(pvh[0][0] * pvh[0][0] + pvh[0][1] * pvh[0][1] + pvh[0][2] * pvh[0][2]);
    const double bm1 = std::sqrt(1.0 - (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]));
    double b[3] = {C(2, 0), C(2, 1), C(2, 2)}, ab[3];
    eraAb(b, v, em, bm1, ab);
    const V3 bv(b[0], b[1], b[2]), abv = V3(ab[0], ab[1], ab[2]).normalized();
    const V3 axis = bv.cross(abv);
    const double ang = std::atan2(axis.norm(), bv.dot(abv));
    const M3 delta = Eigen::AngleAxisd(ang, axis.normalized()).toRotationMatrix();
    C = C * delta.transpose();
  }
  return C * C_itrs_gcrs.transpose();
}

/// C_body_cirs = C_body_gcrs(corrected) * C_cirs_gcrs^T, from M = C_body_itrs and ERFA's
/// one-call C_itrs_gcrs and C_cirs_gcrs (eraC2t06a, eraC2i06a): M * C_itrs_gcrs * C_cirs_gcrs^T.
inline M3 ref_body_cirs(std::int64_t t_ns, const M3& M, double dut1 = 0.0, double xp_as = 0.0,
                        double yp_as = 0.0, double dat_ref = -1.0, double leap_extra_s = 0.0) {
  double t1, t2, ut1a, ut1b;
  ref_dates(t_ns, RefTime{dut1, dat_ref}, leap_extra_s, t1, t2, ut1a, ut1b);
  double rc2t[3][3], rc2i[3][3];
  eraC2t06a(t1, t2, ut1a, ut1b, xp_as / kAs, yp_as / kAs, rc2t);
  eraC2i06a(t1, t2, rc2i);
  M3 C_itrs_gcrs, C_cirs_gcrs;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      C_itrs_gcrs(i, j) = rc2t[i][j];
      C_cirs_gcrs(i, j) = rc2i[i][j];
    }
  return M * C_itrs_gcrs * C_cirs_gcrs.transpose();
}

/// Dec scatter and RA rate of each body axis over samples (t, C_body_cirs), two passes: Dec by
/// atan2, its sample standard deviation (arcsec); RA by atan2, unwrapped, and the least-squares
/// slope against time (rad/s).
struct RefAxes {
  std::array<double, 3> dec_std_arcsec{}, ra_rate_rad_s{};
};
inline RefAxes ref_axes(const std::vector<std::int64_t>& t_ns, const std::vector<M3>& C_body_cirs) {
  RefAxes r;
  const std::size_t n = t_ns.size();
  std::vector<double> t(n);
  for (std::size_t i = 0; i < n; ++i) t[i] = static_cast<double>(t_ns[i] - t_ns[0]) * 1e-9;
  double tm = 0;
  for (double v : t) tm += v / static_cast<double>(n);
  for (int k = 0; k < 3; ++k) {
    std::vector<double> dec(n), ra(n);
    for (std::size_t i = 0; i < n; ++i) {
      const V3 a = C_body_cirs[i].row(k).transpose();
      dec[i] = std::atan2(a.z(), std::hypot(a.x(), a.y()));
      ra[i] = std::atan2(a.y(), a.x());
      if (i > 0) {  // unwrap
        while (ra[i] - ra[i - 1] > 3.14159265358979323846) ra[i] -= 2 * 3.14159265358979323846;
        while (ra[i] - ra[i - 1] < -3.14159265358979323846) ra[i] += 2 * 3.14159265358979323846;
      }
    }
    std::vector<double> dec_as(n);
    for (std::size_t i = 0; i < n; ++i) dec_as[i] = dec[i] * kAs;
    double dm = 0;
    for (double v : dec_as) dm += v / static_cast<double>(n);
    double var = 0;
    for (double v : dec_as) var += (v - dm) * (v - dm);
    r.dec_std_arcsec[k] = std::sqrt(var / static_cast<double>(n - 1));
    double rm = 0;
    for (double v : ra) rm += v / static_cast<double>(n);
    double sxy = 0, sxx = 0;
    for (std::size_t i = 0; i < n; ++i) {
      sxy += (t[i] - tm) * (ra[i] - rm);
      sxx += (t[i] - tm) * (t[i] - tm);
    }
    r.ra_rate_rad_s[k] = sxy / sxx;
  }
  return r;
}

inline V3 ref_log(const M3& D) {
  const Eigen::AngleAxisd aa(D);
  return aa.angle() * aa.axis();
}

inline RefStats ref_stats(const std::vector<double>& x) {
  RefStats s;
  const double n = static_cast<double>(x.size());
  double sum = 0, sq = 0;
  for (double v : x) {
    sum += v;
    sq += v * v;
    s.max_abs = std::max(s.max_abs, std::abs(v));
  }
  s.mean = sum / n;
  s.rms = std::sqrt(sq / n);
  double var = 0;
  for (double v : x) var += (v - s.mean) * (v - s.mean);
  s.std = std::sqrt(var / (n - 1));
  s.three_sigma = 3 * s.std;
  return s;
}

/// Two passes: R from all M_i, then every error about that final R.
inline RefResult ref_two_pass(const std::vector<M3>& Ms) {
  RefResult r;
  r.n = Ms.size();
  M3 B = M3::Zero();
  for (const auto& M : Ms) B += M;
  Eigen::JacobiSVD<M3> svd(B, Eigen::ComputeFullU | Eigen::ComputeFullV);
  M3 D = M3::Identity();
  D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant();
  r.R = svd.matrixU() * D * svd.matrixV().transpose();
  std::array<std::vector<double>, 3> e, a;
  for (const auto& M : Ms) {
    const V3 ei = -ref_log(M * r.R.transpose()) * kAs;
    r.e.push_back(ei);
    for (int k = 0; k < 3; ++k) {
      e[k].push_back(ei[k]);
      const V3 rm = M.row(k).transpose(), rr = r.R.row(k).transpose();
      a[k].push_back(std::atan2(rm.cross(rr).norm(), rm.dot(rr)) * kAs);
    }
  }
  for (int k = 0; k < 3; ++k) {
    r.err[k] = ref_stats(e[k]);
    r.ang[k] = ref_stats(a[k]);
  }
  double sq = 0;
  for (std::size_t i = 0; i < r.n; ++i) sq += e[0][i] * e[0][i] + e[1][i] * e[1][i];
  r.cross_rms = std::sqrt(sq / static_cast<double>(r.n));
  r.cross_3s = 3 * std::hypot(r.err[0].std, r.err[1].std);
  return r;
}

/// The tolerance of method.md section 4: 0.001" or 0.01 %, whichever is larger.
inline double tolerance(double reference) {
  return std::max(0.001, 1e-4 * std::abs(reference));
}

}  // namespace nightsky::test
