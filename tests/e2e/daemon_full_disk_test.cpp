// nightskyd end to end on a full disk: the state directory is a small tmpfs
// that a filler file fills up. Acquisition and the figures must go on while the capture cannot
// be written (records wait in the writer's backlog), writing must resume once space is back, and
// a replay of the capture must then count exactly the samples the daemon counted: no record is
// lost across the full-disk period. Needs root (mount(2)); skipped otherwise.
#include <sys/mount.h>
#include <sys/stat.h>

#include <gtest/gtest.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <regex>
#include <vector>

#include "support/daemon_harness.hpp"
#include "support/json_compare.hpp"

namespace nightsky::test {
namespace {

/// A tmpfs of `size` mounted at `path` for the test's lifetime (lazily unmounted at the end, so
/// a daemon still holding files there cannot make the unmount fail).
class TmpfsMount {
 public:
  TmpfsMount(std::string path, const std::string& size) : path_(std::move(path)) {
    std::filesystem::create_directories(path_);
    const std::string opts = "size=" + size + ",mode=0755";
    if (::mount("nightsky-full-disk", path_.c_str(), "tmpfs", MS_NOSUID | MS_NODEV, opts.c_str()) ==
        0) {
      mounted_ = true;
    } else {
      errno_ = errno;
    }
  }
  ~TmpfsMount() {
    if (mounted_) ::umount2(path_.c_str(), MNT_DETACH);
  }
  TmpfsMount(const TmpfsMount&) = delete;
  TmpfsMount& operator=(const TmpfsMount&) = delete;
  bool mounted() const { return mounted_; }
  int error() const { return errno_; }

