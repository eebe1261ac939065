// Tier 1: the incremental Allan deviation against a direct O(N) computation of the same
// definition (allan.hpp), on white noise (ADEV = sigma / sqrt(tau / tau0)), its insensitivity to
// a constant offset of the reference (shift()), and its O(log N) memory.
#include "nightsky/estimator/allan.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "nightsky/core/units.hpp"

using namespace nightsky;

namespace {

using Series = std::vector<Vec3>;

/// The definition written out (allan.hpp): contiguous segments, running sums X of each, the
/// overlapping terms D_p = X_p - 2 X_(p-m) + X_(p-2m) at p = 2m, 2m + s, ... (s the stride),
/// AVAR = sum (D_p / m)^2 / (2 T); the independent differences floor(N / m) - 1 per segment
/// decide which levels are published (at least kMinDifferences).
AllanResult direct_allan(const std::vector<Series>& segments, double tau0_s) {
  AllanResult r;
  for (int k = 0; k < 62; ++k) {
    const std::size_t m = std::size_t{1} << k;
    const std::size_t stride = std::max<std::size_t>(1, m / AllanAccumulator::kStrideDivisor);
    Vec3 sum_sq = Vec3::Zero();
    std::uint64_t d = 0, terms = 0;
    bool any_block = false;
    for (const Series& s : segments) {
      if (s.size() >= m) any_block = true;
      if (s.size() / m >= 2) d += s.size() / m - 1;
      std::vector<Vec3> x(s.size() + 1, Vec3::Zero());
      for (std::size_t i = 0; i < s.size(); ++i) x[i + 1] = x[i] + (s[i] - s[0]);
      for (std::size_t p = 2 * m; p <= s.size(); p += stride) {
        const Vec3 diff = (x[p] - 2.0 * x[p - m] + x[p - 2 * m]) / static_cast<double>(m);
        sum_sq += diff.cwiseProduct(diff);
        ++terms;
      }
    }
    if (!any_block) break;
    if (d < AllanAccumulator::kMinDifferences) continue;
    r.tau_s.push_back(tau0_s * static_cast<double>(m));
    r.differences.push_back(d);
    r.terms.push_back(terms);
    for (std::size_t a = 0; a < 3; ++a)
      r.adev_arcsec[a].push_back(rad_to_arcsec(
          std::sqrt(sum_sq[static_cast<Eigen::Index>(a)] / (2.0 * static_cast<double>(terms)))));
  }
  return r;
}

Series white_noise(std::size_t n, const Vec3& sigma_arcsec, std::uint64_t seed,
                   const Vec3& offset_rad = Vec3::Zero()) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  Series s(n);
  for (auto& e : s)
    e = offset_rad + arcsec_to_rad(1.0) * Vec3(sigma_arcsec.x() * g(rng), sigma_arcsec.y() * g(rng),
                                               sigma_arcsec.z() * g(rng));
  return s;
}

/// A series with a slow sinusoid and a drift on top of white noise (not white: the long taus
/// matter), to exercise the exact agreement where differences are not all alike.
Series coloured(std::size_t n, std::uint64_t seed) {
  Series s = white_noise(n, Vec3(2.0, 3.0, 20.0), seed);
  for (std::size_t i = 0; i < n; ++i) {
    const double t = static_cast<double>(i);
    s[i] +=
        arcsec_to_rad(1.0) * Vec3(4.0 * std::sin(t / 500.0), 1e-4 * t, 10.0 * std::cos(t / 90.0));
  }
  return s;
}

AllanResult run(const Series& s, double tau0_s) {
  AllanAccumulator a(tau0_s);
  for (const Vec3& e : s) a.add(e);
  return a.result();
}

void expect_same(const AllanResult& got, const AllanResult& want, double rel_tol) {
  ASSERT_EQ(got.tau_s.size(), want.tau_s.size());
  ASSERT_EQ(got.differences, want.differences);
  ASSERT_EQ(got.terms, want.terms);
  for (std::size_t i = 0; i < want.tau_s.size(); ++i) {
    EXPECT_DOUBLE_EQ(got.tau_s[i], want.tau_s[i]);
    for (std::size_t a = 0; a < 3; ++a) {
      const double w = want.adev_arcsec[a][i];
      EXPECT_NEAR(got.adev_arcsec[a][i], w, rel_tol * std::abs(w))
          << "tau " << want.tau_s[i] << " axis " << a;
    }
  }
}

