// nightskyd under load: N clients x M requests on the control socket plus W
// watch streams while the daemon acquires from the pty simulator; or an endurance run. RSS and
// open descriptors are sampled periodically (min/max over the run, and one line per sample in
// endurance mode). Prints figures for docs/performance.md. Not a test.
#include <sys/socket.h>
#include <sys/un.h>

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <cstdio>
#include <iostream>
#include <mutex>
#include <sstream>
#include <string_view>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>

#include "nightsky/capture/capture_reader.hpp"
#include "nightsky/daemon/session.hpp"
#include "nightsky/sim/capture_generator.hpp"
#include "support/daemon_harness.hpp"

using namespace nightsky::test;

namespace {

/// One request, one reply line on an open connection; seconds, or < 0 on failure (no reply, or
/// an error reply such as "too many clients").
double timed_request(int fd, const std::string& line, std::string& buf) {
  const auto t0 = Clock::now();
  const std::string req = line + "\n";
  if (::send(fd, req.data(), req.size(), MSG_NOSIGNAL) < 0) return -1;
  for (;;) {
    const auto nl = buf.find('\n');
    if (nl != std::string::npos) {
      const double d = std::chrono::duration<double>(Clock::now() - t0).count();
      const bool error =
          std::string_view(buf).substr(0, nl).find("\"class\":\"error\"") != std::string::npos;
      buf.erase(0, nl + 1);
      return error ? -1 : d;
    }
    char tmp[65536];
    const ssize_t n = ::read(fd, tmp, sizeof tmp);
    if (n <= 0) return -1;
    buf.append(tmp, static_cast<std::size_t>(n));
  }
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const auto i = static_cast<std::size_t>(p * static_cast<double>(v.size() - 1));
  return v[i];
}

std::uint64_t get(const nlohmann::json& j, const char* a, const char* b) {
  return j.contains(a) && j[a].contains(b) && j[a][b].is_number_unsigned()
             ? j[a][b].get<std::uint64_t>()
             : 0;
}

/// Samples resolved by the estimator, accepted or rejected for any reason: every poll ends as
/// exactly one of them, so polls - outcomes is what was lost (or is still in flight).
std::uint64_t outcomes(const nlohmann::json& stats) {
  if (!stats.contains("samples")) return 0;
  std::uint64_t n = get(stats, "samples", "accepted");
  if (stats["samples"].contains("rejected")) {
    for (const auto& [k, v] : stats["samples"]["rejected"].items()) n += v.get<std::uint64_t>();
  }
  return n;
}

/// CPU time (user + system) of `pid` so far, seconds (/proc/PID/stat fields 14 and 15).
double cpu_seconds(pid_t pid) {
  const std::string stat = read_file("/proc/" + std::to_string(pid) + "/stat");
  const auto rp = stat.rfind(')');  // the command name may contain spaces
  if (rp == std::string::npos) return 0;
  std::istringstream in(stat.substr(rp + 2));
  std::string field;
  unsigned long long utime = 0, stime = 0;
  for (int i = 3; i <= 15 && in >> field; ++i) {
    if (i == 14) utime = std::stoull(field);
    if (i == 15) stime = std::stoull(field);
  }
  return static_cast<double>(utime + stime) / static_cast<double>(::sysconf(_SC_CLK_TCK));
}

struct ProcSample {
  double t_s = 0;
  long rss_kib = 0;
  std::size_t fds = 0;
  nlohmann::json status;  ///< endurance mode only (else empty)
};

unsigned long long ull(std::uint64_t v) {
  return static_cast<unsigned long long>(v);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"nightskyd load / endurance benchmark"};
  int clients = 50, requests = 200, watchers = 5, max_clients = 0;
  double rate_hz = 10.0, endurance_s = 0.0, sample_s = 0.0;
  std::string request = "status";
  app.add_option("--clients", clients);
  app.add_option("--requests", requests, "per client");
  app.add_option("--watchers", watchers);
  app.add_option("--max-clients", max_clients,
                 "daemon.max_clients written into the daemon's config (0: clients + watchers + 4; "
                 "the daemon's own default is 32)");
  app.add_option("--rate-hz", rate_hz, "acquisition rate");
  app.add_option("--request", request, "request line each client sends (status, stats)");
  app.add_option("--endurance-s", endurance_s, "endurance mode: run this long, no clients");
  app.add_option("--sample-s", sample_s,
                 "RSS/fd sampling period, seconds (0: 60 in endurance mode, 0.5 under load)");
  std::vector<double> windows_s;
  app.add_option("--windows-s", windows_s,
                 "estimator.windows_s for the daemon (default: its own, 600 and 3600 s); the "
                 "longest window's samples are kept in memory, ~80 bytes each, so RSS grows "
                 "until it is full");
  double resume_hours = 0.0;
  app.add_option("--resume-hours", resume_hours,
                 "start the daemon on a resumed night: a simulated capture of this many hours at "
                 "--rate-hz, ending now, written as the state directory's current session (so "
                 "the estimator holds a long night, its windows full)");
  std::string resume_cache;
  app.add_option("--resume-cache", resume_cache,
                 "keep the generated night in this directory and reuse it in later runs (it then "
                 "ends as many minutes before now as it is old; printed)");
  double ramp_s = 0.0;
  app.add_option("--ramp-s", ramp_s,
                 "clients: wait this long after the daemon is up before they start (the "
                 "resumed night's first minutes)");
  std::string save_capture;
  app.add_option("--save-capture", save_capture,
                 "copy the daemon's capture here at the end (to look into timeouts, missed slots)");
  CLI11_PARSE(app, argc, argv);
  if (max_clients <= 0) max_clients = std::min(1024, std::max(1, clients + watchers + 4));
  if (sample_s <= 0) sample_s = endurance_s > 0 ? 60.0 : 0.5;

