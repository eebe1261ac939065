// nightsky-bench: the measurement core's speed and memory (issue "measurement core", item 8).
//   nightsky-bench --dir /tmp/nightsky-bench
// generates (once) a 12 h night at 10 Hz (432,000 samples), a 1 h and a 24 h night, then reports:
//   * end-to-end replay (parse + decode + estimate), samples per CPU second, one core;
//   * estimator update cost per sample (Estimator::add on prepared attitudes);
//   * the per-sample Earth-orientation cost, cached path vs the naive full IAU 2006/2000A path;
//   * peak resident memory of `nightsky-replay` over the 1 h and the 24 h capture (fresh
//     processes, so nothing of this benchmark's own memory is counted);
//   * with --zstd: archive_capture of the 12 h night at several zstd levels (ratio, MB/s of
//     compression and of verification) and replay of the compressed night against the plain one.
#include <fcntl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <vector>

#include "nightsky/capture/capture_archive.hpp"
#include "nightsky/pipeline/pipeline.hpp"
#include "nightsky/pipeline/replay.hpp"
#include "nightsky/sim/capture_generator.hpp"
#include "process_cpu.hpp"

using namespace nightsky;

namespace {

using nightsky::bench::cpu_s;

double wall_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

std::string ensure_capture(const std::string& dir, const std::string& name, double hours,
                           double rate) {
  const std::string path = dir + "/" + name;
  if (std::filesystem::exists(path)) return path;
  std::printf("generating %s (%.0f h at %.0f Hz) ...\n", path.c_str(), hours, rate);
  sim::GeneratorConfig g;
  g.duration_s = hours * 3600.0;
  g.rate_hz = rate;
  g.faults.outlier = 0.001;
  g.faults.crc = 0.001;
  g.faults.timeout = 0.001;
  g.faults.junk = 0.005;
  g.sky.seed = 99;
  sim::generate_capture(g, path);
  return path;
}

/// Runs `nightsky-replay --json CAPTURE` (the program a user runs, in a fresh process) and
/// returns its peak RSS (KiB), or -1 if it could not be run or failed.
long replay_peak_rss_kib(const std::string& replay_bin, const std::string& capture) {
  const pid_t pid = fork();
  if (pid == 0) {
    const int devnull = ::open("/dev/null", O_WRONLY);
    if (devnull >= 0) ::dup2(devnull, STDOUT_FILENO);
    ::execl(replay_bin.c_str(), replay_bin.c_str(), "--json", capture.c_str(),
            static_cast<char*>(nullptr));
    _exit(127);
  }
  if (pid < 0) return -1;
  int status = 0;
  rusage ru{};
  if (wait4(pid, &status, 0, &ru) != pid || !WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    return -1;
  }
  return ru.ru_maxrss;
}

/// A small process, forked before this benchmark grows, that runs replay_peak_rss_kib for it.
/// Needed because Linux carries a forked child's pre-exec peak (its copy of the parent's
/// resident pages) into ru_maxrss: a child of the grown benchmark would report the benchmark's
/// own ~100 MB, not the replay's.
class RssProbe {
 public:
  explicit RssProbe(std::string replay_bin) {
    int req[2], rep[2];
    if (::pipe(req) != 0 || ::pipe(rep) != 0) return;
    pid_ = fork();
    if (pid_ == 0) {
      ::close(req[1]);
      ::close(rep[0]);
      std::string path;
      char c;
      while (::read(req[0], &c, 1) == 1) {
        if (c != '\n') {
          path += c;
          continue;
        }
        const long kib = replay_peak_rss_kib(replay_bin, path);
        if (::write(rep[1], &kib, sizeof kib) != sizeof kib) break;
        path.clear();
      }
      _exit(0);
    }
    ::close(req[0]);
    ::close(rep[1]);
    to_ = req[1];
    from_ = rep[0];
  }
  ~RssProbe() {
    if (to_ >= 0) ::close(to_);
    if (from_ >= 0) ::close(from_);
    if (pid_ > 0) ::waitpid(pid_, nullptr, 0);
  }
  RssProbe(const RssProbe&) = delete;
  RssProbe& operator=(const RssProbe&) = delete;
  long peak_rss_kib(const std::string& capture) const {
    const std::string line = capture + "\n";
    long kib = -1;
    if (to_ < 0 || ::write(to_, line.data(), line.size()) != static_cast<ssize_t>(line.size()) ||
        ::read(from_, &kib, sizeof kib) != sizeof kib) {
      return -1;
    }
    return kib;
  }