TEST(Allan, WhiteNoiseFallsAsInverseSquareRootOfTau) {
  const Vec3 sigma(5.0, 5.0, 55.0);
  const std::size_t n = std::size_t{1} << 18;
  const double tau0 = 0.5;
  const AllanResult r = run(white_noise(n, sigma, 42), tau0);
  ASSERT_FALSE(r.tau_s.empty());
  int checked = 0;
  for (std::size_t i = 0; i < r.tau_s.size(); ++i) {
    // ADEV from D differences has a relative standard error of ~1/sqrt(2 D): judge the levels
    // with D >= 1000 (<= 2.2 %) to 3 % or 3 standard errors, whichever is larger.
    const double d = static_cast<double>(r.differences[i]);
    if (d < 1000.0) continue;
    const double tol = std::max(0.03, 3.0 / std::sqrt(2.0 * d));
    const double m = r.tau_s[i] / tau0;
    for (std::size_t a = 0; a < 3; ++a) {
      const double expected = sigma[static_cast<Eigen::Index>(a)] / std::sqrt(m);
      EXPECT_NEAR(r.adev_arcsec[a][i] / expected, 1.0, tol)
          << "tau " << r.tau_s[i] << " axis " << a;
    }
    ++checked;
  }
  EXPECT_GE(checked, 9);  // tau0 .. 256 tau0
  // Octave spacing.
  for (std::size_t i = 1; i < r.tau_s.size(); ++i)
    EXPECT_DOUBLE_EQ(r.tau_s[i], 2.0 * r.tau_s[i - 1]);
}

TEST(Allan, AgreesExactlyWithTheDirectComputation) {
  for (std::size_t n : {std::size_t{1}, std::size_t{7}, std::size_t{16}, std::size_t{1000},
                        std::size_t{65536}, std::size_t{100003}}) {
    const Series s = coloured(n, 7 + n);
    expect_same(run(s, 0.1), direct_allan({s}, 0.1), 1e-9);
  }
  // White noise too.
  const Series w = white_noise(50000, Vec3(1.0, 2.0, 30.0), 3);
  expect_same(run(w, 1.0), direct_allan({w}, 1.0), 1e-9);
}

TEST(Allan, PublishesOnlyLevelsWithAtLeastThreeDifferences) {
  // 16 samples: m = 1 (15 differences), 2 (7), 4 (3) are published; m = 8 (1) and 16 (0) not.
  const AllanResult r = run(white_noise(16, Vec3(1, 1, 1), 1), 2.0);
  ASSERT_EQ(r.tau_s.size(), 3u);
  EXPECT_EQ(r.tau_s.back(), 8.0);
  EXPECT_EQ(r.differences, (std::vector<std::uint64_t>{15, 7, 3}));
  EXPECT_TRUE(run({}, 1.0).tau_s.empty());
  EXPECT_TRUE(run(white_noise(3, Vec3(1, 1, 1), 1), 1.0).tau_s.empty());  // 2 differences
}

TEST(Allan, ConstantOffsetChangesNothing) {
  const Series s = coloured(40000, 11);
  const Series offset = [&] {
    Series o = s;
    for (auto& e : o) e += arcsec_to_rad(1.0) * Vec3(120.0, -75.0, 250.0);
    return o;
  }();
  expect_same(run(offset, 0.5), run(s, 0.5), 1e-9);
}