  TempDir tmp;
  DaemonRig rig(tmp.path);
  rig.daemon_extra = "max_clients = " + std::to_string(max_clients) + "\n";
  std::string estimator;
  if (!windows_s.empty()) {
    estimator = "[estimator]\nwindows_s = [";
    for (std::size_t i = 0; i < windows_s.size(); ++i) {
      estimator += (i ? ", " : "") + std::to_string(windows_s[i]);
    }
    estimator += "]\n";
  }
  rig.write_config(1.0 / rate_hz, 5.0, 10.0, estimator);
  std::uint64_t resumed_samples = 0;
  if (resume_hours > 0) {
    // As nightskyd leaves a session: DIR/<name>/capture, DIR/current -> <name>.
    const auto now = std::chrono::duration_cast<std::chrono::nanoseconds>(
                         std::chrono::system_clock::now().time_since_epoch())
                         .count();
    nightsky::sim::GeneratorConfig g;
    g.duration_s = resume_hours * 3600.0;
    g.rate_hz = rate_hz;
    g.start = nightsky::UtcNs{now - static_cast<std::int64_t>(g.duration_s * 1e9)};
    g.faults.outlier = 0.001;
    g.faults.crc = 0.001;
    g.faults.timeout = 0.001;
    g.faults.junk = 0.005;
    g.sky.seed = 99;
    std::string cached;
    if (!resume_cache.empty()) {
      char key[64];
      std::snprintf(key, sizeof key, "/resume-%gh-%ghz.cap", resume_hours, rate_hz);
      cached = resume_cache + key;
    }
    std::error_code ec;
    if (cached.empty() || !std::filesystem::exists(cached, ec)) {
      const auto t_gen = Clock::now();
      const std::string out = cached.empty() ? rig.state + "/night.cap" : cached;
      std::filesystem::create_directories(std::filesystem::path(out).parent_path());
      nightsky::sim::generate_capture(g, out);
      std::printf("generated the night in %.1f s\n",
                  std::chrono::duration<double>(Clock::now() - t_gen).count());
      if (cached.empty()) cached = out;
    }
    // Its first record's time names the session, as nightskyd names one.
    nightsky::CaptureRecord first;
    auto reader = nightsky::CaptureReader::open(cached);
    if (!reader || !reader.value().next(first)) {
      std::cerr << "cannot read " << cached << "\n";
      return 1;
    }
    const std::string name = nightsky::session_name(nightsky::UtcNs{first.t_ns});
    std::filesystem::create_directories(rig.state + "/" + name);
    std::filesystem::copy_file(cached, rig.state + "/" + name + "/capture");
    std::filesystem::create_directory_symlink(name, rig.state + "/current");
    if (cached == rig.state + "/night.cap") std::filesystem::remove(cached);
    // Every COMBINATION request of the resumed night is one outcome in the final stats.json.
    resumed_samples = static_cast<std::uint64_t>(resume_hours * 3600.0 * rate_hz + 0.5);
    const double end_age_min = static_cast<double>(now - first.t_ns) / 6e10 - resume_hours * 60.0;
    std::printf("resumed night: %.1f h at %.1f Hz (%llu polls), ending %.1f min before now\n",
                resume_hours, rate_hz, static_cast<unsigned long long>(resumed_samples),
                end_age_min);
  }
  const auto t_start = Clock::now();
  if (!rig.start_sim({"--seed", "1"}) || !rig.start_daemon()) {
    std::cerr << "cannot start simulator/daemon\n" << rig.daemon_log();
    return 1;
  }
  const std::uint64_t resumed = rig.accepted();
  wait_until([&] { return rig.accepted() > resumed + 5; }, 10s);
  if (resume_hours > 0) {
    std::printf("daemon up with %llu samples accepted after %.1f s (start-up, resume replay)\n",
                static_cast<unsigned long long>(resumed),
                std::chrono::duration<double>(Clock::now() - t_start).count());
  }
  if (ramp_s > 0) std::this_thread::sleep_for(std::chrono::duration<double>(ramp_s));
  const pid_t pid = rig.daemon.pid();
  auto request_json = [&](const char* what) {
    return rig.request(what).value_or(nlohmann::json::object());
  };
  const auto s0 = request_json("status");
  const auto st0 = request_json("stats");
  std::this_thread::sleep_for(200ms);  // the daemon closes those two connections
  const long rss0 = vm_rss_kib(pid);
  const std::size_t fd0 = fd_count(pid);
  const double cpu0 = cpu_seconds(pid);
  const auto t0 = Clock::now();

