// nightsky-bench-dusk: what the dusk rule ([session] new_night_at_sun_altitude_deg) costs
// nightskyd per sample (docs/performance.md).
//   nightsky-bench-dusk [--hours 24] [--rate-hz 10] [--repeats 5]
// Feeds a day of time tags at the poll rate through NightSplitter as NightBoundary does (ask at
// each request, add the sample, reset at a new night), with the gap rule only and with both
// rules, and reports CPU ns per sample of each and the difference; and the cost of one Sun
// altitude evaluation (SunPosition::altitude_rad, a grid point). CPU time
// (CLOCK_PROCESS_CPUTIME_ID), best of the repeats.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <ctime>

#include "nightsky/core/units.hpp"
#include "nightsky/daemon/night_splitter.hpp"
#include "nightsky/earth/sun_position.hpp"
#include "process_cpu.hpp"

using namespace nightsky;

namespace {

using nightsky::bench::cpu_s;

constexpr std::int64_t kT0 = 1'797'552'000LL * kNsPerSecond;  // 2026-12-18T00:00:00Z

struct Result {
  double cpu_s = 1e300;
  std::uint64_t nights = 0;
  std::uint64_t evaluations = 0;
};

Result run(const SessionConfig& cfg, std::int64_t samples, std::int64_t step_ns, int repeats) {
  Result best;
  for (int r = 0; r < repeats; ++r) {
    NightSplitter s(cfg, SiteConfig{35.7, 51.4}, EarthConfig{});
    std::uint64_t nights = 0;
    const double t0 = cpu_s();
    for (std::int64_t i = 0; i < samples; ++i) {
      const UtcNs t{kT0 + i * step_ns};
      if (s.starts_new_night(t)) {
        ++nights;
        s.reset();
      }
      s.add(t);
    }
    const double dt = cpu_s() - t0;
    if (dt < best.cpu_s) {
      best.cpu_s = dt;
      best.nights = nights;
      best.evaluations = s.dusk() ? s.dusk()->evaluations() : 0;
    }
  }
  return best;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"nightsky-bench-dusk: the dusk rule's cost per sample"};
  double hours = 24.0, rate_hz = 10.0;
  int repeats = 5;
  app.add_option("--hours", hours, "span of time tags")->capture_default_str();
  app.add_option("--rate-hz", rate_hz, "poll rate")->capture_default_str();
  app.add_option("--repeats", repeats, "runs (the best is reported)")->capture_default_str();
  CLI11_PARSE(app, argc, argv);

  const auto step_ns = static_cast<std::int64_t>(1e9 / rate_hz);
  const auto samples = static_cast<std::int64_t>(hours * 3600.0 * rate_hz);
  SessionConfig gap;
  SessionConfig dusk;
  dusk.new_night_at_sun_altitude_deg = -6.0;
  const Result a = run(gap, samples, step_ns, repeats);
  const Result b = run(dusk, samples, step_ns, repeats);
  std::printf("%lld samples at %.0f Hz over %.0f h (Tehran, from 2026-12-18T00:00Z), best of %d\n",
              static_cast<long long>(samples), rate_hz, hours, repeats);
  std::printf("gap rule only      %8.1f ns/sample  (%llu new nights)\n",
              a.cpu_s * 1e9 / static_cast<double>(samples),
              static_cast<unsigned long long>(a.nights));
  std::printf("gap + dusk rule    %8.1f ns/sample  (%llu new nights, %llu Sun evaluations)\n",
              b.cpu_s * 1e9 / static_cast<double>(samples),
              static_cast<unsigned long long>(b.nights),
              static_cast<unsigned long long>(b.evaluations));
  std::printf("the dusk rule      %8.1f ns/sample\n",
              (b.cpu_s - a.cpu_s) * 1e9 / static_cast<double>(samples));

  // One evaluation, on the 60 s grid as DuskCrossings asks.
  const int n = 20000;
  double best = 1e300, sink = 0.0;
  for (int r = 0; r < repeats; ++r) {
    SunPosition sun;
    const double t0 = cpu_s();
    for (int i = 0; i < n; ++i)
      sink += sun.altitude_rad(UtcNs{kT0 + i * 60LL * kNsPerSecond}, 35.7 * kRadPerDeg,
                               51.4 * kRadPerDeg);
    best = std::min(best, cpu_s() - t0);
  }
  std::printf("Sun altitude       %8.2f us/evaluation (60 s grid)  [%g]\n", best * 1e6 / n,
              sink / n);
  return 0;
}
