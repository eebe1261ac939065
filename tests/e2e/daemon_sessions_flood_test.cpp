// Issue 21: `sessions` cannot cost samples. 1000 finished sessions (small session directories with
// a stats.json each, written cheaply by the test) and 16 clients asking `sessions` as fast as the
// replies come: the daemon answers from its sessions index (daemon/sessions_index.hpp, read off
// the event loop), so no poll slot is missed, each stats.json is read about once, not once per
// request, and every reply lists all 1001 sessions with the figures of their stats.json.
#include <gtest/gtest.h>

#include <atomic>
#include <thread>
#include <vector>

#include "support/daemon_harness.hpp"
#include "support/stats_document.hpp"

namespace nightsky::test {
namespace {

/// `n` replies to `sessions` on one connection, one request at a time; the number received with
/// all `want_rows` rows.
std::size_t ask_sessions(const std::string& socket_path, std::size_t n, std::size_t want_rows) {
  const int fd = connect_control(socket_path);
  if (fd < 0) return 0;
  std::size_t good = 0;
  std::string in;
  const auto end = Clock::now() + 300s;  // a failure bound, not the measured condition
  for (std::size_t i = 0; i < n && Clock::now() < end; ++i) {
    const std::string req = "sessions\n";
    if (::send(fd, req.data(), req.size(), MSG_NOSIGNAL) != static_cast<ssize_t>(req.size())) break;
    std::size_t nl;
    while ((nl = in.find('\n')) == std::string::npos && Clock::now() < end) {
      pollfd p{fd, POLLIN, 0};
      if (::poll(&p, 1, 1000) <= 0) continue;
      char tmp[65536];
      const ssize_t r = ::read(fd, tmp, sizeof tmp);
      if (r <= 0) break;
      in.append(tmp, static_cast<std::size_t>(r));
    }
    if (nl == std::string::npos) break;
    const auto j = nlohmann::json::parse(in.substr(0, nl), nullptr, false);
    in.erase(0, nl + 1);
    if (!j.is_discarded() && j.value("class", "") == "sessions" &&
        j["sessions"].size() == want_rows)
      ++good;
  }
  ::close(fd);
  return good;
}

TEST(DaemonSessionsFlood, SixteenClientsOverAThousandSessionsDoNotHoldTheLoop) {
  TempDir tmp;
  DaemonRig rig(tmp.path);
  rig.write_config(0.25, 1.0, 2.0);
  // 1000 finished nights: a directory and a small stats.json each (no capture: nothing to
  // archive at start-up).
  std::filesystem::create_directories(rig.state);
  constexpr int kSessions = 1000;
  // A whole stats document (the catalog reads it as one), kept small: no windows, Allan
  // deviation or error classes.
  nlohmann::json doc = stats_document(0, {{"crc", 1}}, "2025-01-01T19:00:00.000Z",
                                      "2025-01-02T05:00:00.000Z", 36000.0, "pass");
  doc["windows"] = nlohmann::json::object();
  doc.erase("allan_deviation_arcsec");
  doc["error_classes_arcsec"] = nullptr;
  doc["error_classes_ci95_arcsec"] = nullptr;
  for (int i = 0; i < kSessions; ++i) {
    char id[64];
    std::snprintf(id, sizeof id, "2025-%02d-%02dT%02d-00-00Z", 1 + i / 84, 1 + (i / 3) % 28,
                  (i % 3) * 6);
    const std::string dir = rig.state + "/" + id;
    ASSERT_TRUE(std::filesystem::create_directory(dir)) << dir;
    doc["samples"]["accepted"] = 1000 + i;
    std::ofstream(dir + "/stats.json") << doc.dump();
  }
  ASSERT_TRUE(rig.start_sim({"--seed", "12"}));
  ASSERT_TRUE(rig.start_daemon());
  ASSERT_TRUE(wait_until([&] { return rig.accepted() >= 4; }, 120s)) << rig.daemon_log();
  const auto before = rig.request("status");
  ASSERT_TRUE(before);

  constexpr std::size_t kClients = 16, kEach = 25;
  std::vector<std::size_t> good(kClients, 0);
  {
    std::vector<std::thread> th;
    for (std::size_t k = 0; k < kClients; ++k)
      th.emplace_back([&, k] { good[k] = ask_sessions(rig.socket, kEach, kSessions + 1); });
    for (auto& t : th) t.join();
  }
  for (std::size_t k = 0; k < kClients; ++k) EXPECT_EQ(good[k], kEach) << "client " << k;

  const auto after = rig.request("status");
  ASSERT_TRUE(after);
  const auto polls = (*after)["acquisition"]["polls_sent"].get<std::uint64_t>() -
                     (*before)["acquisition"]["polls_sent"].get<std::uint64_t>();
  EXPECT_GT(polls, 0u);
#if !defined(__SANITIZE_ADDRESS__)
  // A timing figure: the sanitized daemon runs several times slower, so there the flood is run
  // for its memory checks only. The sessions replies are built off the loop: built on it, the
  // 400 replies of 1,001 rows would hold it for seconds and miss tens of slots. A loaded machine
  // (both cores busy with other work) may delay the loop past one slot's edge by itself, which
  // the margin of one in fifty allows.
  const auto missed = (*after)["acquisition"]["slots_missed"].get<std::uint64_t>() -
                      (*before)["acquisition"]["slots_missed"].get<std::uint64_t>();
  EXPECT_LE(missed, 1 + polls / 50) << (*after)["acquisition"].dump();
#endif
  // Each finished session's stats.json read about once (a rescan rereads only changed files),
  // not 400 times (16 clients x 25 requests).
  EXPECT_LT((*after)["socket"]["sessions_index"]["stats_reads"].get<std::uint64_t>(),
            2u * kSessions);

  // A row carries its stats.json's figures; the current session is the last, from the live
  // document.
  const auto one = rig.request("sessions");
  ASSERT_TRUE(one);
  const auto& rows = (*one)["sessions"];
  ASSERT_EQ(rows.size(), static_cast<std::size_t>(kSessions + 1));
  EXPECT_EQ(rows[0]["accepted"], 1000);
  EXPECT_EQ(rows[0]["rejected"], 1);
  EXPECT_EQ(rows[0]["verdict"], "pass");
  EXPECT_EQ(rows[kSessions]["current"], true);
  EXPECT_GE(rows[kSessions]["accepted"].get<std::uint64_t>(), 4u);
  rig.daemon.signal(SIGTERM);
  EXPECT_EQ(rig.daemon.wait_exit(60s), 0);
}

}  // namespace
}  // namespace nightsky::test
