// DuskCrossings and the dusk rule of NightSplitter on chosen time tags: the Sun setting through
// an altitude found once per day, at the time eraAtco13 (refraction off) puts it; a new night
// exactly once per dusk while samples continue through the dawn and the day; together with the
// gap rule; at a site where the Sun never gets that low.
#include "nightsky/daemon/dusk_crossings.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "nightsky/daemon/night_splitter.hpp"
#include "support/sun_reference.hpp"

namespace nightsky {
namespace {

constexpr std::int64_t kS = kNsPerSecond;
constexpr std::int64_t kDay0 = 1'797'552'000LL * kS;  // 2026-12-18T00:00:00Z
constexpr double kLat = 35.7, kLon = 51.4;            // Tehran: sunset ~13:27 UTC in December

UtcNs at_s(double s) {
  return UtcNs{kDay0 + static_cast<std::int64_t>(std::llround(s * 1e9))};
}

/// When eraAtco13's altitude falls through h between a and b (bisection to 1 ms).
UtcNs reference_dusk(UtcNs a, UtcNs b, double h_deg) {
  EXPECT_GT(test::atco13_sun_altitude_deg(a, kLat, kLon), h_deg);
  EXPECT_LE(test::atco13_sun_altitude_deg(b, kLat, kLon), h_deg);
  while (b.ns - a.ns > 1'000'000) {
    const UtcNs m{a.ns + (b.ns - a.ns) / 2};
    (test::atco13_sun_altitude_deg(m, kLat, kLon) > h_deg ? a : b) = m;
  }
  return b;
}

SessionConfig dusk_at(double h_deg, double gap_s = 0.0) {
  SessionConfig c;
  c.new_night_after_gap_s = gap_s;
  c.new_night_at_sun_altitude_deg = h_deg;
  return c;
}

SiteConfig site(double lat = kLat, double lon = kLon) {
  return SiteConfig{lat, lon};
}

TEST(DuskCrossings, OneDescendingCrossingPerDayAtTheTimeEraAtco13Gives) {
  for (const double h : {-6.0, 0.0, -18.0, 5.0}) {
    DuskCrossings d(h, kLat, kLon, EarthConfig{});
    std::vector<UtcNs> found;
    UtcNs from = at_s(0);
    for (int day = 0; day < 3; ++day) {
      const UtcNs to = at_s((day + 1) * 86400.0);
      // Asked as the splitter asks: from the latest sample, every 10 s.
      for (UtcNs t{from.ns + 10 * kS}; t <= to; t.ns += 10 * kS) {
        if (const auto c = d.first_in(from, t)) {
          found.push_back(*c);
          from = t;
        }
      }
    }
    ASSERT_EQ(found.size(), 3u) << h;
    for (const UtcNs c : found) {
      const UtcNs ref = reference_dusk(UtcNs{c.ns - 600 * kS}, UtcNs{c.ns + 600 * kS}, h);
      // 0.05 deg is ~12 s at dusk here; the grid and the model do better than 0.2 s (measured
      // 0.02 s at -6 deg).
      EXPECT_LT(std::abs(seconds_between(ref, c)), 0.2) << h << " " << format_utc_iso(c);
    }
    // 3 days of 60 s grid points, and nothing more, for 26,000 queries.
    EXPECT_LE(d.evaluations(), 3u * 1440u + 2u);
    EXPECT_GE(d.evaluations(), 3u * 1440u);
  }
}

TEST(DuskCrossings, ACrossingCountsInTheHalfOpenInterval) {
  DuskCrossings d(-6.0, kLat, kLon, EarthConfig{});
  const auto c = d.first_in(at_s(0), at_s(86400));
  ASSERT_TRUE(c);
  EXPECT_EQ(d.first_in(UtcNs{c->ns - 1}, *c), c);          // (after, until]: until included
  EXPECT_FALSE(d.first_in(*c, UtcNs{c->ns + 3600 * kS}));  // after excluded
  EXPECT_FALSE(d.first_in(at_s(0), UtcNs{c->ns - 1}));
  EXPECT_FALSE(d.first_in(*c, *c));
  // The Sun is below -6 deg at the crossing's next minute, above it a minute before.
  EXPECT_LT(d.sun_altitude_deg(UtcNs{c->ns + 60 * kS}), -6.0);
  EXPECT_GT(d.sun_altitude_deg(UtcNs{c->ns - 60 * kS}), -6.0);
  // Time tags that step back are searched again.
  EXPECT_EQ(d.first_in(at_s(0), at_s(86400)), c);
}

TEST(DuskCrossings, AGapOfWeeksIsSearchedOverItsLastEightDays) {
  DuskCrossings d(-6.0, kLat, kLon, EarthConfig{});
  const UtcNs until = at_s(30 * 86400.0);
  const auto c = d.first_in(at_s(0), until);
  ASSERT_TRUE(c);
  EXPECT_GE(c->ns, until.ns - DuskCrossings::kMaxCells * DuskCrossings::kGridNs);
  EXPECT_LT(c->ns, until.ns - 7 * 86400 * kS);  // the first dusk of those 8 days
  EXPECT_EQ(d.evaluations(), static_cast<std::uint64_t>(DuskCrossings::kMaxCells) + 1u);
}

TEST(DuskCrossings, WhereTheSunNeverGetsThatLowThereIsNone) {
  // 78 N in June: the Sun stays above +10 deg all day.
  DuskCrossings d(-6.0, 78.0, 15.0, EarthConfig{});
  const std::int64_t june = 1'782'042'300LL * kS;
  EXPECT_FALSE(d.first_in(UtcNs{june}, UtcNs{june + 5 * 86400 * kS}));
}

/// Feeds samples as NightBoundary does (ask, then add; a new night resets); returns the indices
/// of the samples that started a new night.
std::vector<std::size_t> split(NightSplitter& s, const std::vector<UtcNs>& samples) {
  std::vector<std::size_t> starts;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    if (s.starts_new_night(samples[i])) {
      starts.push_back(i);
      s.reset();
    }
    s.add(samples[i]);
  }
  return starts;
}

TEST(NightSplitterDusk, ANewNightExactlyOncePerDuskWithSamplesThroughTheDawnAndTheDay) {
  // A tracker that never stops solving: a sample every 5 s for 4 days, no gap at all.
  std::vector<UtcNs> samples;
  for (double s = 0; s < 4 * 86400.0; s += 5.0) samples.push_back(at_s(s));
  NightSplitter gap_only(SessionConfig{});
  EXPECT_TRUE(split(gap_only, samples).empty());  // the gap rule alone never fires

  NightSplitter s(dusk_at(-6.0, 10800.0), site(), EarthConfig{});
  ASSERT_TRUE(s.dusk());
  const auto starts = split(s, samples);
  ASSERT_EQ(starts.size(), 4u);
  DuskCrossings ref(-6.0, kLat, kLon, EarthConfig{});
  for (std::size_t k = 0; k < starts.size(); ++k) {
    const std::size_t i = starts[k];
    // The first sample after that day's dusk.
    const auto dusk = ref.first_in(samples[i - 1], samples[i]);
    ASSERT_TRUE(dusk) << k;
    EXPECT_EQ(static_cast<std::int64_t>((samples[i].ns - kDay0) / (86400 * kS)),
              static_cast<std::int64_t>(k));
    const UtcNs want = reference_dusk(UtcNs{dusk->ns - 600 * kS}, UtcNs{dusk->ns + 600 * kS}, -6.0);
    EXPECT_LE(samples[i - 1], want) << k;
    EXPECT_LE(std::abs(seconds_between(want, samples[i])), 6.0) << k;
  }
}

TEST(NightSplitterDusk, WithTheGapRuleEitherStartsANightButADuskInsideTheGapCountsOnce) {
  // Samples only in the dark (the Sun below -12 deg), every 10 s, for 3 days from midnight UTC
  // (03:30 local, dark): each day is a gap of ~12 h that holds the dusk: one new night per day,
  // not two.
  DuskCrossings sun(-12.0, kLat, kLon, EarthConfig{});
  std::vector<UtcNs> samples;
  for (double s = 0; s < 3 * 86400.0; s += 10.0) {
    if (sun.sun_altitude_deg(at_s(s)) < -12.0) samples.push_back(at_s(s));
  }
  NightSplitter both(dusk_at(-6.0, 10800.0), site(), EarthConfig{});
  EXPECT_EQ(split(both, samples).size(), 3u);
  NightSplitter dusk_only(dusk_at(-6.0, 0.0), site(), EarthConfig{});
  EXPECT_EQ(split(dusk_only, samples), split(both, samples));
  NightSplitter gap_only(SessionConfig{});
  EXPECT_EQ(split(gap_only, samples), split(both, samples));

  // A cloud of 4 h in the middle of the second night: the gap rule splits there too; the dusk
  // rule alone does not.
  std::vector<UtcNs> cloudy;
  const UtcNs cloud_from = at_s(86400.0 + 18 * 3600.0), cloud_to = at_s(86400.0 + 22 * 3600.0);
  for (const UtcNs t : samples)
    if (t < cloud_from || t >= cloud_to) cloudy.push_back(t);
  NightSplitter both2(dusk_at(-6.0, 10800.0), site(), EarthConfig{});
  EXPECT_EQ(split(both2, cloudy).size(), 4u);
  NightSplitter dusk_only2(dusk_at(-6.0, 0.0), site(), EarthConfig{});
  EXPECT_EQ(split(dusk_only2, cloudy).size(), 3u);
}

TEST(NightSplitterDusk, AResumedNightIsSplitWhenTheSunSetSinceItsLastSample) {
  NightSplitter s(dusk_at(-6.0, 10800.0), site(), EarthConfig{});
  DuskCrossings ref(-6.0, kLat, kLon, EarthConfig{});
  const auto dusk = ref.first_in(at_s(0), at_s(86400));
  ASSERT_TRUE(dusk);
  s.reset(UtcNs{dusk->ns - 60 * kS});  // resumed: its last sample a minute before dusk
  EXPECT_FALSE(s.starts_new_night(UtcNs{dusk->ns - 1}));
  EXPECT_TRUE(s.starts_new_night(UtcNs{dusk->ns + 30 * kS}));  // 90 s later: no gap, but dusk
  EXPECT_EQ(s.dusk_before(UtcNs{dusk->ns + 30 * kS}), dusk);
  s.reset();
  EXPECT_FALSE(s.starts_new_night(UtcNs{dusk->ns + 30 * kS}));  // no previous sample
}

}  // namespace
}  // namespace nightsky
