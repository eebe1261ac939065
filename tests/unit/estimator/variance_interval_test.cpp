// Tier 1: the std's effective sample size and 95 % interval (method.md section 9,
// variance_interval.hpp): chi-square quantiles against reference values, the accumulator's
// invariances (affine change of frame, explicit series, bounded memory), and coverage of the true
// sigma on synthetic nights, white and Gauss-Markov correlated, where an interval that ignores
// the correlation (N_eff = N) must and does fail.
#include "nightsky/estimator/variance_interval.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "nightsky/core/units.hpp"

using namespace nightsky;

namespace {

struct QuantileRef {
  double dof, p, x;
};

// mpmath (50 digits) bisection on the regularized lower incomplete gamma; the integer-dof values
// agree with the printed tables (e.g. 5.0239, 7.3778, 20.483, 129.56, 1089.53).
constexpr QuantileRef kQuantiles[] = {
    {1, 0.025, 0.00098206911717525602}, {1, 0.975, 5.0238861873148874},
    {2, 0.025, 0.050635615968579754},   {2, 0.975, 7.3777589082278708},
    {3.5, 0.025, 0.33887338430277083},  {3.5, 0.975, 10.262104227928704},
    {10, 0.025, 3.2469727802368411},    {10, 0.975, 20.483177350807394},
    {100, 0.025, 74.221927474923726},   {100, 0.975, 129.56119718583659},
    {1000, 0.025, 914.25715379925894},  {1000, 0.975, 1089.5309127749135},
    {1e5, 0.025, 99125.373300647352},   {1e5, 0.975, 100878.41530566557},
};

TEST(VarianceIntervalChi2, QuantilesMatchReferenceTo1e9) {
  for (const QuantileRef& r : kQuantiles) {
    const double x = chi2_quantile(r.p, r.dof);
    EXPECT_NEAR(x / r.x, 1.0, 1e-9) << "dof " << r.dof << " p " << r.p;
  }
}

TEST(VarianceIntervalChi2, IncompleteGammaClosedForms) {
  // P(1, x) = 1 - e^-x; P(1/2, x) = erf(sqrt x); and the quantile inverts P.
  for (double x : {1e-6, 0.01, 0.5, 1.0, 2.0, 7.0, 30.0}) {
    EXPECT_NEAR(regularized_gamma_p(1.0, x), -std::expm1(-x), 1e-14);
    EXPECT_NEAR(regularized_gamma_p(0.5, x), std::erf(std::sqrt(x)), 1e-14);
  }
  for (double dof : {0.3, 1.0, 4.7, 61.0, 2500.0})
    for (double p : {1e-6, 0.025, 0.5, 0.975, 0.999999})
      EXPECT_NEAR(regularized_gamma_p(0.5 * dof, 0.5 * chi2_quantile(p, dof)), p, 1e-12 + 1e-9 * p)
          << dof << " " << p;
}

TEST(VarianceIntervalChi2, WilsonHilfertyBeyond1e7MatchesTheIteration) {
  // Above 1e7 dof the quantile is Wilson-Hilferty alone: continuous with the iteration below.
  for (double p : {0.025, 0.975}) {
    const double below = chi2_quantile(p, 1e7 - 1.0) + 1.0;  // ~ shift by one dof
    const double above = chi2_quantile(p, 1e7 + 1e-3);
    EXPECT_NEAR(above / below, 1.0, 1e-9);
  }
}

TEST(VarianceIntervalChi2, IntervalFormula) {
  const StdInterval ci = std_interval(2.0, 11.0);
  EXPECT_NEAR(ci.lower, 2.0 * std::sqrt(10.0 / 20.483177350807394), 1e-12);
  EXPECT_NEAR(ci.upper, 2.0 * std::sqrt(10.0 / 3.2469727802368411), 1e-12);
}

// --- synthetic nights ---

/// First-order Gauss-Markov errors (correlation time tau_s, stationary std sigma_gm) plus white
/// noise sigma_w, independently per axis, radians; started from the stationary distribution.
std::vector<Vec3> gauss_markov_night(std::mt19937_64& rng, std::size_t n, double dt_s, double tau_s,
                                     double sigma_gm, double sigma_w) {
  std::normal_distribution<double> g(0.0, 1.0);
  const double phi = std::exp(-dt_s / tau_s);
  const double drive = sigma_gm * std::sqrt(1.0 - phi * phi);
  std::vector<Vec3> e(n);
  Vec3 x(g(rng), g(rng), g(rng));
  x *= sigma_gm;
  for (std::size_t i = 0; i < n; ++i) {
    e[i] = x + sigma_w * Vec3(g(rng), g(rng), g(rng));
    x = phi * x + drive * Vec3(g(rng), g(rng), g(rng));
  }
  return e;
}

std::vector<Vec3> white_night(std::mt19937_64& rng, std::size_t n, double sigma) {
  std::normal_distribution<double> g(0.0, sigma);
  std::vector<Vec3> e(n);
  for (Vec3& v : e) v = Vec3(g(rng), g(rng), g(rng));
  return e;
}

struct Coverage {
  int covered = 0, naive_covered = 0, cross_covered = 0, intervals = 0, nights = 0;
  double max_width_ratio = 0.0;  ///< width / plain chi-square (N - 1 dof) width
  double sum_n_eff_ratio = 0.0;  ///< sum n_eff / N
  double rate() const { return static_cast<double>(covered) / intervals; }
  double naive_rate() const { return static_cast<double>(naive_covered) / intervals; }
  double cross_rate() const { return static_cast<double>(cross_covered) / nights; }
};

void tally(Coverage& c, const std::vector<Vec3>& e, double true_sigma) {
  const StdIntervals r = std_intervals(e);
  const double n = static_cast<double>(e.size());
  for (std::size_t a = 0; a < 3; ++a) {
    const StdWithInterval& f = *r.axis[a];
    ++c.intervals;
    if (f.ci95.lower <= true_sigma && true_sigma <= f.ci95.upper) ++c.covered;
    const StdInterval naive = std_interval(f.std_dev, n);
    if (naive.lower <= true_sigma && true_sigma <= naive.upper) ++c.naive_covered;
    c.max_width_ratio =
        std::max(c.max_width_ratio, (f.ci95.upper - f.ci95.lower) / (naive.upper - naive.lower));
    c.sum_n_eff_ratio += f.n_eff / n;
  }
  ++c.nights;
  const StdWithInterval& x = *r.cross_boresight;
  const double true_cross = std::sqrt(2.0) * true_sigma;
  if (x.ci95.lower <= true_cross && true_cross <= x.ci95.upper) ++c.cross_covered;
}

constexpr int kNights = 200;

TEST(VarianceIntervalCoverage, WhiteGaussianNights) {
  // 200 nights of 20,000 samples (e.g. 2.8 h at 2 Hz), sigma 5", three independent axes each.
  std::mt19937_64 rng(20261215);
  const double sigma = arcsec_to_rad(5.0);
  Coverage c;
  for (int night = 0; night < kNights; ++night) tally(c, white_night(rng, 20000, sigma), sigma);
  std::printf(
      "white: coverage %.4f (%d intervals), cross %.4f, naive %.4f, mean n_eff/N %.4f, "
      "max width ratio %.4f\n",
      c.rate(), c.intervals, c.cross_rate(), c.naive_rate(), c.sum_n_eff_ratio / c.intervals,
      c.max_width_ratio);
  EXPECT_GE(c.rate(), 0.90);
  EXPECT_GE(c.cross_rate(), 0.90);
  // No wider than 1.2x the plain chi-square interval on any white night.
  EXPECT_LE(c.max_width_ratio, 1.2);
}

TEST(VarianceIntervalCoverage, GaussMarkovNights) {
  // 200 nights of 3 h at 4 Hz: Gauss-Markov with 60 s correlation time, 5" stationary std, plus
  // 1" white noise. N = 43,200 samples but only ~200 independent ones for the variance.
  std::mt19937_64 rng(7001);
  const double sigma_gm = arcsec_to_rad(5.0), sigma_w = arcsec_to_rad(1.0);
  const double true_sigma = std::hypot(sigma_gm, sigma_w);
  Coverage c;
  for (int night = 0; night < kNights; ++night)
    tally(c, gauss_markov_night(rng, 43200, 0.25, 60.0, sigma_gm, sigma_w), true_sigma);
  std::printf(
      "gauss-markov: coverage %.4f (%d intervals), cross %.4f, naive %.4f, mean n_eff/N "
      "%.5f\n",
      c.rate(), c.intervals, c.cross_rate(), c.naive_rate(), c.sum_n_eff_ratio / c.intervals);
  EXPECT_GE(c.rate(), 0.90);
  EXPECT_GE(c.cross_rate(), 0.90);
  // Ignoring the correlation is wrong: its coverage collapses.
  EXPECT_LT(c.naive_rate(), 0.90);
  // N_eff near the Gaussian value N / (1 + 2 sum rho_e(k)^2), rho_e(k) = (25/26) e^(-k dt/tau):
  // 1 + 2 * 0.9246 / (e^(2 dt/tau) - 1) = 222, N_eff / N = 0.0045.
  EXPECT_NEAR(c.sum_n_eff_ratio / c.intervals, 0.0045, 0.0012);
}

TEST(VarianceIntervalCoverage, HeavyTailedWhiteNightsAreNotOverConfident) {
  // Laplace errors (kurtosis 6): Var(s^2) = 5 sigma^4 / N, so N_eff ~ 2 N / 5. The Gaussian
  // relation (N_eff = N for white errors) would cover only ~75 %.
  std::mt19937_64 rng(99);
  const double b = arcsec_to_rad(5.0) / std::sqrt(2.0);  // Laplace scale for sigma = 5"
  std::exponential_distribution<double> ex(1.0);
  Coverage c;
  for (int night = 0; night < kNights; ++night) {
    std::vector<Vec3> e(10000);
    for (Vec3& v : e) v = b * Vec3(ex(rng) - ex(rng), ex(rng) - ex(rng), ex(rng) - ex(rng));
    tally(c, e, arcsec_to_rad(5.0));
  }
  std::printf("laplace: coverage %.4f, naive %.4f, mean n_eff/N %.4f\n", c.rate(), c.naive_rate(),
              c.sum_n_eff_ratio / c.intervals);
  EXPECT_GE(c.rate(), 0.90);
  EXPECT_LT(c.naive_rate(), 0.85);
  EXPECT_NEAR(c.sum_n_eff_ratio / c.intervals, 0.4, 0.06);
}

// --- the accumulator's invariances ---

TEST(VarianceIntervalAccumulator, AffineChangeAtQueryEqualsFeedingTheErrors) {
  std::mt19937_64 rng(5);
  const std::vector<Vec3> d =
      gauss_markov_night(rng, 30000, 0.25, 60.0, arcsec_to_rad(5.0), arcsec_to_rad(1.0));
  const Vec3 c = arcsec_to_rad(0.3) * Vec3(1.0, -2.0, 0.5);
  const Mat3 L = Mat3::Identity() - 0.5 * skew(c);
  StdIntervalAccumulator acc;
  for (const Vec3& v : d) acc.add(v);
  std::vector<Vec3> e;
  for (const Vec3& v : d) e.push_back(L * v - c);
  StdIntervalAccumulator direct;
  for (const Vec3& v : e) direct.add(v);
  const StdIntervals a = acc.result(L, c), b = direct.result(), s = std_intervals(e);
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_NEAR(a.axis[k]->std_dev / b.axis[k]->std_dev, 1.0, 1e-10);
    EXPECT_NEAR(a.axis[k]->n_eff / b.axis[k]->n_eff, 1.0, 1e-8);
    EXPECT_NEAR(s.axis[k]->std_dev / b.axis[k]->std_dev, 1.0, 1e-10);
    EXPECT_NEAR(s.axis[k]->n_eff / b.axis[k]->n_eff, 1.0, 1e-8);
    EXPECT_NEAR(a.axis[k]->ci95.lower / b.axis[k]->ci95.lower, 1.0, 1e-8);
    EXPECT_NEAR(a.axis[k]->ci95.upper / b.axis[k]->ci95.upper, 1.0, 1e-8);
  }
  EXPECT_NEAR(a.cross_boresight->n_eff / b.cross_boresight->n_eff, 1.0, 1e-8);
}