  // Sampler: RSS and descriptors every sample_s (and, in endurance mode, the status counters).
  std::vector<ProcSample> samples;
  std::mutex mu;
  std::condition_variable cv;
  bool stop_sampler = false;
  std::thread sampler([&] {
    std::unique_lock lk(mu);
    for (int k = 1;; ++k) {
      const auto due = t0 + std::chrono::duration_cast<Clock::duration>(
                                std::chrono::duration<double>(sample_s * k));
      if (cv.wait_until(lk, due, [&] { return stop_sampler; })) return;
      ProcSample p;
      p.t_s = std::chrono::duration<double>(Clock::now() - t0).count();
      p.rss_kib = vm_rss_kib(pid);
      p.fds = fd_count(pid);  // before the status request below adds a connection
      if (endurance_s > 0) p.status = request_json("status");
      samples.push_back(std::move(p));
      if (endurance_s > 0) {
        const auto& s = samples.back().status;
        std::printf(
            "  t %6.0f s  VmRSS %ld KiB  fds %zu  polls %llu  replies %llu  timeouts %llu  "
            "slots_missed %llu\n",
            samples.back().t_s, samples.back().rss_kib, samples.back().fds,
            ull(get(s, "acquisition", "polls_sent") - get(s0, "acquisition", "polls_sent")),
            ull(get(s, "link", "replies") - get(s0, "link", "replies")),
            ull(get(s, "link", "timeouts") - get(s0, "link", "timeouts")),
            ull(get(s, "acquisition", "slots_missed") - get(s0, "acquisition", "slots_missed")));
        std::fflush(stdout);
      }
    }
  });

