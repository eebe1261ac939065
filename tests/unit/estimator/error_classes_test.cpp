// Tier 1: the error classes by time scale (error_classes.hpp, method.md section 10) on synthetic
// 6 h nights at 4 Hz with the boresight 3 deg off the site latitude (35.7 deg): each injected
// class (white temporal noise, periodic pixel- and FOV-band errors, a linear drift) recovered
// within 10 % in std, the classes' variances adding up to the total within 2 %, a white-only
// night putting >= 95 % of its variance in temporal noise, a short night's null classes with
// their reasons; and the thermal slope (0.5 "/deg C) recovered within 10 % with its 95 %
// interval containing the truth, also when the residuals are correlated.
#include "nightsky/estimator/error_classes.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <ctime>
#include <optional>
#include <random>
#include <vector>

#include "nightsky/core/units.hpp"

using namespace nightsky;

namespace {

constexpr double kLatitudeDeg = 35.7;
constexpr double kDecDeg = kLatitudeDeg + 3.0;  // a few degrees off the zenith
constexpr double kPeriodS = 0.25;               // 4 Hz
constexpr double kNightS = 6.0 * 3600.0;

ErrorClassTimescales night_tau() {
  return tau_scales(kDecDeg * kRadPerDeg);
}

/// One synthetic night: the components separately (arcsec) and their sum, per sample.
struct Night {
  std::vector<UtcNs> t;
  std::vector<Vec3> e_rad;
  // Sample std of each injected component, arcsec, per axis; by ErrorClass.
  std::array<Vec3, kErrorClassCount> truth_std_arcsec{};
};

struct Injection {
  Vec3 white_arcsec = Vec3::Zero();
  Vec3 pixel_rms_arcsec = Vec3::Zero();
  Vec3 fov_rms_arcsec = Vec3::Zero();
  Vec3 drift_arcsec_per_h = Vec3::Zero();
  Vec3 offset_arcsec = Vec3::Zero();
  double duration_s = kNightS;
  std::uint64_t seed = 1;
};

Vec3 sample_std(const std::vector<Vec3>& v) {
  Vec3 mean = Vec3::Zero();
  for (const Vec3& x : v) mean += x;
  mean /= static_cast<double>(v.size());
  Vec3 ss = Vec3::Zero();
  for (const Vec3& x : v) ss += (x - mean).cwiseProduct(x - mean);
  return (ss / static_cast<double>(v.size() - 1)).cwiseSqrt();
}

Night make_night(const Injection& inj) {
  const ErrorClassTimescales tau = night_tau();
  std::mt19937_64 rng(inj.seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::uniform_real_distribution<double> jitter(-0.005, 0.005);  // non-uniform at 4 Hz, +-5 ms
  std::uniform_real_distribution<double> phase(0.0, 2.0 * kPi);
  // Pixel band: periods 2.5, 3 and 4 tau_px (between tau_px / 4 and 10 tau_px); FOV band:
  // tau_fov / 3 (between 10 tau_px and tau_fov), slightly different per axis.
  const Vec3 pixel_period_s = Vec3(3.0, 2.5, 4.0) * tau.tau_px_s;
  const Vec3 fov_period_s = Vec3(1.0 / 3.0, 0.3, 0.36) * tau.tau_fov_s;
  const Vec3 ph_px(phase(rng), phase(rng), phase(rng)), ph_fov(phase(rng), phase(rng), phase(rng));
  const auto n = static_cast<std::size_t>(inj.duration_s / kPeriodS);
  Night night;
  night.t.reserve(n);
  night.e_rad.reserve(n);
  std::array<std::vector<Vec3>, kErrorClassCount> parts;
  for (auto& p : parts) p.reserve(n);
  const std::int64_t t0_ns = 1'797'800'000LL * kNsPerSecond;
  for (std::size_t i = 0; i < n; ++i) {
    const double t_s = static_cast<double>(i) * kPeriodS + jitter(rng);
    Vec3 white, pixel, fov, drift;
    for (int a = 0; a < 3; ++a) {
      white[a] = inj.white_arcsec[a] * gauss(rng);
      pixel[a] = inj.pixel_rms_arcsec[a] * std::sqrt(2.0) *
                 std::sin(2.0 * kPi * t_s / pixel_period_s[a] + ph_px[a]);
      fov[a] = inj.fov_rms_arcsec[a] * std::sqrt(2.0) *
               std::sin(2.0 * kPi * t_s / fov_period_s[a] + ph_fov[a]);
      drift[a] = inj.drift_arcsec_per_h[a] * t_s / 3600.0;
    }
    parts[0].push_back(white);
    parts[1].push_back(pixel);
    parts[2].push_back(fov);
    parts[3].push_back(drift);
    night.t.push_back(UtcNs{t0_ns + static_cast<std::int64_t>(std::llround(t_s * 1e9))});
    night.e_rad.push_back(arcsec_to_rad(1.0) * (white + pixel + fov + drift + inj.offset_arcsec));
  }
  for (std::size_t c = 0; c < kErrorClassCount; ++c)
    night.truth_std_arcsec[c] = sample_std(parts[c]);
  return night;
}

ErrorClassesResult classes_of(const Night& night, double nominal_period_s = kPeriodS) {
  ErrorClassAccumulator acc(nominal_period_s);
  for (std::size_t i = 0; i < night.t.size(); ++i) acc.add(night.t[i], night.e_rad[i]);
  const auto r = acc.result(night_tau());
  EXPECT_TRUE(r.has_value());
  return *r;
}

double class_arcsec(const ErrorClassesResult& r, int axis, ErrorClass c) {
  const auto& v = r.axis[static_cast<std::size_t>(axis)].std_rad[static_cast<std::size_t>(c)];
  EXPECT_TRUE(v.has_value()) << to_key(c);
  return v ? rad_to_arcsec(*v) : 0.0;
}

/// sum over classes of var / total var, from the published std's.
double additivity_of(const ErrorClassesResult& r, int axis) {
  const AxisErrorClasses& ax = r.axis[static_cast<std::size_t>(axis)];
  double sum = ax.unresolved_std_rad * ax.unresolved_std_rad;
  for (const auto& s : ax.std_rad)
    if (s) sum += *s * *s;
  return sum / (ax.total_std_rad * ax.total_std_rad);
}

}  // namespace

TEST(ErrorClasses, TimescalesFromBoresightDeclination) {
  // method.md section 10: ~2.3 s per pixel and ~70 min across 15 deg at 35.7 deg.
  const ErrorClassTimescales t = tau_scales(kLatitudeDeg * kRadPerDeg, 28.0, 15.0);
  const double w = 7.2921e-5 * std::cos(kLatitudeDeg * kRadPerDeg);
  EXPECT_NEAR(t.tau_px_s, 28.0 / 206264.806 / w, 1e-4);
  EXPECT_NEAR(t.tau_fov_s, 15.0 * kRadPerDeg / w, 0.01);
  EXPECT_NEAR(t.tau_px_s, 2.3, 0.05);
  EXPECT_NEAR(t.tau_fov_s / 60.0, 74.0, 1.0);
  // The ST-16RT2 defaults: 15 deg over 1944 px.
  EXPECT_NEAR(kSt16rt2PixelScaleArcsec, 27.78, 0.01);
  const ErrorClassTimescales d = tau_scales(kLatitudeDeg * kRadPerDeg);
  EXPECT_NEAR(d.tau_px_s, t.tau_px_s * kSt16rt2PixelScaleArcsec / 28.0, 1e-9);
  // Boresight (body +Z) at Dec 38.7 deg: the third row of C_body_itrs.
  const double dec = kDecDeg * kRadPerDeg;
  Mat3 C;
  C << 0.0, 1.0, 0.0,                      //
      -std::sin(dec), 0.0, std::cos(dec),  //
      std::cos(dec), 0.0, std::sin(dec);
  EXPECT_NEAR(boresight_dec_rad(C), dec, 1e-12);
}

TEST(ErrorClasses, RecoversEachInjectedClassOnASixHourNight) {
  Injection inj;
  inj.white_arcsec = {3.0, 3.0, 30.0};
  inj.pixel_rms_arcsec = {2.0, 2.0, 20.0};
  inj.fov_rms_arcsec = {2.0, 2.0, 20.0};
  inj.drift_arcsec_per_h = {1.0, 1.0, 10.0};
  inj.offset_arcsec = {40.0, -25.0, 300.0};  // the reference is not the mean frame
  const Night night = make_night(inj);
  const ErrorClassesResult r = classes_of(night);
  for (int a = 0; a < 3; ++a) {
    for (std::size_t c = 0; c < kErrorClassCount; ++c) {
      const double truth = night.truth_std_arcsec[c][a];
      const double got = class_arcsec(r, a, static_cast<ErrorClass>(c));
      std::printf("axis %d %-15s truth %7.3f got %7.3f (%+.1f %%)\n", a,
                  to_key(static_cast<ErrorClass>(c)), truth, got, 100.0 * (got / truth - 1.0));
      EXPECT_NEAR(got / truth, 1.0, 0.10)
          << "axis " << a << " " << to_key(static_cast<ErrorClass>(c));
    }
    EXPECT_NEAR(additivity_of(r, a), 1.0, 0.02) << "axis " << a;
    EXPECT_NEAR(r.axis[static_cast<std::size_t>(a)].additivity, 1.0, 1e-9);
    EXPECT_EQ(r.axis[static_cast<std::size_t>(a)].unresolved_std_rad, 0.0);
  }
  for (const std::string& reason : r.null_reason) EXPECT_TRUE(reason.empty()) << reason;
  EXPECT_EQ(r.runs, 1u);
  EXPECT_NEAR(r.sample_interval_s, kPeriodS, 1e-6);
}

TEST(ErrorClasses, WhiteOnlyNightIsTemporalNoise) {
  Injection inj;
  inj.white_arcsec = {3.0, 3.0, 30.0};
  const ErrorClassesResult r = classes_of(make_night(inj));
  for (int a = 0; a < 3; ++a) {
    const double temporal = class_arcsec(r, a, ErrorClass::kTemporalNoise);
    const double total = rad_to_arcsec(r.axis[static_cast<std::size_t>(a)].total_std_rad);
    const double share = temporal * temporal / (total * total);
    std::printf("axis %d white-only: temporal share %.4f\n", a, share);
    EXPECT_GE(share, 0.95) << "axis " << a;
    EXPECT_NEAR(additivity_of(r, a), 1.0, 0.02);
  }
}

TEST(ErrorClasses, ConstantOffsetAndShiftChangeNothing) {
  Injection inj;
  inj.white_arcsec = {3.0, 3.0, 30.0};
  inj.fov_rms_arcsec = {2.0, 2.0, 20.0};
  inj.duration_s = 3.0 * 3600.0;
  const Night a = make_night(inj);
  inj.offset_arcsec = {500.0, -300.0, 2000.0};
  const Night b = make_night(inj);
  // The same night fed with the reference moved half-way: later errors carry +delta.
  const Vec3 delta = arcsec_to_rad(1.0) * Vec3(12.0, -7.0, 90.0);
  ErrorClassAccumulator shifted(kPeriodS);
  for (std::size_t i = 0; i < a.t.size(); ++i) {
    if (i == a.t.size() / 2) shifted.shift(delta);
    shifted.add(a.t[i], a.e_rad[i] + (i >= a.t.size() / 2 ? delta : Vec3::Zero()));
  }
  const ErrorClassesResult ra = classes_of(a), rb = classes_of(b);
  const ErrorClassesResult rs = *shifted.result(night_tau());
  for (std::size_t ax = 0; ax < 3; ++ax) {
    EXPECT_NEAR(rb.axis[ax].total_std_rad / ra.axis[ax].total_std_rad, 1.0, 1e-9);
    EXPECT_NEAR(rs.axis[ax].total_std_rad / ra.axis[ax].total_std_rad, 1.0, 1e-9);
    for (std::size_t c = 0; c < 3; ++c) {
      ASSERT_TRUE(ra.axis[ax].std_rad[c] && rb.axis[ax].std_rad[c] && rs.axis[ax].std_rad[c]);
      EXPECT_NEAR(*rb.axis[ax].std_rad[c] / *ra.axis[ax].std_rad[c], 1.0, 1e-6);
      EXPECT_NEAR(*rs.axis[ax].std_rad[c] / *ra.axis[ax].std_rad[c], 1.0, 1e-6);
    }
  }
}

TEST(ErrorClasses, ShortNightPublishesNullWithReason) {
  // One hour: shorter than tau_fov (~77 min at Dec 38.7 deg): FOV and slow cannot be told.
  Injection inj;
  inj.white_arcsec = {3.0, 3.0, 30.0};
  inj.pixel_rms_arcsec = {2.0, 2.0, 20.0};
  inj.fov_rms_arcsec = {2.0, 2.0, 20.0};
  inj.duration_s = 3600.0;
  const Night night = make_night(inj);
  const ErrorClassesResult r = classes_of(night);
  EXPECT_TRUE(r.null_reason[0].empty());
  EXPECT_TRUE(r.null_reason[1].empty());
  EXPECT_NE(r.null_reason[2].find("fov_spatial needs at least"), std::string::npos)
      << r.null_reason[2];
  EXPECT_NE(r.null_reason[3].find("slow needs at least"), std::string::npos) << r.null_reason[3];
  for (std::size_t a = 0; a < 3; ++a) {
    EXPECT_TRUE(r.axis[a].std_rad[0] && r.axis[a].std_rad[1]);
    EXPECT_FALSE(r.axis[a].std_rad[2] || r.axis[a].std_rad[3]);
    EXPECT_GT(r.axis[a].unresolved_std_rad, 0.0);  // the FOV-band error went there
    EXPECT_NEAR(additivity_of(r, static_cast<int>(a)), 1.0, 0.02);
    EXPECT_NEAR(class_arcsec(r, static_cast<int>(a), ErrorClass::kPixelSpatial) /
                    night.truth_std_arcsec[1][static_cast<Eigen::Index>(a)],
                1.0, 0.10);
  }
}

TEST(ErrorClasses, GapsEndRunsAndKeepThePartition) {
  Injection inj;
  inj.white_arcsec = {3.0, 3.0, 30.0};
  inj.pixel_rms_arcsec = {2.0, 2.0, 20.0};
  inj.fov_rms_arcsec = {2.0, 2.0, 20.0};
  inj.drift_arcsec_per_h = {1.0, 1.0, 10.0};
  Night night = make_night(inj);
  // Two 10-minute gaps and 5 % of samples rejected at random.
  Night cut;
  std::mt19937_64 rng(7);
  std::bernoulli_distribution reject(0.05);
  const std::int64_t t0 = night.t.front().ns;
  for (std::size_t i = 0; i < night.t.size(); ++i) {
    const double t_s = static_cast<double>(night.t[i].ns - t0) * 1e-9;
    if ((t_s > 7200.0 && t_s < 7800.0) || (t_s > 14400.0 && t_s < 15000.0)) continue;
    if (reject(rng)) continue;
    cut.t.push_back(night.t[i]);
    cut.e_rad.push_back(night.e_rad[i]);
  }
  const ErrorClassesResult r = classes_of(cut, 0.0);  // period learned from the intervals
  EXPECT_EQ(r.runs, 3u);
  EXPECT_NEAR(r.sample_interval_s, kPeriodS / 0.95, 0.01);
  for (int a = 0; a < 3; ++a) {
    EXPECT_NEAR(additivity_of(r, a), 1.0, 0.02);
    // Temporal and pixel are still where they were injected; the slow scales are coarser.
    EXPECT_NEAR(class_arcsec(r, a, ErrorClass::kTemporalNoise) / night.truth_std_arcsec[0][a], 1.0,
                0.10);
    EXPECT_NEAR(class_arcsec(r, a, ErrorClass::kPixelSpatial) / night.truth_std_arcsec[1][a], 1.0,
                0.10);
  }
}

TEST(ErrorClasses, MemoryIsLogarithmic) {
  ErrorClassAccumulator acc(kPeriodS);
  std::mt19937_64 rng(3);
  std::normal_distribution<double> g(0.0, 1e-5);
  for (std::int64_t i = 0; i < (1 << 20); ++i) acc.add(UtcNs{i * 250'000'000}, Vec3(g(rng), 0, 0));
  EXPECT_EQ(acc.levels(), 21u);  // floor(log2(2^20)) + 1
  EXPECT_FALSE(acc.result(night_tau()) == std::nullopt);
  ErrorClassAccumulator few(kPeriodS);
  few.add(UtcNs{0}, Vec3::Zero());
  few.add(UtcNs{250'000'000}, Vec3::Ones());
  EXPECT_FALSE(few.result(night_tau()).has_value());
}

// --- The classes' intervals (error_classes.hpp, "Intervals"; docs/method-notes.md) -----------

namespace {

/// How often, over nights of one injection with the seed varied, each class's interval
/// contains the injected truth (a class not injected: zero, i.e. the class insignificant).
struct Coverage {
  int nights = 0;
  std::array<std::array<int, kErrorClassCount>, 3> contains{};     ///< [axis][class]
  std::array<std::array<int, kErrorClassCount>, 3> significant{};  ///< [axis][class]
  int false_alarm_nights = 0;  ///< nights calling any class not injected significant
};

Coverage coverage_of(Injection inj, int nights, const std::array<bool, kErrorClassCount>& injected,
                     const char* name) {
  Coverage cov;
  for (int i = 0; i < nights; ++i) {
    inj.seed = 1000 + static_cast<std::uint64_t>(i);
    const Night night = make_night(inj);
    const ErrorClassesResult r = classes_of(night);
    ++cov.nights;
    bool false_alarm = false;
    for (std::size_t a = 0; a < 3; ++a) {
      for (std::size_t c = 0; c < kErrorClassCount; ++c) {
        const auto& iv = r.axis[a].interval[c];
        EXPECT_TRUE(iv.has_value());
        if (!iv) continue;
        const double truth =
            injected[c] ? night.truth_std_arcsec[c][static_cast<Eigen::Index>(a)] : 0.0;
        const double lo = rad_to_arcsec(iv->ci95_std_rad[0]),
                     hi = rad_to_arcsec(iv->ci95_std_rad[1]);
        if (injected[c] ? (lo <= truth && truth <= hi) : !iv->significant) ++cov.contains[a][c];
        if (iv->significant) ++cov.significant[a][c];
        if (iv->significant && !injected[c]) false_alarm = true;
        // The published std sits in its interval or, insignificant, below its upper bound.
        EXPECT_LE(rad_to_arcsec(*r.axis[a].std_rad[c]), hi * (1.0 + 1e-9));
        EXPECT_LE(lo, hi);
      }
    }
    if (false_alarm) ++cov.false_alarm_nights;
  }
  std::printf("%-12s nights calling a class not injected significant: %d/%d\n", name,
              cov.false_alarm_nights, nights);
  for (std::size_t a = 0; a < 3; ++a) {
    std::printf("%-12s axis %zu  contains truth:", name, a);
    for (std::size_t c = 0; c < kErrorClassCount; ++c)
      std::printf("  %s %d/%d", to_key(static_cast<ErrorClass>(c)), cov.contains[a][c], nights);
    std::printf("   significant:");
    for (std::size_t c = 0; c < kErrorClassCount; ++c) std::printf(" %d", cov.significant[a][c]);
    std::printf("\n");
  }
  return cov;
}

void expect_coverage(const Coverage& cov, double at_least) {
  for (std::size_t a = 0; a < 3; ++a)
    for (std::size_t c = 0; c < kErrorClassCount; ++c)
      EXPECT_GE(cov.contains[a][c], at_least * cov.nights)
          << "axis " << a << " " << to_key(static_cast<ErrorClass>(c));
}

Injection white_night() {
  Injection inj;
  inj.white_arcsec = {3.0, 3.0, 30.0};
  return inj;
}

constexpr int kCoverageNights = 100;

}  // namespace

TEST(ErrorClassIntervals, WhiteOnlyNightsCallEveryOtherClassInsignificant) {
  const Coverage cov =
      coverage_of(white_night(), kCoverageNights, {true, false, false, false}, "white");
  expect_coverage(cov, 0.90);
  // The twelve lower ends share 2.5 % (kClassLowerTail); with every lower end at 2.5 %, 7 of
  // these 100 nights called something significant.
  EXPECT_LE(cov.false_alarm_nights, 0.025 * kCoverageNights);
  // The temporal class is the night's noise: always significant.
  for (std::size_t a = 0; a < 3; ++a) EXPECT_EQ(cov.significant[a][0], kCoverageNights);
}

TEST(ErrorClassIntervals, CoverAnInjectedPixelBandError) {
  Injection inj = white_night();
  inj.pixel_rms_arcsec = {2.0, 2.0, 20.0};
  expect_coverage(coverage_of(inj, kCoverageNights, {true, true, false, false}, "white+pixel"),
                  0.90);
}

TEST(ErrorClassIntervals, CoverAnInjectedFovBandError) {
  Injection inj = white_night();
  inj.fov_rms_arcsec = {2.0, 2.0, 20.0};
  expect_coverage(coverage_of(inj, kCoverageNights, {true, false, true, false}, "white+fov"), 0.90);
}

TEST(ErrorClassIntervals, CoverAnInjectedDrift) {
  Injection inj = white_night();
  inj.drift_arcsec_per_h = {1.0, 1.0, 10.0};
  expect_coverage(coverage_of(inj, kCoverageNights, {true, false, false, true}, "white+drift"),
                  0.90);
}

TEST(ErrorClassIntervals, AClassTwiceItsDetectionLimitIsSignificant) {
  // The detection limit of a white-only night: the std at which a class just clears zero.
  Injection inj = white_night();
  inj.seed = 5;
  const ErrorClassesResult white = classes_of(make_night(inj));
  Vec3 limit_arcsec;
  for (std::size_t a = 0; a < 3; ++a) {
    const auto& iv = white.axis[a].interval[static_cast<std::size_t>(ErrorClass::kPixelSpatial)];
    ASSERT_TRUE(iv.has_value());
    limit_arcsec[static_cast<Eigen::Index>(a)] = rad_to_arcsec(iv->detection_limit_std_rad);
    std::printf("axis %zu pixel_spatial detection limit %.3f arcsec (white %.1f)\n", a,
                limit_arcsec[static_cast<Eigen::Index>(a)],
                inj.white_arcsec[static_cast<Eigen::Index>(a)]);
    // Far below the white noise itself, and above nothing.
    EXPECT_GT(limit_arcsec[static_cast<Eigen::Index>(a)], 0.0);
    EXPECT_LT(limit_arcsec[static_cast<Eigen::Index>(a)],
              0.5 * inj.white_arcsec[static_cast<Eigen::Index>(a)]);
  }
  int significant_twice = 0, significant_half = 0;
  constexpr int kNights = 40;
  for (int i = 0; i < kNights; ++i) {
    inj.seed = 2000 + static_cast<std::uint64_t>(i);
    inj.pixel_rms_arcsec = 2.0 * limit_arcsec;
    const ErrorClassesResult twice = classes_of(make_night(inj));
    inj.pixel_rms_arcsec = 0.5 * limit_arcsec;
    const ErrorClassesResult half = classes_of(make_night(inj));
    for (std::size_t a = 0; a < 3; ++a) {
      significant_twice += twice.axis[a].interval[1]->significant ? 1 : 0;
      significant_half += half.axis[a].interval[1]->significant ? 1 : 0;
    }
  }
  std::printf("pixel at 2x the detection limit significant %d/%d, at 0.5x %d/%d\n",
              significant_twice, 3 * kNights, significant_half, 3 * kNights);
  EXPECT_GE(significant_twice, 0.9 * 3 * kNights);
  EXPECT_LE(significant_half, 0.3 * 3 * kNights);
}

// --- Thermal slope ---------------------------------------------------------------------------

namespace {

/// Detector temperature over a night: cooling from -5 to -15 deg C (exponential, 2 h time
/// constant) plus the reading noise.
double temperature_degC(double t_s, double noise) {
  const double cooling = -5.0 - 10.0 * (1.0 - std::exp(-t_s / 7200.0)) / (1.0 - std::exp(-3.0));
  return cooling + noise;
}

}  // namespace

namespace {

/// A 6 h night at 4 Hz: e = slope T_true + white + a periodic error of the given rms and period
/// (phase per axis), fed with T_true + 0.05 deg C of reading noise.
std::optional<ThermalSlopeResult> thermal_night(const Vec3& slope_arcsec, const Vec3& white,
                                                const Vec3& periodic_rms, double period_s,
                                                std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  ThermalSlope slope;
  const auto n = static_cast<std::size_t>(kNightS / kPeriodS);
  for (std::size_t i = 0; i < n; ++i) {
    const double t_s = static_cast<double>(i) * kPeriodS;
    const double temp_true = temperature_degC(t_s, 0.0);
    Vec3 e;
    for (int a = 0; a < 3; ++a)
      e[a] = slope_arcsec[a] * temp_true + white[a] * g(rng) +
             periodic_rms[a] * std::sqrt(2.0) * std::sin(2.0 * kPi * t_s / period_s + a);
    slope.add(arcsec_to_rad(1.0) * (e + Vec3(10.0, 20.0, 30.0)), temp_true + 0.05 * g(rng));
  }
  return slope.result();
}

}  // namespace

TEST(ErrorClassesThermal, RecoversTheSlopeWithItsInterval) {
  // x, y: 0.5 "/deg C; z: 5 "/deg C (the boresight's error scale is 10 times the others', as for
  // every class above; at 0.5 "/deg C, 30 " of white noise alone gives z a 6 % standard error).
  // Residuals: white 3/3/30 " and a pixel-band periodic error of 2/2/20 " (3 tau_px).
  const Vec3 slope_arcsec(0.5, 0.5, 5.0);
  const auto r = thermal_night(slope_arcsec, Vec3(3.0, 3.0, 30.0), Vec3(2.0, 2.0, 20.0),
                               3.0 * night_tau().tau_px_s, 11);
  ASSERT_TRUE(r.has_value());
  EXPECT_GT(r->temperature_std_degC, 2.0);
  for (std::size_t a = 0; a < 3; ++a) {
    const ThermalSlopeAxis& ax = r->axis[a];
    const double b = rad_to_arcsec(ax.slope_rad_per_degC);
    const double lo = rad_to_arcsec(ax.ci95_rad_per_degC[0]);
    const double hi = rad_to_arcsec(ax.ci95_rad_per_degC[1]);
    const double truth = slope_arcsec[static_cast<Eigen::Index>(a)];
    std::printf("axis %zu slope %.4f \"/C [%.4f, %.4f] n_eff %.0f (truth %.2f)\n", a, b, lo, hi,
                ax.n_eff, truth);
    EXPECT_NEAR(b / truth, 1.0, 0.10);
    EXPECT_LE(lo, truth);
    EXPECT_GE(hi, truth);
  }
}

TEST(ErrorClassesThermal, FovBandResidualWidensTheInterval) {
  // A FOV-band error (2/2/20 ", tau_fov / 3) changes on the temperature's own time scale: it
  // projects onto T by chance (~0.05 "/deg C, 1 sigma, over phases) and the interval must say
  // so: N_eff far below N, the truth inside, the slope within 25 % (~2.5 sigma).
  const Vec3 slope_arcsec(0.5, 0.5, 5.0);
  const auto r = thermal_night(slope_arcsec, Vec3(3.0, 3.0, 30.0), Vec3(2.0, 2.0, 20.0),
                               night_tau().tau_fov_s / 3.0, 11);
  ASSERT_TRUE(r.has_value());
  const auto n = static_cast<double>(r->count);
  for (std::size_t a = 0; a < 3; ++a) {
    const ThermalSlopeAxis& ax = r->axis[a];
    const double truth = slope_arcsec[static_cast<Eigen::Index>(a)];
    std::printf("axis %zu FOV-band residual: slope %.4f \"/C [%.4f, %.4f] n_eff %.0f\n", a,
                rad_to_arcsec(ax.slope_rad_per_degC), rad_to_arcsec(ax.ci95_rad_per_degC[0]),
                rad_to_arcsec(ax.ci95_rad_per_degC[1]), ax.n_eff);
    EXPECT_NEAR(rad_to_arcsec(ax.slope_rad_per_degC) / truth, 1.0, 0.25);
    EXPECT_LE(rad_to_arcsec(ax.ci95_rad_per_degC[0]), truth);
    EXPECT_GE(rad_to_arcsec(ax.ci95_rad_per_degC[1]), truth);
    EXPECT_LT(ax.n_eff, 0.01 * n);  // the correlated residual counted
  }
}

TEST(ErrorClassesThermal, IntervalCoversOnCorrelatedResiduals) {
  // 400 nights of 2 h at 1 Hz, residual AR(1) with a 60 s correlation time, temperature
  // smooth: the 95 % interval must contain the truth about 95 % of the time (the iid interval
  // would cover ~30 %).
  const int nights = 400;
  int covered = 0;
  std::mt19937_64 rng(5);
  std::normal_distribution<double> g(0.0, 1.0);
  const double phi = std::exp(-1.0 / 60.0);
  for (int k = 0; k < nights; ++k) {
    ThermalSlope slope;
    double ar = 0.0;
    for (int i = 0; i < 7200; ++i) {
      const double t_s = i;
      ar = phi * ar + std::sqrt(1.0 - phi * phi) * g(rng);
      const double temp = temperature_degC(3.0 * t_s, 0.0);
      slope.add(Vec3(0.5 * temp + 3.0 * ar, 0.0, 0.0) * 1e-5, temp);
    }
    const auto r = slope.result();
    ASSERT_TRUE(r.has_value());
    const auto& ci = r->axis[0].ci95_rad_per_degC;
    if (ci[0] <= 0.5e-5 && 0.5e-5 <= ci[1]) ++covered;
  }
  const double coverage = covered / static_cast<double>(nights);
  std::printf("thermal interval coverage on AR(1) residuals: %.3f\n", coverage);
  EXPECT_GE(coverage, 0.90);
  EXPECT_LE(coverage, 0.99);
}

TEST(ErrorClassesThermal, StudentTQuantiles) {
  // Tables (e.g. NIST/SEMATECH e-Handbook 1.3.6.7.2), two-sided 95 %.
  EXPECT_NEAR(student_t_quantile(0.975, 1.0), 12.7062, 1e-4);
  EXPECT_NEAR(student_t_quantile(0.975, 2.0), 4.3027, 1e-4);
  EXPECT_NEAR(student_t_quantile(0.975, 10.0), 2.2281, 1e-4);
  EXPECT_NEAR(student_t_quantile(0.975, 30.0), 2.0423, 1e-4);
  EXPECT_NEAR(student_t_quantile(0.975, 100.0), 1.9840, 1e-4);
  EXPECT_NEAR(student_t_quantile(0.975, 1e6), 1.959966, 1e-5);
  EXPECT_NEAR(student_t_quantile(0.975, 9999.0), student_t_quantile(0.975, 10001.0), 1e-6);
  EXPECT_NEAR(student_t_quantile(0.025, 10.0), -2.2281, 1e-4);
  EXPECT_FALSE(ThermalSlope().result().has_value());
}

namespace {
/// This thread's CPU time, s: on the shared build machine wall time counts other jobs.
double thread_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}
}  // namespace

