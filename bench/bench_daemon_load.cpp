// nightskyd under load (issue 4, item 7): N clients x M requests on the control socket plus W
// watch streams while the daemon acquires from the pty simulator; or an endurance run (RSS and
// open descriptors at start and end). Prints figures for docs/performance.md. Not a test.
#include <sys/socket.h>
#include <sys/un.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <iostream>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>

#include "support/daemon_harness.hpp"

using namespace nightsky::test;

namespace {

int connect_to(const std::string& path) {
  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  sockaddr_un a{};
  a.sun_family = AF_UNIX;
  std::snprintf(a.sun_path, sizeof a.sun_path, "%s", path.c_str());
  if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
    ::close(fd);
    return -1;
  }
  return fd;
}

/// One request, one reply line on an open connection; seconds, or < 0 on failure.
double timed_request(int fd, const std::string& line, std::string& buf) {
  const auto t0 = Clock::now();
  const std::string req = line + "\n";
  if (::send(fd, req.data(), req.size(), MSG_NOSIGNAL) < 0) return -1;
  for (;;) {
    const auto nl = buf.find('\n');
    if (nl != std::string::npos) {
      buf.erase(0, nl + 1);
      return std::chrono::duration<double>(Clock::now() - t0).count();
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

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"nightskyd load / endurance benchmark"};
  int clients = 50, requests = 200, watchers = 5;
  double rate_hz = 10.0, endurance_s = 0.0;
  std::string request = "status";
  app.add_option("--clients", clients);
  app.add_option("--requests", requests, "per client");
  app.add_option("--watchers", watchers);
  app.add_option("--rate-hz", rate_hz, "acquisition rate");
  app.add_option("--request", request, "request line each client sends (status, stats)");
  app.add_option("--endurance-s", endurance_s, "endurance mode: run this long, no clients");
  CLI11_PARSE(app, argc, argv);

  TempDir tmp;
  DaemonRig rig(tmp.path);
  rig.write_config(1.0 / rate_hz, 5.0, 10.0);
  if (!rig.start_sim({"--seed", "1"}) || !rig.start_daemon()) {
    std::cerr << "cannot start simulator/daemon\n" << rig.daemon_log();
    return 1;
  }
  wait_until([&] { return rig.accepted() > 5; }, 10s);
  const pid_t pid = rig.daemon.pid();
  auto status = [&] { return rig.request("status").value_or(nlohmann::json::object()); };
  const auto s0 = status();
  const long rss0 = vm_rss_kib(pid);
  const std::size_t fd0 = fd_count(pid);
  const auto t0 = Clock::now();

  std::vector<double> lat;
  std::uint64_t failures = 0, watch_lines = 0;
  if (endurance_s > 0) {
    std::this_thread::sleep_for(std::chrono::duration<double>(endurance_s));
  } else {
    std::atomic<bool> done{false};
    std::atomic<std::uint64_t> wl{0};
    std::vector<std::thread> ws;
    for (int w = 0; w < watchers; ++w) {
      ws.emplace_back([&] {
        const int fd = connect_to(rig.socket);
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
    std::vector<std::vector<double>> per(static_cast<std::size_t>(clients));
    std::atomic<std::uint64_t> fails{0};
    std::vector<std::thread> cs;
    for (int c = 0; c < clients; ++c) {
      cs.emplace_back([&, c] {
        const int fd = connect_to(rig.socket);
        if (fd < 0) {
          fails += static_cast<std::uint64_t>(requests);
          return;
        }
        std::string buf;
        for (int i = 0; i < requests; ++i) {
          const double d = timed_request(fd, request, buf);
          if (d < 0) {
            ++fails;
            break;
          }
          per[static_cast<std::size_t>(c)].push_back(d);
        }
        ::close(fd);
      });
    }
    for (auto& t : cs) t.join();
    std::this_thread::sleep_for(2s);  // let watchers see a couple more lines
    done = true;
    for (auto& t : ws) t.join();
    for (auto& v : per) lat.insert(lat.end(), v.begin(), v.end());
    failures = fails;
    watch_lines = wl;
  }
  const double elapsed = std::chrono::duration<double>(Clock::now() - t0).count();
  const auto s1 = status();
  const long rss1 = vm_rss_kib(pid);
  const std::size_t fd1 = fd_count(pid);
  auto get = [](const nlohmann::json& j, const char* a, const char* b) -> std::uint64_t {
    return j.contains(a) && j[a].contains(b) ? j[a][b].get<std::uint64_t>() : 0;
  };
  const auto polls = get(s1, "acquisition", "polls_sent") - get(s0, "acquisition", "polls_sent");
  const auto missed =
      get(s1, "acquisition", "slots_missed") - get(s0, "acquisition", "slots_missed");
  const auto replies = get(s1, "link", "replies") - get(s0, "link", "replies");
  const auto timeouts = get(s1, "link", "timeouts") - get(s0, "link", "timeouts");
  std::printf("mode: %s\n", endurance_s > 0 ? "endurance" : "load");
  std::printf("elapsed_s: %.1f  rate_hz: %.1f\n", elapsed, rate_hz);
  std::printf("polls_sent: %llu  replies: %llu  timeouts: %llu  slots_missed: %llu\n",
              static_cast<unsigned long long>(polls), static_cast<unsigned long long>(replies),
              static_cast<unsigned long long>(timeouts), static_cast<unsigned long long>(missed));
  if (endurance_s <= 0) {
    std::printf("requests: %zu ok, %llu failed; watch lines: %llu\n", lat.size(),
                static_cast<unsigned long long>(failures),
                static_cast<unsigned long long>(watch_lines));
    std::printf("latency_ms: p50 %.3f  p99 %.3f  max %.3f\n", percentile(lat, 0.5) * 1e3,
                percentile(lat, 0.99) * 1e3, percentile(lat, 1.0) * 1e3);
  }
  std::printf("VmRSS_kib: start %ld end %ld   open_fds: start %zu end %zu\n", rss0, rss1, fd0, fd1);
  rig.daemon.signal(SIGTERM);
  rig.daemon.wait_exit(10s);
  return 0;
}