TEST(VarianceIntervalAccumulator, ChangeAnchorComposesWithTheQueryMap) {
  std::mt19937_64 rng(6);
  const std::vector<Vec3> d = white_night(rng, 5000, arcsec_to_rad(5.0));
  const Vec3 c1 = arcsec_to_rad(0.05) * Vec3(1.0, 1.0, -1.0);
  const Vec3 c2 = arcsec_to_rad(0.02) * Vec3(-3.0, 0.0, 2.0);
  const Mat3 L1 = Mat3::Identity() - 0.5 * skew(c1), L2 = Mat3::Identity() - 0.5 * skew(c2);
  // Half the samples before a re-anchoring, half after (given in the new anchor), as the frame
  // accumulator does.
  StdIntervalAccumulator acc;
  std::vector<Vec3> e;
  for (std::size_t i = 0; i < d.size(); ++i) {
    if (i == 2500) acc.change_anchor(L1, c1);
    const Vec3 v = i < 2500 ? d[i] : Vec3(L1 * d[i] - c1);
    acc.add(v);
    e.push_back(L2 * (L1 * d[i] - c1) - c2);
  }
  const StdIntervals a = acc.result(L2, c2), s = std_intervals(e);
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_NEAR(a.axis[k]->std_dev / s.axis[k]->std_dev, 1.0, 1e-10);
    EXPECT_NEAR(a.axis[k]->n_eff / s.axis[k]->n_eff, 1.0, 1e-8);
  }
}