TEST(Allan, ShiftOfTheReferenceChangesNothing) {
  // The estimator re-anchors at arbitrary samples, mid-block at every level: after each
  // shift(delta) the same physical errors arrive as e + (accumulated deltas).
  const Series s = coloured(70001, 5);
  std::mt19937_64 rng(9);
  std::uniform_int_distribution<int> coin(0, 1500);
  std::normal_distribution<double> g(0.0, arcsec_to_rad(30.0));
  AllanAccumulator shifted(0.5);
  Vec3 total = Vec3::Zero();
  int shifts = 0;
  for (const Vec3& e : s) {
    if (coin(rng) == 0) {
      const Vec3 delta(g(rng), g(rng), g(rng));
      shifted.shift(delta);
      total += delta;
      ++shifts;
    }
    shifted.add(e + total);
  }
  ASSERT_GT(shifts, 20);
  expect_same(shifted.result(), run(s, 0.5), 1e-9);
}

TEST(Allan, BreakContinuityKeepsDifferencesWithinSegments) {
  const Series a = coloured(5000, 1), b = coloured(3333, 2), c = coloured(20000, 3);
  AllanAccumulator acc(1.0);
  for (const Series* seg : {&a, &b, &c}) {
    for (const Vec3& e : *seg) acc.add(e);
    acc.break_continuity();
  }
  expect_same(acc.result(), direct_allan({a, b, c}, 1.0), 1e-9);
  EXPECT_EQ(acc.levels(), 15u);  // longest run 20000: floor(log2 20000) + 1
}

TEST(Allan, MemoryGrowsAsLogN) {
  AllanAccumulator acc(0.1);
  std::mt19937_64 rng(1);
  std::normal_distribution<double> g(0.0, 1e-5);
  std::uint64_t next_check = 1;
  for (std::uint64_t n = 1; n <= (std::uint64_t{1} << 20) + 5; ++n) {
    acc.add(Vec3(g(rng), g(rng), g(rng)));
    if (n == next_check || n == next_check + 1 || n == 2 * next_check - 1) {
      const auto expected = static_cast<std::size_t>(std::floor(std::log2(double(n)))) + 1;
      ASSERT_EQ(acc.levels(), expected) << "n " << n;
    }
    if (n == 2 * next_check - 1) next_check *= 2;
  }
  EXPECT_EQ(acc.levels(), 21u);  // 2^20 + 5 samples
  EXPECT_EQ(acc.count(), (std::uint64_t{1} << 20) + 5);
  // Published: floor(N / 2^k) >= 4 blocks, i.e. k <= 18.
  EXPECT_EQ(acc.result().tau_s.size(), 19u);
}

}  // namespace

// --- The intervals (allan.hpp: edf from NIST SP 1065 Table 5) ------------------------------

namespace {

/// Fraction of the published points with an interval whose interval holds the theoretical
/// deviation, over nights of n samples: white noise sigma plus a random walk of step sigma_rw
/// (AVAR = sigma^2 / m + sigma_rw^2 (2 m^2 + 1) / (6 m) for averages of m samples).
struct AllanCoverage {
  int points = 0, contained = 0, undrawn = 0;
};

AllanCoverage allan_coverage(int nights, std::size_t n, const Vec3& sigma_arcsec,
                             const Vec3& rw_arcsec) {
  AllanCoverage cov;
  for (int night = 0; night < nights; ++night) {
    std::mt19937_64 rng(500 + static_cast<std::uint64_t>(night));
    std::normal_distribution<double> g(0.0, 1.0);
    AllanAccumulator acc(1.0);
    Vec3 walk = Vec3::Zero();
    for (std::size_t i = 0; i < n; ++i) {
      Vec3 w;
      for (int a = 0; a < 3; ++a) {
        walk[a] += rw_arcsec[a] * g(rng);
        w[a] = sigma_arcsec[a] * g(rng) + walk[a];
      }
      acc.add(arcsec_to_rad(1.0) * w);
    }
    const AllanResult r = acc.result();
    for (std::size_t a = 0; a < 3; ++a) {
      for (std::size_t i = 0; i < r.tau_s.size(); ++i) {
        const double m = r.tau_s[i];
        const double s2 = sigma_arcsec[static_cast<Eigen::Index>(a)],
                     q2 = rw_arcsec[static_cast<Eigen::Index>(a)];
        const double theory = std::sqrt(s2 * s2 / m + q2 * q2 * (2.0 * m * m + 1.0) / (6.0 * m));
        const auto& ci = r.ci95_arcsec[a][i];
        if (!ci) {
          ++cov.undrawn;
          EXPECT_LT(r.edf[a][i], AllanAccumulator::kMinEdf);
          continue;
        }
        EXPECT_LE((*ci)[0], r.adev_arcsec[a][i]);
        EXPECT_GE((*ci)[1], r.adev_arcsec[a][i]);
        ++cov.points;
        if ((*ci)[0] <= theory && theory <= (*ci)[1]) ++cov.contained;
      }
    }
  }
  std::printf(
      "Allan intervals: %d of %d points contain the theoretical deviation (%.1f %%), %d "
      "points without an interval\n",
      cov.contained, cov.points, 100.0 * cov.contained / std::max(cov.points, 1), cov.undrawn);
  return cov;
}

}  // namespace