  std::vector<double> lat;
  std::uint64_t failures = 0, watch_lines = 0, refused = 0;
  double clients_s = 0;  ///< wall time from the first connect to the last client done
  if (endurance_s > 0) {
    std::this_thread::sleep_for(std::chrono::duration<double>(endurance_s));
  } else {
    std::atomic<bool> done{false};
    std::atomic<std::uint64_t> wl{0};
    std::vector<std::thread> ws;
    for (int w = 0; w < watchers; ++w) {
      ws.emplace_back([&] {
        const int fd = connect_control(rig.socket);
        if (fd < 0) return;
        const std::string req = "watch\n";
        (void)::send(fd, req.data(), req.size(), MSG_NOSIGNAL);
        char buf[4096];
        while (!done) {
          pollfd p{fd, POLLIN, 0};
          if (::poll(&p, 1, 100) <= 0) continue;
          const ssize_t n = ::read(fd, buf, sizeof buf);
          if (n <= 0) break;
          wl += static_cast<std::uint64_t>(std::count(buf, buf + n, '\n'));
        }
        ::close(fd);
      });
    }
    std::this_thread::sleep_for(300ms);  // watchers subscribed before the clients come
    std::vector<std::vector<double>> per(static_cast<std::size_t>(clients));
    std::atomic<std::uint64_t> fails{0}, refusals{0};
    std::vector<std::thread> cs;
    const auto tc = Clock::now();
    for (int c = 0; c < clients; ++c) {
      cs.emplace_back([&, c] {
        const int fd = connect_control(rig.socket);
        if (fd < 0) {
          fails += static_cast<std::uint64_t>(requests);
          ++refusals;
          return;
        }
        std::string buf;
        for (int i = 0; i < requests; ++i) {
          const double d = timed_request(fd, request, buf);
          if (d < 0) {
            fails += static_cast<std::uint64_t>(requests - i);  // this one and the rest
            if (i == 0) ++refusals;
            break;
          }
          per[static_cast<std::size_t>(c)].push_back(d);
        }
        ::close(fd);
      });
    }
    for (auto& t : cs) t.join();
    clients_s = std::chrono::duration<double>(Clock::now() - tc).count();
    std::this_thread::sleep_for(2s);  // let watchers see a couple more lines
    done = true;
    for (auto& t : ws) t.join();
    for (auto& v : per) lat.insert(lat.end(), v.begin(), v.end());
    failures = fails;
    refused = refusals;
    watch_lines = wl;
  }
  const double elapsed = std::chrono::duration<double>(Clock::now() - t0).count();
  {
    std::lock_guard lk(mu);
    stop_sampler = true;
  }
  cv.notify_all();
  sampler.join();
  const auto s1 = request_json("status");
  const auto st1 = request_json("stats");
  std::this_thread::sleep_for(200ms);  // the daemon closes the clients' connections
  const long rss1 = vm_rss_kib(pid);
  const std::size_t fd1 = fd_count(pid);
  const double cpu1 = cpu_seconds(pid);