 private:
  std::string path_;
  bool mounted_ = false;
  int errno_ = 0;
};

/// Writes to `fd` until the file system says ENOSPC; the bytes written.
std::uint64_t fill_until_enospc(int fd) {
  static const std::vector<char> block(64 * 1024, 'f');
  std::uint64_t total = 0;
  std::size_t chunk = block.size();
  for (;;) {
    const ssize_t n = ::write(fd, block.data(), chunk);
    if (n > 0) {
      total += static_cast<std::uint64_t>(n);
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && errno == ENOSPC && chunk > 1) {
      chunk = 1;  // the last partial page, byte by byte (tmpfs allocates whole pages)
      continue;
    }
    return total;  // ENOSPC for a single byte: full
  }
}

std::uint64_t u64(const nlohmann::json& j, std::initializer_list<const char*> keys) {
  const nlohmann::json* p = &j;
  for (const char* k : keys) {
    if (!p->is_object() || !p->contains(k)) return 0;
    p = &(*p)[k];
  }
  return p->is_number_unsigned() ? p->get<std::uint64_t>() : 0;
}

std::uint64_t rejected_total(const nlohmann::json& stats) {
  std::uint64_t n = 0;
  for (const auto& [k, v] : stats["samples"]["rejected"].items()) n += v.get<std::uint64_t>();
  return n;
}

/// The stats document without what only the daemon knows (or only replay counts), as in
/// daemon_acquisition_test.
nlohmann::json comparable(nlohmann::json j) {
  j.erase("source");
  j.erase("daemon");
  j.erase("class");
  if (j.contains("link")) j["link"].erase("resets");
  return j;
}

std::size_t count_of(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

std::uintmax_t file_size(const std::string& path) {
  std::error_code ec;
  const auto n = std::filesystem::file_size(path, ec);
  return ec ? 0 : n;
}

TEST(DaemonFullDisk, AcquisitionGoesOnAndNoRecordIsLostAcrossAFullDisk) {
  TempDir tmp;
  TmpfsMount mnt(tmp.path + "/state", "8m");
  if (!mnt.mounted()) {
    if (mnt.error() == EPERM) {
      GTEST_SKIP() << "mounting a tmpfs needs root (CAP_SYS_ADMIN): mount(2) failed with EPERM";
    }
    FAIL() << "mount tmpfs: " << std::strerror(mnt.error());
  }
  DaemonRig rig(tmp.path);  // rig.state is the tmpfs; log and socket stay outside it
  ASSERT_EQ(rig.state, tmp.path + "/state");
  rig.write_config(0.1, 1.0, 1.0);
  ASSERT_TRUE(rig.start_sim({"--seed", "13"}));
  ASSERT_TRUE(rig.start_daemon()) << rig.daemon_log();
  ASSERT_TRUE(wait_until([&] { return rig.accepted() > 20; }, 120s)) << rig.daemon_log();
  const std::string capture = rig.state + "/current/capture";
  ASSERT_GT(file_size(capture), 0u);

  // Fill the file system. The daemon's own files (stats.json.tmp truncated and rewritten every
  // second) free and take pages too, so the filler is topped up all through the full period.
  const std::string filler = rig.state + "/filler";
  const int ffd = ::open(filler.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  ASSERT_GE(ffd, 0) << std::strerror(errno);
  const std::uint64_t filled = fill_until_enospc(ffd);
  EXPECT_GT(filled, 4u << 20);  // most of the 8 MiB

  // The capture write fails: the writer reports it in status, with the records kept back.
  nlohmann::json st;
  ASSERT_TRUE(wait_until(
      [&] {
        fill_until_enospc(ffd);
        auto s = rig.request("status");
        if (!s) return false;
        st = *s;
        return !st["capture"]["ok"].get<bool>() && u64(st, {"capture", "backlog_bytes"}) > 0;
      },
      120s))
      << st.dump() << "\n"
      << rig.daemon_log();
  EXPECT_EQ(st["capture"]["last_errno"].get<int>(), ENOSPC);
  EXPECT_GT(u64(st, {"capture", "write_errors"}), 0u);

  // While the disk stays full, samples keep being accepted and published on the socket: 30 of
  // them (3 s at 10 Hz on an idle machine; the bound only ends a stalled daemon's test).
  auto stats_before = rig.request("stats");
  ASSERT_TRUE(stats_before);
  const auto accepted_full_start = u64(*stats_before, {"samples", "accepted"});
  const auto size_full_start = file_size(capture);
  const auto give_up = Clock::now() + 120s;
  std::uint64_t last_accepted = accepted_full_start;
  while (last_accepted < accepted_full_start + 30 && Clock::now() < give_up) {
    fill_until_enospc(ffd);
    std::this_thread::sleep_for(250ms);
    ASSERT_TRUE(rig.daemon.running()) << rig.daemon_log();
    auto s = rig.request("stats");
    ASSERT_TRUE(s) << "no stats reply while the disk is full";
    const auto a = u64(*s, {"samples", "accepted"});
    EXPECT_GE(a, last_accepted);
    last_accepted = a;
  }
  fill_until_enospc(ffd);
  auto st_full = rig.request("status");
  ASSERT_TRUE(st_full);
  EXPECT_GE(last_accepted, accepted_full_start + 30) << rig.daemon_log();
  EXPECT_FALSE((*st_full)["capture"]["ok"].get<bool>());
  const auto backlog_full = u64(*st_full, {"capture", "backlog_bytes"});
  EXPECT_GT(backlog_full, 0u);
  EXPECT_EQ(u64(*st_full, {"capture", "dropped_records"}), 0u);
  const auto size_full_end = file_size(capture);
  // The disk was really full: the capture could take at most its last partly used page and the
  // few pages stats.json.tmp gives back when it is truncated (some KiB), not 5 s of records.
  EXPECT_LE(size_full_end, size_full_start + 64 * 1024);
  {
    const std::string log = rig.daemon_log();
    EXPECT_NE(log.find("writing fails (ENOSPC)"), std::string::npos) << log;
    EXPECT_NE(log.find("backlog"), std::string::npos) << log;
    EXPECT_NE(log.find("acquisition continues"), std::string::npos) << log;
  }

  // Space is back: the backlog is written out (on the next append or the 1 s housekeeping).
  ::close(ffd);
  ASSERT_EQ(::unlink(filler.c_str()), 0);
  ASSERT_TRUE(wait_until(
      [&] {
        auto s = rig.request("status");
        if (!s) return false;
        st = *s;
        return st["capture"]["ok"].get<bool>() && u64(st, {"capture", "backlog_bytes"}) == 0;
      },
      120s))
      << st.dump() << "\n"
      << rig.daemon_log();
  EXPECT_EQ(u64(st, {"capture", "dropped_records"}), 0u);
  EXPECT_GE(file_size(capture), size_full_end + backlog_full);
  const auto size_resumed = file_size(capture);
  const auto accepted_resumed = rig.accepted();
  ASSERT_TRUE(wait_until([&] { return rig.accepted() >= accepted_resumed + 10; }, 120s));
  EXPECT_GT(file_size(capture), size_resumed);  // new records go straight to the file again
  EXPECT_TRUE(wait_until(
      [&] {
        return rig.daemon_log().find("writing again (dropped 0 records)") != std::string::npos;
      },
      120s))
      << rig.daemon_log();

  // stats.json (rewritten every second here) failed all through the full period: logged once
  // per failing stretch, not at every interval (style.md: repeated faults are rate-limited).
  ASSERT_TRUE(wait_until(
      [&] { return rig.daemon_log().find("stats.json: writing again") != std::string::npos; },
      120s))
      << rig.daemon_log();
  {
    const std::string log = rig.daemon_log();
    const auto stats_failures = count_of(log, "[warning] stats.json: ");
    EXPECT_GE(stats_failures, 1u) << log;
    EXPECT_LE(stats_failures, count_of(log, "stats.json: writing again")) << log;
    EXPECT_LE(count_of(log, "writing fails (ENOSPC)"), count_of(log, "writing again (dropped"))
        << log;
  }

  rig.daemon.signal(SIGTERM);
  ASSERT_EQ(rig.daemon.wait_exit(60s), 0) << rig.daemon_log();

  // The daemon's final figures against a replay of its capture.
  const auto live =
      nlohmann::json::parse(read_file(rig.state + "/current/stats.json"), nullptr, false);
  ASSERT_FALSE(live.is_discarded());
  const auto accepted = u64(live, {"samples", "accepted"});
  EXPECT_GE(accepted, last_accepted);
  EXPECT_EQ(accepted + rejected_total(live), u64(live, {"daemon", "polls_sent"}));
  // A plain replay: the capture records the configuration the daemon ran under.
  const std::string out =
      run_capture(bin("nightsky-replay") + " --json " + capture + " 2>/dev/null");
  const auto replay = nlohmann::json::parse(out, nullptr, false);
  ASSERT_FALSE(replay.is_discarded()) << out;
  EXPECT_EQ(u64(replay, {"samples", "accepted"}), accepted);
  EXPECT_EQ(rejected_total(replay), rejected_total(live));
  EXPECT_EQ(nightsky::test::json_diff(comparable(live), comparable(replay), 1e-9, 1e-9), "");
}

}  // namespace
}  // namespace nightsky::test

namespace nightsky::test {
namespace {

// SIGTERM while the disk is still full: the backlog cannot be written, and the stop says how
// much of the capture is lost (records and bytes) instead of only "final sync failed".
TEST(DaemonFullDisk, StopWhileTheDiskIsFullCountsTheRecordsNotWritten) {
  TempDir tmp;
  TmpfsMount mnt(tmp.path + "/state", "8m");
  if (!mnt.mounted()) {
    if (mnt.error() == EPERM) {
      GTEST_SKIP() << "mounting a tmpfs needs root (CAP_SYS_ADMIN): mount(2) failed with EPERM";
    }
    FAIL() << "mount tmpfs: " << std::strerror(mnt.error());
  }
  DaemonRig rig(tmp.path);
  rig.write_config(0.1, 1.0, 1.0);
  ASSERT_TRUE(rig.start_sim({"--seed", "14"}));
  ASSERT_TRUE(rig.start_daemon()) << rig.daemon_log();
  ASSERT_TRUE(wait_until([&] { return rig.accepted() > 10; }, 10s)) << rig.daemon_log();
  const std::string filler = rig.state + "/filler";
  const int ffd = ::open(filler.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  ASSERT_GE(ffd, 0) << std::strerror(errno);
  fill_until_enospc(ffd);
  // Records wait in the backlog: at least 20 of them (2 s of polling) before the stop.
  std::uint64_t records_at_full = 0;
  nlohmann::json st;
  ASSERT_TRUE(wait_until(
      [&] {
        fill_until_enospc(ffd);
        auto s = rig.request("status");
        if (!s) return false;
        st = *s;
        if (st["capture"]["ok"].get<bool>()) return false;
        if (records_at_full == 0) records_at_full = u64(st, {"capture", "records"});
        return u64(st, {"capture", "records"}) >= records_at_full + 20;
      },
      20s))
      << st.dump() << "\n"
      << rig.daemon_log();
  const auto backlog = u64(st, {"capture", "backlog_bytes"});
  EXPECT_GT(backlog, 0u);
  fill_until_enospc(ffd);
  rig.daemon.signal(SIGTERM);
  EXPECT_EQ(rig.daemon.wait_exit(10s), 0) << rig.daemon_log();
  ::close(ffd);
  const std::string log = rig.daemon_log();
  std::smatch m;
  ASSERT_TRUE(std::regex_search(
      log, m, std::regex(R"(capture: (\d+) records \((\d+) bytes\) not written: .*\(ENOSPC\))")))
      << log;
  const auto lost_records = std::stoull(m[1].str());
  const auto lost_bytes = std::stoull(m[2].str());
  EXPECT_GE(lost_records, 20u) << log;
  EXPECT_GE(lost_bytes, backlog) << log;  // the backlog seen before the stop, and the stop's own
}

}  // namespace
}  // namespace nightsky::test

namespace nightsky::test {
namespace {

// Issue 21: a session started on a full disk used to keep its header in memory only, leave a
// 0-byte capture and then exit 65 ("empty file") at every restart for the rest of the night.
// Now the session is not begun (73, the file system named, nothing left behind), and a start
// once space is back records normally; a capture left empty (or with a torn `# nights` header)
// by an older run is repaired on resume.
TEST(DaemonFullDisk, ASessionIsNotBegunWithoutItsHeaderAndStartsOnceSpaceIsBack) {
  TempDir tmp;
  TmpfsMount mnt(tmp.path + "/state", "1m");
  if (!mnt.mounted()) {
    GTEST_SKIP() << "cannot mount a tmpfs here (needs root, CAP_SYS_ADMIN): "
                 << std::strerror(mnt.error());
  }
  DaemonRig rig(tmp.path);
  rig.write_config(0.1, 1.0, 1.0);
  ASSERT_TRUE(rig.start_sim({"--seed", "15"}));
  const std::string filler = rig.state + "/filler";
  const int ffd = ::open(filler.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  ASSERT_GE(ffd, 0) << std::strerror(errno);
  fill_until_enospc(ffd);
  const std::vector<std::string> argv = {bin("nightskyd"), "--device", rig.link,
                                         "--state-dir",    rig.state,  "--config",
                                         rig.config,       "--socket", rig.socket};
  for (int run = 0; run < 2; ++run) {  // a restart on the still-full disk fails the same way
    fill_until_enospc(ffd);
    ASSERT_TRUE(rig.daemon.start(argv, rig.dir + "/daemon.log"));
    EXPECT_EQ(rig.daemon.wait_exit(60s), 73) << rig.daemon_log();
    const std::string log = rig.daemon_log();
    EXPECT_NE(log.find("cannot write the capture header"), std::string::npos) << log;
    EXPECT_NE(log.find("(no session was begun)"), std::string::npos) << log;
    EXPECT_EQ(log.find("empty file"), std::string::npos) << log;
    // Nothing to resume is left: no session directory, no `current`.
    std::error_code ec;
    EXPECT_FALSE(std::filesystem::exists(rig.state + "/current", ec));
    for (const auto& e : std::filesystem::directory_iterator(rig.state)) {
      const auto name = e.path().filename().string();
      EXPECT_TRUE(name == "filler" || name == ".lock") << name;
    }
  }
  ::close(ffd);
  ASSERT_EQ(::unlink(filler.c_str()), 0);
  ASSERT_TRUE(rig.start_daemon()) << rig.daemon_log();
  ASSERT_TRUE(wait_until([&] { return rig.accepted() > 5; }, 120s)) << rig.daemon_log();
  const std::string capture = read_file(rig.state + "/current/capture");
  EXPECT_EQ(capture.rfind("# nightsky-capture 1\n", 0), 0u) << capture.substr(0, 80);
  rig.daemon.signal(SIGTERM);
  EXPECT_EQ(rig.daemon.wait_exit(60s), 0) << rig.daemon_log();
}

}  // namespace
}  // namespace nightsky::test
