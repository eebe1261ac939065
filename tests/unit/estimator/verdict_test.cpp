// Tier 1: the verdict (method.md section 9, verdict.hpp): boundaries of pass / fail /
// inconclusive, a tracker at its spec, hours_to_conclusive against reference values, "never",
// none, and the combination rule.
#include "nightsky/estimator/verdict.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace nightsky;

namespace {

AxisEvidence evidence(double std_dev, double n_eff, double hours, std::uint64_t count = 100000) {
  AxisEvidence e;
  e.count = count;
  e.std_dev = std_dev;
  e.ci = std_interval(std_dev, n_eff);
  e.n_eff = n_eff;
  e.elapsed_hours = hours;
  return e;
}

TEST(Verdict, AtSpecIsInconclusiveNeverFail) {
  for (double n_eff : {1e3, 1e6}) {
    const AxisVerdict v = judge_axis(evidence(5.0, n_eff, 8.0), 5.0);
    EXPECT_EQ(v.result, VerdictResult::inconclusive) << n_eff;
    EXPECT_FALSE(v.hours_to_conclusive) << n_eff;  // never
  }
  // Within 0.5 % of spec: never; just outside: a finite time.
  EXPECT_FALSE(judge_axis(evidence(5.024, 1e4, 2.0), 5.0).hours_to_conclusive);
  EXPECT_FALSE(judge_axis(evidence(4.976, 1e4, 2.0), 5.0).hours_to_conclusive);
  ASSERT_TRUE(judge_axis(evidence(5.03, 1e4, 2.0), 5.0).hours_to_conclusive);
  ASSERT_TRUE(judge_axis(evidence(4.97, 1e4, 2.0), 5.0).hours_to_conclusive);
}

TEST(Verdict, BoundariesOfPassAndFail) {
  AxisEvidence e = evidence(4.0, 1e4, 2.0);
  e.ci = {3.9, 5.0};  // upper at the spec: pass
  EXPECT_EQ(judge_axis(e, 5.0).result, VerdictResult::pass);
  EXPECT_EQ(*judge_axis(e, 5.0).hours_to_conclusive, 0.0);
  e.ci = {3.9, std::nextafter(5.0, 6.0)};
  EXPECT_EQ(judge_axis(e, 5.0).result, VerdictResult::inconclusive);
  e.std_dev = 6.0;
  e.ci = {5.0, 6.1};  // lower at the spec: not yet fail
  EXPECT_EQ(judge_axis(e, 5.0).result, VerdictResult::inconclusive);
  e.ci = {std::nextafter(5.0, 6.0), 6.1};
  EXPECT_EQ(judge_axis(e, 5.0).result, VerdictResult::fail);
  EXPECT_EQ(*judge_axis(e, 5.0).hours_to_conclusive, 0.0);
  // Clear cases from real intervals.
  EXPECT_EQ(judge_axis(evidence(4.8, 1e4, 2.0), 5.0).result, VerdictResult::pass);
  EXPECT_EQ(judge_axis(evidence(5.2, 1e4, 2.0), 5.0).result, VerdictResult::fail);
}

TEST(Verdict, HoursToConclusiveAboveSpec) {
  // std 5.05 vs spec 5.0 at N_eff 10,000 after 2 h (5,000 independent samples / h): the lower
  // bound reaches 5.0 at N_eff = 19,205.3289007939 (nu = 19,204.33; mpmath reference), i.e.
  // 1.84106578 h from now.
  const AxisVerdict v = judge_axis(evidence(5.05, 1e4, 2.0), 5.0);
  EXPECT_EQ(v.result, VerdictResult::inconclusive);
  ASSERT_TRUE(v.hours_to_conclusive);
  EXPECT_NEAR(*v.hours_to_conclusive, 1.84106578015877, 1e-6);
  const double n_needed = *n_eff_to_clear(5.05, 5.0);
  EXPECT_NEAR(n_needed, 19205.3289007939, 1e-5);
  EXPECT_NEAR(std_interval(5.05, n_needed).lower, 5.0, 1e-10);
  // A little more and it fails.
  EXPECT_EQ(judge_axis(evidence(5.05, n_needed * 1.001, 4.0), 5.0).result, VerdictResult::fail);
  EXPECT_EQ(judge_axis(evidence(5.05, n_needed * 0.999, 4.0), 5.0).result,
            VerdictResult::inconclusive);
}

TEST(Verdict, HoursToConclusiveBelowSpec) {
  // std 4.95: the upper bound reaches 5.0 at N_eff = 19,210.6100435907 (mpmath): 1.84212201 h.
  const AxisVerdict v = judge_axis(evidence(4.95, 1e4, 2.0), 5.0);
  EXPECT_EQ(v.result, VerdictResult::inconclusive);
  ASSERT_TRUE(v.hours_to_conclusive);
  EXPECT_NEAR(*v.hours_to_conclusive, 1.84212200871814, 1e-6);
  const double n_needed = *n_eff_to_clear(4.95, 5.0);
  EXPECT_NEAR(std_interval(4.95, n_needed).upper, 5.0, 1e-10);
  EXPECT_EQ(judge_axis(evidence(4.95, n_needed * 1.001, 4.0), 5.0).result, VerdictResult::pass);
  // The rate is n_eff per elapsed hour: twice the time for the same n_eff doubles the hours.
  EXPECT_NEAR(*judge_axis(evidence(4.95, 1e4, 4.0), 5.0).hours_to_conclusive,
              2.0 * 1.84212200871814, 2e-6);
}

TEST(Verdict, NoneWhenNothingToJudge) {
  AxisEvidence few = evidence(5.0, 1e4, 1.0, 1);
  const AxisVerdict v1 = judge_axis(few, 5.0);
  EXPECT_EQ(v1.result, VerdictResult::none);
  EXPECT_EQ(v1.reason, "fewer than 2 samples");
  EXPECT_FALSE(v1.hours_to_conclusive);
  AxisEvidence no_std;
  no_std.count = 10;
  const AxisVerdict v2 = judge_axis(no_std, 5.0);
  EXPECT_EQ(v2.result, VerdictResult::none);
  EXPECT_EQ(v2.reason, "no standard deviation");
  EXPECT_EQ(to_string(VerdictResult::none), "none");
  EXPECT_EQ(to_string(VerdictResult::inconclusive), "inconclusive");
}

TEST(Verdict, CombinationAndSpecsPerAxis) {
  // X and Y against the cross-boresight spec (5"), Z against the boresight spec (55").
  const Verdict all_pass = judge(
      {evidence(4.8, 1e4, 2.0), evidence(4.8, 1e4, 2.0), evidence(50.0, 1e4, 2.0)}, 5.0, 55.0);
  EXPECT_EQ(all_pass.result, VerdictResult::pass);
  EXPECT_TRUE(all_pass.reasons.empty());
  // Z at 50" would fail against the cross spec: the specs are not swapped.
  const Verdict z_incon = judge(
      {evidence(4.8, 1e4, 2.0), evidence(4.8, 1e4, 2.0), evidence(55.0, 1e4, 2.0)}, 5.0, 55.0);
  EXPECT_EQ(z_incon.axis[2].result, VerdictResult::inconclusive);
  EXPECT_EQ(z_incon.result, VerdictResult::inconclusive);
  const Verdict y_fail = judge(
      {evidence(4.8, 1e4, 2.0), evidence(5.3, 1e4, 2.0), evidence(55.0, 1e4, 2.0)}, 5.0, 55.0);
  EXPECT_EQ(y_fail.result, VerdictResult::fail);
  const Verdict none = judge({AxisEvidence{}, AxisEvidence{}, AxisEvidence{}}, 5.0, 55.0);
  EXPECT_EQ(none.result, VerdictResult::none);
  ASSERT_EQ(none.reasons.size(), 3U);
  EXPECT_EQ(none.reasons[0], "x: fewer than 2 samples");
  const Verdict part = judge({evidence(4.8, 1e4, 2.0), AxisEvidence{}, AxisEvidence{}}, 5.0, 55.0);
  EXPECT_EQ(part.result, VerdictResult::pass);
}

TEST(Verdict, EvidenceFromTheAccumulatorIsInArcsec) {
  StdWithInterval f;
  f.count = 1000;
  f.std_dev = 2.42406840554768e-05;  // 5" in radians
  f.n_eff = 900.0;
  f.ci95 = std_interval(f.std_dev, f.n_eff);
  const AxisEvidence e = evidence_arcsec(f, 1.5);
  EXPECT_NEAR(*e.std_dev, 5.0, 1e-9);
  EXPECT_NEAR(e.ci.lower, std_interval(5.0, 900.0).lower, 1e-9);
  EXPECT_EQ(e.n_eff, 900.0);
  EXPECT_EQ(e.elapsed_hours, 1.5);
  EXPECT_FALSE(evidence_arcsec(std::nullopt, 1.0).std_dev);
}

}  // namespace
