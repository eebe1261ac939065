// nightsky-bench-joint: `nightsky-replay --joint` over several trackers of one mount
// (docs/performance.md).
//   nightsky-bench-joint --dir /dev/shm/nb-joint [--trackers 3 --hours 12 --rate-hz 10]
// generates (once) N captures of one night on one mount (sim::generate_mount_captures), and a
// 1 h night of the same mount for the memory comparison; then runs the real nightsky-replay
// --joint --json on each, best of --repeats, reporting wall time, CPU time and peak RSS of the
// child (wait4): the throughput target is >= 3 trackers x 12 h x 10 Hz in < 10 s, and the peak RSS
// must not grow with the night.
#include <fcntl.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "nightsky/sim/mount_model.hpp"

using namespace nightsky;
namespace fs = std::filesystem;

extern char** environ;

namespace {

struct Child {
  double wall_s = 0, cpu_s = 0;
  long max_rss_kib = 0;
  int status = -1;
};

Child run(const std::vector<std::string>& args) {
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
  const auto t0 = std::chrono::steady_clock::now();
  pid_t pid = 0;
  Child c;
  if (posix_spawn(&pid, argv[0], &fa, nullptr, argv.data(), environ) != 0) return c;
  struct rusage ru {};
  int st = 0;
  ::wait4(pid, &st, 0, &ru);
  c.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  c.cpu_s = static_cast<double>(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) +
            1e-6 * static_cast<double>(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
  c.max_rss_kib = ru.ru_maxrss;
  c.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  posix_spawn_file_actions_destroy(&fa);
  return c;
}

std::vector<std::string> mount(const std::string& dir, const std::string& name, std::size_t n,
                               double hours, double rate_hz) {
  std::vector<std::string> paths;
  for (std::size_t k = 0; k < n; ++k)
    paths.push_back(sim::tracker_capture_path(dir + "/" + name + ".cap", k + 1));
  bool have = true;
  for (const auto& p : paths) have = have && fs::exists(p);
  if (have) return paths;
  std::printf("generating %zu x %.0f h at %.0f Hz in %s ...\n", n, hours, rate_hz, dir.c_str());
  std::fflush(stdout);
  sim::SimOptions model;
  model.gen.duration_s = hours * 3600.0;
  model.gen.rate_hz = rate_hz;
  model.gen.faults.outlier = 0.001;
  model.gen.faults.timeout = 0.001;
  sim::MountOptions mo;
  mo.trackers = n;
  const double sig[3][3] = {{5, 5, 55}, {3, 3, 30}, {8, 8, 80}};
  for (std::size_t k = 0; k < n; ++k)
    for (int a = 0; a < 3; ++a) mo.noise.push_back(sig[k % 3][a]);
  sim::generate_mount_captures(sim::make_mount_config(model, mo), paths);
  return paths;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"nightsky-bench-joint: nightsky-replay --joint throughput and memory"};
  std::string dir = "/dev/shm/nb-joint";
  std::size_t trackers = 3;
  double hours = 12.0, rate_hz = 10.0;
  int repeats = 3;
  app.add_option("--dir", dir, "where the captures are kept (generated once)")
      ->capture_default_str();
  app.add_option("--trackers", trackers, "trackers on the mount")->capture_default_str();
  app.add_option("--hours", hours, "length of the night")->capture_default_str();
  app.add_option("--rate-hz", rate_hz, "sample rate")->capture_default_str();
  app.add_option("--repeats", repeats, "runs (the best is reported)")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  fs::create_directories(dir);
  char name[64];
  std::snprintf(name, sizeof name, "mount-%zux%gh-%gHz", trackers, hours, rate_hz);
  const auto night = mount(dir, name, trackers, hours, rate_hz);
  std::snprintf(name, sizeof name, "mount-%zux1h-%gHz", trackers, rate_hz);
  const auto hour = mount(dir, name, trackers, 1.0, rate_hz);
  const std::string replay = std::string(NIGHTSKY_BIN_DIR) + "/nightsky-replay";
  std::printf("machine: %u hardware threads; %d repeats, best shown\n",
              std::thread::hardware_concurrency(), repeats);
  int status = 0;
  for (const auto* set : {&night, &hour}) {
    std::vector<std::string> args = {replay, "--joint", "--json", "--no-progress"};
    args.insert(args.end(), set->begin(), set->end());
    Child best;
    best.wall_s = 1e300;
    for (int r = 0; r < repeats; ++r) {
      const Child c = run(args);
      if (c.status != 0) {
        std::fprintf(stderr, "nightsky-replay --joint exited %d\n", c.status);
        status = 1;
      }
      if (c.wall_s < best.wall_s) best = c;
    }
    const double samples =
        static_cast<double>(trackers) * (set == &night ? hours : 1.0) * 3600.0 * rate_hz;
    std::printf(
        "  %zu trackers x %4.0f h x %g Hz  %9.0f samples  %7.3f s wall  %7.3f s CPU  "
        "%10.0f samples/s  peak RSS %6.1f MiB\n",
        trackers, set == &night ? hours : 1.0, rate_hz, samples, best.wall_s, best.cpu_s,
        samples / best.wall_s, static_cast<double>(best.max_rss_kib) / 1024.0);
  }
  return status;
}