 private:
  pid_t pid_ = -1;
  int to_ = -1, from_ = -1;
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"nightsky-bench: speed and memory of the measurement core"};
  std::string dir = "/tmp/nightsky-bench";
  int repeats = 3;
  bool skip_memory = false;
  std::string replay_bin = NIGHTSKY_BIN_DIR "/nightsky-replay";
  app.add_option("--dir", dir, "where the benchmark captures are kept")->capture_default_str();
  app.add_option("--repeats", repeats, "replays of the 12 h night (best is reported)")
      ->capture_default_str();
  app.add_flag("--skip-memory", skip_memory, "skip the 1 h / 24 h peak-memory comparison");
  app.add_option("--replay-bin", replay_bin, "nightsky-replay used for the peak-memory runs")
      ->capture_default_str();
  bool zstd = false;
  std::vector<int> zstd_levels = {1, 3, 6};
  app.add_flag("--zstd", zstd, "also measure compressed captures (archive levels, replay)");
  app.add_option("--zstd-levels", zstd_levels, "zstd levels archived (the first is replayed)")
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  const RssProbe rss_probe(replay_bin);  // before anything large is allocated
  std::filesystem::create_directories(dir);
  const std::string night = ensure_capture(dir, "night-12h-10hz.cap", 12, 10);

  // 1. End to end.
  double best_cpu = 1e300, best_wall = 1e300;
  std::uint64_t samples = 0;
  std::vector<std::pair<UtcNs, Mat3>> attitudes;
  for (int r = 0; r < repeats; ++r) {
    Pipeline p(PipelineConfig{}, Pipeline::Source::replay);
    const double c0 = cpu_s(), w0 = wall_s();
    auto rep = replay_captures({night}, p);
    const auto stats = p.stats_json();
    const double c1 = cpu_s(), w1 = wall_s();
    if (!rep) {
      std::fprintf(stderr, "%s\n", rep.error().to_string().c_str());
      return 1;
    }
    best_cpu = std::min(best_cpu, c1 - c0);
    best_wall = std::min(best_wall, w1 - w0);
    samples = stats["samples"]["accepted"].get<std::uint64_t>();
    for (const auto& [k, v] : stats["samples"]["rejected"].items())
      samples += v.get<std::uint64_t>();
  }
  std::printf(
      "end-to-end replay: %llu samples, best of %d: %.3f s CPU (%.3f s wall) -> %.0f samples/s\n",
      static_cast<unsigned long long>(samples), repeats, best_cpu, best_wall,
      static_cast<double>(samples) / best_cpu);

  // 2. Estimator update alone, on the night's attitudes.
  {
    Pipeline p(PipelineConfig{}, Pipeline::Source::replay);
    p.set_sample_hook([&](const SampleEvent& ev) {
      if (!ev.rejected) attitudes.emplace_back(ev.t, *ev.C_body_gcrs);
    });
    (void)replay_captures({night}, p);
  }
  {
    PipelineConfig cfg;
    Estimator est(cfg.estimator, cfg.earth);
    const double c0 = cpu_s();
    for (const auto& [t, C] : attitudes) est.add(t, C);
    const double c1 = cpu_s();
    const auto s = est.summary();
    const double c2 = cpu_s();
    std::printf(
        "estimator update: %.0f ns/sample over %zu samples (incl. Earth orientation, "
        "aberration, frame, windows); summary %.1f ms; cross-boresight rms %.3f\"\n",
        1e9 * (c1 - c0) / static_cast<double>(attitudes.size()), attitudes.size(), 1e3 * (c2 - c1),
        s.figures.cross_boresight ? s.figures.cross_boresight->rms_arcsec : 0.0);
    FrameAccumulator acc;
    std::vector<Mat3> Ms;
    ObservationBuilder b(cfg.earth, cfg.estimator.aberration);
    for (const auto& [t, C] : attitudes) Ms.push_back(b.build(t, C).C_body_itrs);
    const double c3 = cpu_s();
    for (const Mat3& M : Ms) acc.add(M);
    const double c4 = cpu_s();
    std::printf("frame accumulator alone: %.0f ns/sample (%llu re-anchors)\n",
                1e9 * (c4 - c3) / static_cast<double>(Ms.size()),
                static_cast<unsigned long long>(acc.reanchor_count()));
  }

  // 3. Cached vs naive Earth orientation (per sample).
  {
    PipelineConfig cfg;
    ObservationBuilder cached(cfg.earth, cfg.estimator.aberration);
    ObservationBuilder naive(cfg.earth, cfg.estimator.aberration);
    const std::size_t n = std::min<std::size_t>(attitudes.size(), 20000);
    double sink = 0.0;
    const double c0 = cpu_s();
    for (std::size_t i = 0; i < n; ++i)
      sink += cached.build(attitudes[i].first, attitudes[i].second).C_body_itrs(0, 0);
    const double c1 = cpu_s();
    for (std::size_t i = 0; i < n; ++i)
      sink += naive.build_full(attitudes[i].first, attitudes[i].second).C_body_itrs(0, 0);
    const double c2 = cpu_s();
    const double per_cached = (c1 - c0) / static_cast<double>(n);
    const double per_naive = (c2 - c1) / static_cast<double>(n);
    std::printf(
        "observation (Earth orientation + aberration): cached %.0f ns, naive %.0f ns per "
        "sample: naive/cached = %.0fx; naive end to end ~ %.0f samples/s (%g)\n",
        1e9 * per_cached, 1e9 * per_naive, per_naive / per_cached,
        static_cast<double>(samples) /
            (best_cpu + static_cast<double>(samples) * (per_naive - per_cached)),
        sink * 0.0);
  }

