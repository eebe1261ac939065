// nightskyd end to end over the pty simulator: acquisition rate, faults by reason, live figures
// equal to a replay of the capture, bounded memory, systemd notifications.
#include <sys/socket.h>
#include <sys/un.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <vector>

#include "support/daemon_harness.hpp"
#include "support/json_compare.hpp"

namespace nightsky::test {
namespace {

/// The stats document without what only the daemon knows (or only replay counts).
nlohmann::json comparable(nlohmann::json j) {
  j.erase("source");
  j.erase("daemon");
  j.erase("class");
  return j;
}

/// A datagram socket standing in for systemd's notify socket.
struct NotifySocket {
  int fd = -1;
  std::string path;
  explicit NotifySocket(std::string p) : path(std::move(p)) {
    fd = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    std::snprintf(a.sun_path, sizeof a.sun_path, "%s", path.c_str());
    (void)::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a);
  }
  ~NotifySocket() { ::close(fd); }
  std::string drain() {
    std::string all;
    char buf[4096];
    for (;;) {
      const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
      if (n <= 0) break;
      all.append(buf, static_cast<std::size_t>(n));
      all += '\n';
    }
    return all;
  }
};

/// Every tx record of a capture (time tag, hex), and the time of its last record of any kind.
struct CaptureRequests {
  std::vector<std::pair<std::int64_t, std::string>> tx;
  std::int64_t last_ns = 0;
};

CaptureRequests capture_requests(const std::string& path) {
  CaptureRequests out;
  std::istringstream in(read_file(path));
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line[0] == '#') continue;
    const auto sp1 = line.find(' ');
    const auto sp2 = line.find(' ', sp1 + 1);
    if (sp1 == std::string::npos || sp2 == std::string::npos) continue;
    const std::int64_t t = std::stoll(line.substr(0, sp1));
    out.last_ns = std::max(out.last_ns, t);
    if (line.compare(sp1 + 1, sp2 - sp1 - 1, "tx") == 0)
      out.tx.emplace_back(t, line.substr(sp2 + 1));
  }
  return out;
}