TEST(AllanIntervals, EdfFormulasOfNistSp1065Table5) {
  // White FM, N = 1025 phase points, m = 1: (3 * 1024 / 2 - 2 * 1023 / 1025) * 4 / 9.
  EXPECT_NEAR(overlapping_avar_edf(1025, 1, 0), (1536.0 - 2.0 * 1023.0 / 1025.0) * 4.0 / 9.0, 1e-9);
  // Flicker FM: m = 1 and m = 8.
  EXPECT_NEAR(overlapping_avar_edf(1025, 1, -1), 2.0 * 1023.0 / (2.3 * 1025.0 - 4.9), 1e-12);
  EXPECT_NEAR(overlapping_avar_edf(1025, 8, -1), 5.0 * 1025.0 * 1025.0 / (32.0 * (1025.0 + 24.0)),
              1e-9);
  // Random walk FM at m = N / 4: about 2.
  EXPECT_NEAR(overlapping_avar_edf(4097, 1024, -2), 2.0, 0.01);
  // No term: no degrees of freedom.
  EXPECT_EQ(overlapping_avar_edf(16, 8, 0), 0.0);
  // Redder noise, fewer degrees of freedom at a long tau.
  EXPECT_GT(overlapping_avar_edf(100001, 1024, 0), overlapping_avar_edf(100001, 1024, -1));
  EXPECT_GT(overlapping_avar_edf(100001, 1024, -1), overlapping_avar_edf(100001, 1024, -2));
}

TEST(AllanIntervals, CoverTheWhiteNoiseDeviation) {
  const AllanCoverage cov = allan_coverage(100, 1 << 15, Vec3(5.0, 5.0, 55.0), Vec3::Zero());
  EXPECT_GE(cov.contained, 0.90 * cov.points);
  EXPECT_GE(cov.points, 100 * 3 * 10);
}

TEST(AllanIntervals, CoverWhiteNoiseWithARandomWalk) {
  // The random walk takes over from a few hundred samples on: white, then flicker-like, then
  // random walk slopes.
  const AllanCoverage cov =
      allan_coverage(100, 1 << 15, Vec3(5.0, 5.0, 55.0), Vec3(0.05, 0.1, 0.5));
  EXPECT_GE(cov.contained, 0.90 * cov.points);
}

TEST(AllanIntervals, IdentifiesTheNoiseType) {
  AllanAccumulator acc(0.5);
  std::mt19937_64 rng(3);
  std::normal_distribution<double> g(0.0, 1.0);
  double walk = 0.0;
  for (int i = 0; i < (1 << 16); ++i) {
    walk += g(rng);
    acc.add(arcsec_to_rad(1.0) * Vec3(g(rng), walk, 0.0));
  }
  const AllanResult r = acc.result();
  ASSERT_GE(r.tau_s.size(), 10u);
  for (std::size_t i = 1; i + 3 < r.tau_s.size(); ++i) {
    EXPECT_EQ(r.noise_alpha[0][i], 0) << "white at tau " << r.tau_s[i];
    EXPECT_EQ(r.noise_alpha[1][i], -2) << "random walk at tau " << r.tau_s[i];
  }
  // A constant axis: no variance, white by convention, and its interval [0, 0].
  EXPECT_EQ(r.adev_arcsec[2][0], 0.0);
}