  // 4. Compressed captures: archive levels, and replay of the compressed night.
  if (zstd) {
    const double mb = static_cast<double>(std::filesystem::file_size(night)) / 1e6;
    std::string replay_zst;
    for (const int level : zstd_levels) {
      const std::string d = dir + "/zstd-" + std::to_string(level);
      std::filesystem::create_directories(d);
      const std::string cap = d + "/capture";
      std::filesystem::remove(cap + ".zst");
      std::filesystem::copy_file(night, cap, std::filesystem::copy_options::overwrite_existing);
      ArchiveOptions o;
      o.level = level;
      double c_start = 0, c_compressed = 0, c_synced = 0, c_verified = 0;
      o.step_hook = [&](ArchiveStep st) {
        if (st == ArchiveStep::tmp_created) c_start = cpu_s();
        if (st == ArchiveStep::compressed) c_compressed = cpu_s();
        if (st == ArchiveStep::tmp_synced) c_synced = cpu_s();
        if (st == ArchiveStep::verified) c_verified = cpu_s();
      };
      auto r = archive_capture(cap, o);
      if (!r) {
        std::fprintf(stderr, "%s\n", r.error().to_string().c_str());
        return 1;
      }
      std::printf(
          "zstd level %d: %.1f MB -> %.2f MB (ratio %.2f); compression %.3f s CPU = %.0f MB/s "
          "(wall incl. fsync %.3f s); verification %.3f s CPU = %.0f MB/s (wall %.3f s)\n",
          level, mb, static_cast<double>(r->compressed_bytes) / 1e6,
          static_cast<double>(r->plain_bytes) / static_cast<double>(r->compressed_bytes),
          c_compressed - c_start, mb / (c_compressed - c_start), r->compress_s,
          c_verified - c_synced, mb / (c_verified - c_synced), r->verify_s);
      if (replay_zst.empty()) replay_zst = r->archive_path;
    }
    // Plain and compressed replays interleaved, so that both see the same load.
    double best[2] = {1e300, 1e300};
    std::uint64_t n[2] = {0, 0};
    for (int r = 0; r < repeats; ++r) {
      for (int k = 0; k < 2; ++k) {
        Pipeline p(PipelineConfig{}, Pipeline::Source::replay);
        const double c0 = cpu_s();
        auto rep = replay_captures({k == 0 ? night : replay_zst}, p);
        const auto stats = p.stats_json();
        const double c1 = cpu_s();
        if (!rep) {
          std::fprintf(stderr, "%s\n", rep.error().to_string().c_str());
          return 1;
        }
        best[k] = std::min(best[k], c1 - c0);
        n[k] = stats["samples"]["accepted"].get<std::uint64_t>();
        for (const auto& [key, v] : stats["samples"]["rejected"].items())
          n[k] += v.get<std::uint64_t>();
      }
    }
    std::printf(
        "replay, best of %d: plain %.3f s CPU (%.0f samples/s), %s %.3f s CPU (%.0f samples/s): "
        "compressed/plain = %.2fx; same samples: %s\n",
        repeats, best[0], static_cast<double>(n[0]) / best[0], replay_zst.c_str(), best[1],
        static_cast<double>(n[1]) / best[1], best[1] / best[0], n[0] == n[1] ? "yes" : "NO");
    if (!skip_memory) {
      std::printf("peak RSS of `nightsky-replay --json`: plain %ld KiB, compressed %ld KiB\n",
                  rss_probe.peak_rss_kib(night), rss_probe.peak_rss_kib(replay_zst));
    }
  }

  // 5. Peak memory, 1 h vs 24 h.
  if (!skip_memory) {
    const std::string h1 = ensure_capture(dir, "night-1h-10hz.cap", 1, 10);
    const std::string h24 = ensure_capture(dir, "night-24h-10hz.cap", 24, 10);
    std::printf("peak RSS of `nightsky-replay --json`: 1 h capture %ld KiB, 24 h capture %ld KiB\n",
                rss_probe.peak_rss_kib(h1), rss_probe.peak_rss_kib(h24));
  }
  return 0;
}
