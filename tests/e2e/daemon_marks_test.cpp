// nightskyd under a flood of marks: 20,000 `mark` requests on one connection keep the daemon's
// marks bounded (count and text), the stats reply small enough for the client queue, and the
// bound holds again when the marks come back from the capture on resume.
#include <gtest/gtest.h>

#include <thread>
#include <vector>

#include "support/daemon_harness.hpp"

namespace nightsky::test {
namespace {

/// Replies of one connection's marks: ok and refused (error) counts.
struct MarkReplies {
  std::size_t ok = 0, refused = 0;
  std::string last_error;
};

/// Sends marks `first` .. `first + n - 1` ("<number> <text>") on one connection, reading the
/// replies as they come (the daemon stops reading a client whose replies are queued); returns the
/// number of "ok" replies.
MarkReplies send_marks_counted(const std::string& socket_path, std::size_t first, std::size_t n,
                               const std::string& text) {
  MarkReplies out_r;
  const int fd = connect_control(socket_path);
  if (fd < 0) return out_r;
  std::string out;
  for (std::size_t i = 0; i < n; ++i)
    out +=
        nlohmann::json{{"cmd", "mark"}, {"text", std::to_string(first + i) + " " + text}}.dump() +
        "\n";
  std::size_t sent = 0, replies = 0;
  std::string in;
  const auto end = Clock::now() + 120s;  // a failure timeout, not the measured condition
  while (replies < n && Clock::now() < end) {
    pollfd p{fd, static_cast<short>(POLLIN | (sent < out.size() ? POLLOUT : 0)), 0};
    if (::poll(&p, 1, 1000) <= 0) continue;
    if ((p.revents & POLLOUT) != 0) {
      const ssize_t w =
          ::send(fd, out.data() + sent, std::min<std::size_t>(out.size() - sent, 65536),
                 MSG_NOSIGNAL | MSG_DONTWAIT);
      if (w > 0) sent += static_cast<std::size_t>(w);
    }
    if ((p.revents & (POLLIN | POLLHUP)) != 0) {
      char tmp[65536];
      const ssize_t r = ::recv(fd, tmp, sizeof tmp, MSG_DONTWAIT);
      if (r == 0) break;
      if (r > 0) in.append(tmp, static_cast<std::size_t>(r));
      for (std::size_t nl = in.find('\n'); nl != std::string::npos; nl = in.find('\n')) {
        const auto j = nlohmann::json::parse(in.substr(0, nl), nullptr, false);
        in.erase(0, nl + 1);
        ++replies;
        if (!j.is_discarded() && j.value("class", "") == "ok") {
          ++out_r.ok;
        } else if (!j.is_discarded() && j.value("class", "") == "error") {
          ++out_r.refused;
          out_r.last_error = j.value("error", "");
        }
      }
    }
  }
  ::close(fd);
  return out_r;
}

std::size_t send_marks(const std::string& socket_path, std::size_t first, std::size_t n,
                       const std::string& text) {
  return send_marks_counted(socket_path, first, n, text).ok;
}

TEST(DaemonMarks, TwentyThousandMarksKeepTheStatsReplyBoundedAlsoAfterResume) {
  TempDir tmp;
  DaemonRig rig(tmp.path);
  // The mark limits raised far above the defaults (the next tests hold those): what is shown
  // here is the bound on the marks kept, whatever the limits let through.
  rig.daemon_extra =
      "mark_burst = 1e6\nmark_rate_hz = 1e6\nmark_total_burst = 1e6\nmark_total_rate_hz = 1e6\n"
      "max_marks_per_session = 100000\n";
  rig.write_config(0.1, 1.0, 60.0);
  ASSERT_TRUE(rig.start_sim({"--seed", "5"}));
  ASSERT_TRUE(rig.start_daemon());
  const std::string text(300, 'x');  // over the 200-byte limit: every text is cut

  ASSERT_EQ(send_marks(rig.socket, 0, 2000, text), 2000u) << rig.daemon_log().substr(0, 2000);
  const long rss_2k = vm_rss_kib(rig.daemon.pid());
  ASSERT_EQ(send_marks(rig.socket, 2000, 18000, text), 18000u);

  const auto reply = control_request(rig.socket, "stats", 60s);
  ASSERT_TRUE(reply) << "no stats reply after 20,000 marks";
  // After the reply: its document is built by the stats thread from a replica fed every record
  // (stats_builder.hpp), so the marks are in both pipelines, and records not yet applied wait in
  // its queue; the reply means the replica has caught up with them.
  const long rss_20k = vm_rss_kib(rig.daemon.pid());
  const auto& marks = (*reply)["marks"];
  ASSERT_EQ(marks.size(), 1000u);
  EXPECT_EQ((*reply)["marks_total"], 20000);
  EXPECT_EQ((*reply)["marks_dropped"], 19000);
  EXPECT_EQ(marks.back()["text"].get<std::string>().size(), 200u);
  EXPECT_EQ(marks.back()["text"].get<std::string>().rfind("19999 xxx", 0), 0u);
  EXPECT_EQ(marks.front()["text"].get<std::string>().rfind("19000 xxx", 0), 0u);
  const std::size_t bytes = reply->dump().size();
  // 1000 marks of ~260 bytes each and the rest of the document: far under the 1 MiB queue.
  EXPECT_LT(bytes, 400u * 1024u) << bytes;
  EXPECT_GT(rss_2k, 0);
  // Marks kept are bounded, so 18,000 more do not grow the daemon (what unbounded marks cost:
  // docs/performance.md, far above this bound). What the allocator keeps of the freed queue
  // (glibc does not give it back at once) stays well under 8 MiB.
  if (kRssIsMeaningful) {
    EXPECT_LT(rss_20k - rss_2k, 8 * 1024) << "VmRSS " << rss_2k << " -> " << rss_20k << " KiB";
  }
  const auto st = rig.request("status");
  ASSERT_TRUE(st);
  EXPECT_EQ((*st)["socket"]["dropped_slow"], 0);

  // Restart on the same state directory: the session resumes, its capture is replayed, and the
  // marks are bounded the same way.
  rig.daemon.signal(SIGTERM);
  ASSERT_EQ(rig.daemon.wait_exit(60s), 0) << rig.daemon_log().substr(0, 2000);
  rig.daemon.reset();
  ASSERT_TRUE(rig.start_daemon());
  const auto again = control_request(rig.socket, "stats", 60s);
  ASSERT_TRUE(again);
  EXPECT_EQ((*again)["marks"].size(), 1000u);
  EXPECT_EQ((*again)["marks_total"], 20000);
  EXPECT_EQ((*again)["marks"].back()["text"], marks.back()["text"]);
  // The reply to a mark says what was kept.
  const auto one = control_request(
      rig.socket, nlohmann::json{{"cmd", "mark"}, {"text", "late " + text}}.dump(), 60s);
  ASSERT_TRUE(one);
  EXPECT_EQ((*one)["class"], "ok") << one->dump();
  EXPECT_EQ((*one)["truncated"], true);
  EXPECT_EQ((*one)["text"].get<std::string>().size(), 200u);
  EXPECT_EQ((*one)["marks_total"], 20001);
  rig.daemon.signal(SIGTERM);
  EXPECT_EQ(rig.daemon.wait_exit(60s), 0);
}

std::uint64_t file_size_or_0(const std::string& path) {
  std::error_code ec;
  const auto n = std::filesystem::file_size(path, ec);
  return ec ? 0 : n;
}

// Issue 21: with the default limits a flood of marks from four connections costs neither samples
// nor disk: the excess is refused with an error reply and counted, the capture grows by the
// marks let through only (burst + rate x time), and no poll slot is missed.
TEST(DaemonMarks, AFloodIsRateLimitedRefusedAndCountedWithNoMissedSlot) {
  TempDir tmp;
  DaemonRig rig(tmp.path);
  rig.write_config(0.2, 1.0, 60.0);
  ASSERT_TRUE(rig.start_sim({"--seed", "6"}));
  ASSERT_TRUE(rig.start_daemon());
  ASSERT_TRUE(wait_until([&] { return rig.accepted() >= 5; }, 120s)) << rig.daemon_log();
  const std::string capture = current_target(rig.state) + "/capture";
  const auto before = rig.request("status");
  ASSERT_TRUE(before);
  const std::uint64_t bytes_before = (*before)["capture"]["bytes_written"].get<std::uint64_t>();
  const auto t0 = Clock::now();
  std::vector<MarkReplies> got(4);
  {
    std::vector<std::thread> th;
    for (std::size_t k = 0; k < 4; ++k)
      th.emplace_back([&, k] { got[k] = send_marks_counted(rig.socket, k * 5000, 5000, "flood"); });
    for (auto& t : th) t.join();
  }
  const double elapsed_s = std::chrono::duration<double>(Clock::now() - t0).count();
  std::size_t ok = 0, refused = 0;
  for (const auto& g : got) {
    ok += g.ok;
    refused += g.refused;
    EXPECT_EQ(g.ok + g.refused, 5000u);
    EXPECT_LE(g.ok, 10u + static_cast<std::size_t>(elapsed_s * 1.0) + 1);  // per connection
  }
  EXPECT_EQ(ok + refused, 20000u);
  EXPECT_GE(ok, 30u);  // the overall burst, at least
  EXPECT_LE(ok, 30u + static_cast<std::size_t>(elapsed_s * 5.0) + 1);  // overall
  EXPECT_NE(got[0].last_error.find("mark refused"), std::string::npos) << got[0].last_error;

  const auto after = rig.request("status");
  ASSERT_TRUE(after);
  EXPECT_EQ((*after)["socket"]["marks_refused_rate"], refused);
  EXPECT_EQ((*after)["acquisition"]["slots_missed"], 0);
  // The capture grew by the marks let through (each under 300 bytes) and the night's own records
  // meanwhile, not by 20,000 marks (4.8 MB).
  const std::uint64_t grown =
      (*after)["capture"]["bytes_written"].get<std::uint64_t>() - bytes_before;
  const std::uint64_t polls = (*after)["acquisition"]["polls_sent"].get<std::uint64_t>() -
                              (*before)["acquisition"]["polls_sent"].get<std::uint64_t>();
  EXPECT_LT(grown, ok * 300u + (polls + 20u) * 600u) << grown;
  EXPECT_GT(file_size_or_0(capture), 0u);
  rig.daemon.signal(SIGTERM);
  EXPECT_EQ(rig.daemon.wait_exit(60s), 0);
}

TEST(DaemonMarks, ASessionHoldsAtMostItsMarkBudgetAlsoAfterResume) {
  TempDir tmp;
  DaemonRig rig(tmp.path);
  rig.daemon_extra =
      "mark_burst = 1e6\nmark_rate_hz = 1e6\nmark_total_burst = 1e6\nmark_total_rate_hz = 1e6\n"
      "max_marks_per_session = 50\n";
  rig.write_config(0.2, 1.0, 60.0);
  ASSERT_TRUE(rig.start_sim({"--seed", "7"}));
  ASSERT_TRUE(rig.start_daemon());
  const auto r = send_marks_counted(rig.socket, 0, 80, "budget");
  EXPECT_EQ(r.ok, 50u);
  EXPECT_EQ(r.refused, 30u);
  EXPECT_NE(r.last_error.find("daemon.max_marks_per_session"), std::string::npos) << r.last_error;
  auto st = rig.request("status");
  ASSERT_TRUE(st);
  EXPECT_EQ((*st)["socket"]["marks_refused_budget"], 30);
  rig.daemon.signal(SIGTERM);
  ASSERT_EQ(rig.daemon.wait_exit(60s), 0);
  rig.daemon.reset();
  ASSERT_TRUE(rig.start_daemon());  // resumed: the 50 marks come back from the capture
  const auto again = send_marks_counted(rig.socket, 100, 5, "budget");
  EXPECT_EQ(again.ok, 0u);
  EXPECT_EQ(again.refused, 5u);
  rig.daemon.signal(SIGTERM);
  EXPECT_EQ(rig.daemon.wait_exit(60s), 0);
}

}  // namespace
}  // namespace nightsky::test