TEST(VarianceIntervalAccumulator, MemoryIsBoundedAndNEffAtMostN) {
  StdIntervalAccumulator acc(64);
  std::mt19937_64 rng(8);
  std::normal_distribution<double> g(0.0, 1e-5);
  std::size_t most = 0;
  for (int i = 0; i < 100000; ++i) {
    acc.add(Vec3(g(rng), g(rng), g(rng)));
    most = std::max(most, acc.full_blocks());
  }
  EXPECT_LE(most, 64U);
  EXPECT_GE(acc.full_blocks(), 32U);
  EXPECT_EQ(acc.block_length(), 2048U);  // 100,000 / 2048 = 48.8 blocks
  const StdIntervals r = acc.result();
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_LE(r.axis[k]->n_eff, 100000.0);
    EXPECT_GE(r.axis[k]->n_eff, 0.5 * 100000.0);  // K = 48: ~20 % noise
    EXPECT_NEAR(r.axis[k]->std_dev, 1e-5, 1e-7);
  }
  EXPECT_LE(r.cross_boresight->n_eff, 200000.0);
  EXPECT_GE(r.cross_boresight->n_eff, 0.5 * 200000.0);
}

TEST(VarianceIntervalAccumulator, TooFewSamplesHaveNoFigure) {
  StdIntervalAccumulator acc;
  EXPECT_FALSE(acc.result().axis[0]);
  acc.add(Vec3(1e-5, 0.0, 0.0));
  EXPECT_FALSE(acc.result().axis[0]);
  EXPECT_FALSE(acc.result().cross_boresight);
  acc.add(Vec3(-1e-5, 0.0, 0.0));
  const StdIntervals r = acc.result();
  ASSERT_TRUE(r.axis[0]);
  EXPECT_NEAR(r.axis[0]->std_dev, std::sqrt(2.0) * 1e-5, 1e-18);
  EXPECT_EQ(r.axis[0]->n_eff, 2.0);  // at least 2, at most N
  EXPECT_GT(r.axis[0]->ci95.upper, r.axis[0]->std_dev);
  EXPECT_TRUE(std::isfinite(r.axis[0]->ci95.upper));
  EXPECT_FALSE(std_intervals({}).axis[0]);
}

}  // namespace
