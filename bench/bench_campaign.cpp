// nightsky-bench-campaign: a campaign of nights replayed on every core (docs/performance.md).
//   nightsky-bench-campaign --dir /dev/shm/nb-campaign
// generates (once) 8 nights of 12 h at 10 Hz (3.5 M samples), each in a session directory
// `<dir>/<session>/capture.zst` (archive_capture, zstd level 1), and a plain copy of the first
// night; then reports, in the same run, wall-clock samples per second of:
//   * the campaign with N workers (default: every core) and with 1 worker;
//   * the first night alone, compressed, and the same night plain (nightsky-replay's path).
// The figures are those of replay_campaign (what `nightsky-replay --campaign` runs), and the
// campaign's per-night stats documents are checked equal between 1 and N workers.
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "nightsky/campaign/campaign_inputs.hpp"
#include "nightsky/campaign/campaign_json.hpp"
#include "nightsky/campaign/campaign_replay.hpp"
#include "nightsky/capture/capture_archive.hpp"
#include "nightsky/sim/capture_generator.hpp"
#include "process_cpu.hpp"

using namespace nightsky;
namespace fs = std::filesystem;

namespace {

double wall_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

sim::GeneratorConfig night_config(int k, double hours, double rate_hz) {
  sim::GeneratorConfig g;
  g.duration_s = hours * 3600.0;
  g.rate_hz = rate_hz;
  g.start = UtcNs{1797620400000000000 + static_cast<std::int64_t>(k) * 86400 * 1000000000LL};
  g.faults.outlier = 0.001;
  g.faults.crc = 0.001;
  g.faults.timeout = 0.001;
  g.faults.junk = 0.005;
  g.sky.seed = 100 + static_cast<unsigned>(k);
  return g;
}

std::string session_of(int k) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "night-%02d", k + 1);
  return buf;
}

std::uint64_t samples_of(const std::vector<CampaignNight>& nights) {
  std::uint64_t n = 0;
  for (const auto& night : nights) {
    if (!night.ok) continue;
    n += night.stats.samples.accepted + night.stats.samples.rejected.total();
  }
  return n;
}

struct Run {
  double wall = 1e300;
  double cpu = 0.0;  ///< CPU seconds of every thread during the best run
  std::uint64_t samples = 0;
  std::vector<CampaignNight> nights;
};

Run best_of(int repeats, const std::vector<CampaignNightInput>& inputs, unsigned workers) {
  Run best;
  for (int r = 0; r < repeats; ++r) {
    CampaignOptions o;
    o.workers = workers;
    const double t0 = wall_s(), c0 = bench::cpu_s();
    auto nights = replay_campaign(inputs, o);
    const double dt = wall_s() - t0, dc = bench::cpu_s() - c0;
    for (const auto& n : nights)
      if (!n.ok) std::fprintf(stderr, "night %s: %s\n", n.input.session.c_str(), n.error.c_str());
    if (dt < best.wall) {
      best.wall = dt;
      best.cpu = dc;
      best.samples = samples_of(nights);
      best.nights = std::move(nights);
    }
  }
  return best;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"nightsky-bench-campaign: campaign replay on every core"};
  std::string dir = "/dev/shm/nb-campaign";
  int nights = 8, repeats = 3;
  double hours = 12.0, rate_hz = 10.0;
  unsigned workers = 0;
  app.add_option("--dir", dir, "where the nights are kept (generated once)")->capture_default_str();
  app.add_option("--nights", nights, "nights in the campaign")->capture_default_str();
  app.add_option("--hours", hours, "length of each night")->capture_default_str();
  app.add_option("--rate-hz", rate_hz, "sample rate")->capture_default_str();
  app.add_option("--workers", workers, "campaign workers (0: every core)")->capture_default_str();
  app.add_option("--repeats", repeats, "runs of each measurement (the best is reported)")
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);

  fs::create_directories(dir);
  for (int k = 0; k < nights; ++k) {
    const std::string sdir = dir + "/" + session_of(k);
    if (fs::exists(sdir + "/capture.zst") && !fs::exists(sdir + "/capture")) continue;
    fs::create_directories(sdir);
    std::printf("generating %s (%.0f h at %.0f Hz) ...\n", sdir.c_str(), hours, rate_hz);
    std::fflush(stdout);
    auto g = night_config(k, hours, rate_hz);
    g.session_id = session_of(k);
    sim::generate_capture(g, sdir + "/capture");
    auto a = archive_capture(sdir + "/capture");
    if (!a) {
      std::fprintf(stderr, "%s\n", a.error().to_string().c_str());
      return 1;
    }
  }
  const std::string plain = dir + "/plain-night-01.cap";  // the first night, not compressed
  if (!fs::exists(plain)) {
    auto g = night_config(0, hours, rate_hz);
    g.session_id = session_of(0);
    sim::generate_capture(g, plain);
  }

  std::vector<CampaignNightInput> campaign;
  for (int k = 0; k < nights; ++k) {
    auto one = group_campaign_inputs({dir + "/" + session_of(k)});
    campaign.insert(campaign.end(), one.begin(), one.end());
  }
  const auto single_zst = group_campaign_inputs({dir + "/" + session_of(0)});
  const auto single_plain = group_campaign_inputs({plain});
  const unsigned n = campaign_workers(CampaignOptions{{}, {}, workers}, campaign.size());
  std::printf("machine: %u hardware threads; campaign: %zu nights; %d repeats, best shown\n",
              std::thread::hardware_concurrency(), campaign.size(), repeats);

  const Run all = best_of(repeats, campaign, n);
  const Run one_worker = best_of(repeats, campaign, 1);
  const Run zst = best_of(repeats, single_zst, 1);
  const Run pl = best_of(repeats, single_plain, 1);

  const bool same =
      make_campaign_json(all.nights).dump() == make_campaign_json(one_worker.nights).dump();
  auto line = [](const char* what, const Run& r) {
    std::printf("  %-38s %9llu samples  %7.3f s wall  %7.3f s CPU  %10.0f samples/s\n", what,
                static_cast<unsigned long long>(r.samples), r.wall, r.cpu,
                static_cast<double>(r.samples) / r.wall);
  };
  char label[64];
  std::snprintf(label, sizeof label, "campaign, %u workers", n);
  line(label, all);
  line("campaign, 1 worker", one_worker);
  line("one night, compressed (.zst)", zst);
  line("one night, plain", pl);
  const double rate_all = static_cast<double>(all.samples) / all.wall;
  const double rate_one = static_cast<double>(one_worker.samples) / one_worker.wall;
  std::printf("  campaign rate                 %10.0f samples/s   (target >= 2,000,000)\n",
              rate_all);
  std::printf("  N workers / 1 worker          %10.2fx            (target >= 1.6x)\n",
              rate_all / rate_one);
  std::printf("  compressed / plain (time)     %10.2fx            (target <= 1.2x)\n",
              zst.wall / pl.wall);
  // A single night decompresses on a second core (CaptureReaderOptions::decompress_thread):
  // its CPU seconds say what that costs.
  std::printf("  compressed / plain (CPU)      %10.2fx\n", zst.cpu / pl.cpu);
  std::printf("  per-night documents, N vs 1 worker: %s\n", same ? "identical" : "DIFFERENT");
  return same ? 0 : 1;
}