// Hand-run throughput loop (not a test: it asserts nothing):
//   nightsky_estimator_tests --gtest_also_run_disabled_tests --gtest_filter='*DISABLED_Throughput*'
TEST(ErrorClasses, DISABLED_ThroughputNsPerSample) {
  const std::size_t n = 1u << 23;
  std::vector<Vec3> e(4096);
  std::mt19937_64 rng(1);
  std::normal_distribution<double> g(0.0, 1e-5);
  for (Vec3& v : e) v = Vec3(g(rng), g(rng), g(rng));
  ErrorClassAccumulator acc(kPeriodS);
  ThermalSlope slope;
  const double start = thread_cpu_s();
  for (std::size_t i = 0; i < n; ++i)
    acc.add(UtcNs{static_cast<std::int64_t>(i) * 250'000'000}, e[i & 4095]);
  const double mid = thread_cpu_s();
  for (std::size_t i = 0; i < n; ++i) slope.add(e[i & 4095], static_cast<double>(i & 255));
  const double end = thread_cpu_s();
  const auto r = acc.result(night_tau());
  const auto s = slope.result();
  std::printf(
      "ErrorClassAccumulator::add %.1f ns/sample, ThermalSlope::add %.1f ns/sample "
      "(%zu samples; %.3g %.3g)\n",
      1e9 * (mid - start) / static_cast<double>(n), 1e9 * (end - mid) / static_cast<double>(n), n,
      r ? r->axis[0].total_std_rad : 0.0, s ? s->axis[0].slope_rad_per_degC : 0.0);
}