  const auto polls = get(s1, "acquisition", "polls_sent") - get(s0, "acquisition", "polls_sent");
  const auto missed =
      get(s1, "acquisition", "slots_missed") - get(s0, "acquisition", "slots_missed");
  const auto replies = get(s1, "link", "replies") - get(s0, "link", "replies");
  const auto timeouts = get(s1, "link", "timeouts") - get(s0, "link", "timeouts");
  const auto resolved = outcomes(st1) - outcomes(st0);
  std::printf("mode: %s\n", endurance_s > 0 ? "endurance" : "load");
  std::printf("elapsed_s: %.1f  rate_hz: %.1f  max_clients: %d  windows_s: %s\n", elapsed, rate_hz,
              max_clients,
              estimator.empty() ? "default"
                                : estimator
                                      .substr(estimator.find('[', 2),
                                              estimator.rfind(']') - estimator.find('[', 2) + 1)
                                      .c_str());
  std::printf("polls_sent: %llu  replies: %llu  timeouts: %llu  slots_missed: %llu\n", ull(polls),
              ull(replies), ull(timeouts), ull(missed));
  std::printf(
      "samples resolved (accepted + rejected) in the window: %llu (polls - resolved: %lld; "
      "+-1 is a poll in flight at either end)\n",
      ull(resolved), static_cast<long long>(polls) - static_cast<long long>(resolved));
  if (endurance_s <= 0) {
    std::printf("requests: %zu ok, %llu failed (%llu clients refused); watch lines: %llu\n",
                lat.size(), ull(failures), ull(refused), ull(watch_lines));
    std::printf("latency_ms: p50 %.3f  p99 %.3f  max %.3f\n", percentile(lat, 0.5) * 1e3,
                percentile(lat, 0.99) * 1e3, percentile(lat, 1.0) * 1e3);
    std::printf("clients' wall time %.2f s (%.0f requests/s)\n", clients_s,
                clients_s > 0 ? static_cast<double>(lat.size()) / clients_s : 0.0);
  }
  // Each client waits for its reply before the next request, so with C clients a request
  // queues behind up to C - 1 others: latency ~ C x the daemon's time per request.
  std::printf("daemon CPU: %.2f s over the run (%.1f us per request)\n", cpu1 - cpu0,
              lat.empty() ? 0.0 : (cpu1 - cpu0) * 1e6 / static_cast<double>(lat.size()));
  long rss_min = rss0, rss_max = rss0;
  std::size_t fd_min = fd0, fd_max = fd0;
  for (const auto& p : samples) {
    rss_min = std::min(rss_min, p.rss_kib);
    rss_max = std::max(rss_max, p.rss_kib);
    fd_min = std::min(fd_min, p.fds);
    fd_max = std::max(fd_max, p.fds);
  }
  std::printf("VmRSS_kib: start %ld end %ld (min %ld max %ld over %zu samples every %.1f s)\n",
              rss0, rss1, rss_min, rss_max, samples.size(), sample_s);
  std::printf("open_fds: start %zu end %zu (min %zu max %zu)\n", fd0, fd1, fd_min, fd_max);

  rig.daemon.signal(SIGTERM);
  const auto rc = rig.daemon.wait_exit(10s);
  // Over the daemon's whole run, from the stats.json it writes when it stops (nothing in flight
  // then): every poll must have ended as exactly one accepted or rejected sample.
  const auto fin =
      nlohmann::json::parse(read_file(rig.state + "/current/stats.json"), nullptr, false);
  if (!fin.is_discarded()) {
    const auto all_polls = get(fin, "daemon", "polls_sent");
    const auto all_out = outcomes(fin) - resumed_samples;
    std::printf(
        "whole run (final stats.json): polls %llu, accepted + rejected %llu, samples lost "
        "%lld, slots_missed %llu\n",
        ull(all_polls), ull(all_out),
        static_cast<long long>(all_polls) - static_cast<long long>(all_out),
        ull(get(fin, "daemon", "slots_missed")));
  }
  std::printf("daemon exit: %s\n", rc ? std::to_string(*rc).c_str() : "not clean");
  if (!save_capture.empty()) {
    std::error_code ec;
    std::filesystem::copy_file(rig.state + "/current/capture", save_capture,
                               std::filesystem::copy_options::overwrite_existing, ec);
    if (ec) std::fprintf(stderr, "cannot save the capture: %s\n", ec.message().c_str());
  }
  return 0;
}