TEST(DaemonAcquisition, ThreeHundredPollsAtTenHzWithFaultsMatchReplay) {
  TempDir tmp;
  DaemonRig rig(tmp.path);
  // Not the defaults for anything a figure depends on: a plain replay must still agree.
  rig.write_config(0.1, 1.0, 2.0,
                   "[estimator]\noutlier_gate_arcsec = 250.0\nwindows_s = [20.0, 60.0]\n"
                   "[spec]\ncross_boresight_1sigma_arcsec = 4.5\nboresight_1sigma_arcsec = 50.0\n");
  ASSERT_TRUE(rig.start_sim({"--seed", "7", "--crc", "0.03", "--timeouts", "0.03", "--nacks",
                             "0.03", "--invalid", "0.03", "--outliers", "0.02", "--junk", "0.05",
                             "--max-chunk", "40"}));
  NotifySocket notify(tmp.path + "/notify.sock");
  ASSERT_TRUE(rig.start_daemon({}, {"NOTIFY_SOCKET=" + notify.path, "WATCHDOG_USEC=2000000"}));

  // 300 poll slots served (30 s at 10 Hz on an idle machine), by the daemon's own count: the
  // 300 s bound only ends a test that has already failed.
  long rss_first = 0, rss_max = 0;
  // Drained as the run goes: a datagram socket queues only net.unix.max_dgram_qlen (10) messages,
  // and the daemon drops what does not fit, so the last ones (the stop's) would be lost.
  std::string msgs;
  const auto polls_sent = [&] {
    const auto s = rig.request("status");
    return s ? (*s)["acquisition"]["polls_sent"].get<std::uint64_t>() : 0;
  };
  ASSERT_TRUE(wait_until(
      [&] {
        if (!rig.daemon.running()) return true;
        msgs += notify.drain();
        const std::uint64_t polls = polls_sent();
        const long rss = vm_rss_kib(rig.daemon.pid());
        if (rss_first == 0 && polls >= 50) rss_first = rss;
        rss_max = std::max(rss_max, rss);
        return polls >= 300;
      },
      300s));
  ASSERT_TRUE(rig.daemon.running()) << rig.daemon_log();
  const auto status = rig.request("status");
  ASSERT_TRUE(status);
  msgs += notify.drain();
  rig.daemon.signal(SIGTERM);
  ASSERT_EQ(rig.daemon.wait_exit(60s), 0) << rig.daemon_log();
  msgs += notify.drain();

  const std::string session = rig.state + "/current";
  const auto live = nlohmann::json::parse(read_file(session + "/stats.json"));
  EXPECT_EQ(live["source"], "live");

  const auto& daemon = live["daemon"];
  const auto polls = daemon["polls_sent"].get<std::uint64_t>();
  EXPECT_GE(polls, 300u);
  const auto& rej = live["samples"]["rejected"];
  const auto accepted = live["samples"]["accepted"].get<std::uint64_t>();
  std::uint64_t rejected = 0;
  for (const auto& [k, v] : rej.items()) rejected += v.get<std::uint64_t>();
  EXPECT_EQ(accepted + rejected, polls);  // every request is one outcome
  EXPECT_GT(accepted, polls * 8 / 10);
  for (const char* reason : {"crc", "timeout", "nack", "invalid", "outlier"}) {
    EXPECT_GT(rej[reason].get<std::uint64_t>(), 0u) << reason;
  }
  EXPECT_EQ(rej["clock"].get<std::uint64_t>(), 0u);
  EXPECT_GT(live["link"]["bad_frames"].get<std::uint64_t>(), 0u);  // junk bursts

  // The poll grid, whatever the machine's load (how many slots a busy machine makes the loop
  // miss is for bench/, not asserted here): every slot from the first poll to the stop was
  // either served (a COMBINATION in the capture) or counted missed, none both, none lost.
  const auto cap = capture_requests(session + "/capture");
  ASSERT_FALSE(cap.tx.empty());
  EXPECT_EQ(cap.tx.size(), live["link"]["requests"].get<std::size_t>());
  const std::string poll_hex = cap.tx.back().second;  // the last request is a poll
  std::vector<std::int64_t> poll_t;
  for (const auto& [t, hex] : cap.tx)
    if (hex == poll_hex) poll_t.push_back(t);
  EXPECT_EQ(poll_t.size(), polls);
  EXPECT_LE(cap.tx.size() - poll_t.size(), 2u);  // INIT/PING, once (no reconnect)
  const auto missed = daemon["slots_missed"].get<std::uint64_t>();
  constexpr double kPeriodNs = 0.1e9;
  // Each poll is within half a period of its slot (request_engine.hpp), so the slot of the last
  // one is its distance from the first, rounded (+-1 for the time tags' own jitter).
  const auto slots_to_last_poll =
      std::llround(static_cast<double>(poll_t.back() - poll_t.front()) / kPeriodNs) + 1;
  const auto slots_to_stop =
      static_cast<long long>(static_cast<double>(cap.last_ns - poll_t.front()) / kPeriodNs) + 1;
  const auto accounted = static_cast<long long>(polls + missed);
  EXPECT_GE(accounted, slots_to_last_poll - 1) << polls << " polls, " << missed << " missed";
  EXPECT_LE(accounted, slots_to_stop + 1) << polls << " polls, " << missed << " missed";
  // Between two polls k slots apart, k - 1 were missed: the capture's gaps count at most the
  // daemon's missed slots (those after the last poll, up to the stop, are only the daemon's).
  long long gap_missed = 0;
  for (std::size_t i = 1; i < poll_t.size(); ++i) {
    const auto k = std::llround(static_cast<double>(poll_t[i] - poll_t[i - 1]) / kPeriodNs);
    EXPECT_GE(k, 1) << "two polls in one slot at " << poll_t[i];
    gap_missed += std::max(0LL, k - 1);
  }
  EXPECT_LE(gap_missed, static_cast<long long>(missed) + 1);
  // At the status taken while running: every request written was counted by both the engine
  // and the link, and every poll closed once (a solution, a NACK, a timeout or a CRC
  // rejection), but for the one that may be in flight.
  const auto& sl = (*status)["link"];
  const auto& sa = (*status)["acquisition"];
  EXPECT_EQ(sa["requests_sent"].get<std::uint64_t>(), sl["requests"].get<std::uint64_t>());
  const auto polls_then = sa["polls_sent"].get<std::uint64_t>();
  const auto closed = sl["solutions"].get<std::uint64_t>() + sl["nacks"].get<std::uint64_t>() +
                      sl["timeouts"].get<std::uint64_t>() +
                      sl["crc_rejections"].get<std::uint64_t>();
  EXPECT_LE(closed, polls_then);
  EXPECT_GE(closed + 1, polls_then);

  // A plain replay of the capture (no --config: the configuration recorded in it) gives exactly
  // the live figures, every one of them.
  EXPECT_EQ(live["config"]["source"], "capture");
  EXPECT_EQ(live["windows"].size(), 2u);
  EXPECT_TRUE(live["windows"].contains("last_20s")) << live["windows"].dump();
  EXPECT_EQ(live["verdict"]["spec_1sigma_arcsec"]["x"], 4.5);
  const std::string replay_out =
      run_capture(bin("nightsky-replay") + " --json " + session + "/capture 2>/dev/null");
  const auto replay = nlohmann::json::parse(replay_out, nullptr, false);
  ASSERT_FALSE(replay.is_discarded()) << replay_out;
  EXPECT_EQ(replay["source"], "replay");
  EXPECT_EQ(replay["config"]["source"], "capture");
  EXPECT_EQ(nightsky::test::json_diff(comparable(live), comparable(replay), 1e-9, 1e-9), "");
  // Issue 21: link.resets too (it was 1 live and 2 in replay: the end of the file after the
  // clean stop's `link closed` was counted as a second reset).
  EXPECT_EQ(live["link"]["resets"], 1);
  EXPECT_EQ(replay["link"]["resets"], live["link"]["resets"]);

  // Overriding the recording is allowed, and said: stderr and the config block name the keys.
  const std::string overridden =
      run_capture(bin("nightsky-replay") + " --json --outlier-gate-arcsec 300 " + session +
                  "/capture 2>" + tmp.path + "/override.err");
  const auto o = nlohmann::json::parse(overridden, nullptr, false);
  ASSERT_FALSE(o.is_discarded()) << overridden;
  EXPECT_EQ(o["config"]["source"], "flags");
  EXPECT_EQ(o["config"]["differs_from_capture"],
            nlohmann::json::array({"estimator.outlier_gate_arcsec"}));
  EXPECT_NE(read_file(tmp.path + "/override.err").find("estimator.outlier_gate_arcsec"),
            std::string::npos)
      << read_file(tmp.path + "/override.err");

  // Memory: bounded (no growth beyond a few MiB over the run).
  EXPECT_GT(rss_first, 0);
  if (kRssIsMeaningful) {
    EXPECT_LT(rss_max - rss_first, 8 * 1024)
        << "VmRSS grew from " << rss_first << " to " << rss_max;
  }

  // systemd notifications.
  EXPECT_NE(msgs.find("READY=1"), std::string::npos) << msgs;
  EXPECT_NE(msgs.find("STATUS="), std::string::npos) << msgs;
  EXPECT_NE(msgs.find("samples accepted"), std::string::npos) << msgs;
  EXPECT_NE(msgs.find(", verdict "), std::string::npos) << msgs;
  EXPECT_NE(msgs.find("WATCHDOG=1"), std::string::npos) << msgs;
  // The stop (SIGTERM) closes the port: its last STATUS says so, not that the device was lost.
  EXPECT_EQ(msgs.find("device lost"), std::string::npos) << msgs;
  EXPECT_NE(msgs.find("STOPPING=1"), std::string::npos) << msgs;
  EXPECT_NE(msgs.find(", stopping"), std::string::npos) << msgs;
}

}  // namespace
}  // namespace nightsky::test
