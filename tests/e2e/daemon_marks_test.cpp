// nightskyd under a flood of marks: 20,000 `mark` requests on one connection keep the daemon's
// marks bounded (count and text), the stats reply small enough for the client queue, and the
// bound holds again when the marks come back from the capture on resume.
#include <gtest/gtest.h>

#include "support/daemon_harness.hpp"

namespace nightsky::test {
namespace {

/// Sends marks `first` .. `first + n - 1` ("<number> <text>") on one connection, reading the
/// replies as they come (the daemon stops reading a client whose replies are queued); returns the
/// number of "ok" replies.
std::size_t send_marks(const std::string& socket_path, std::size_t first, std::size_t n,
                       const std::string& text) {
  const int fd = connect_control(socket_path);
  if (fd < 0) return 0;
  std::string out;
  for (std::size_t i = 0; i < n; ++i)
    out +=
        nlohmann::json{{"cmd", "mark"}, {"text", std::to_string(first + i) + " " + text}}.dump() +
        "\n";
  std::size_t sent = 0, ok = 0, replies = 0;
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
        if (!j.is_discarded() && j.value("class", "") == "ok") ++ok;
      }
    }
  }
  ::close(fd);
  return ok;
}

TEST(DaemonMarks, TwentyThousandMarksKeepTheStatsReplyBoundedAlsoAfterResume) {
  TempDir tmp;
  DaemonRig rig(tmp.path);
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
  // Marks kept are bounded, so 18,000 more do not grow the daemon: kept unbounded, 40,000 once
  // took 43 MiB, so 18,000 in the loop's pipeline and the replica would be ~35 MiB. What the
  // allocator keeps of the freed queue (glibc does not give it back at once) stays well under 8.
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

}  // namespace
}  // namespace nightsky::test
