// The state directory is nightskyd's alone (issue 21): a link or another user's file planted in
// it is refused with 73 and a message naming it, before anything is created or written, and the
// file the link points at is left exactly as it was (content and mtime). Output paths refuse a
// link that the kernel's fs.protected_symlinks rule would refuse: one in a sticky world-writable
// directory owned neither by the writer nor by the directory's owner. The daemon is refused
// before it opens its device, so no simulator is needed. Cases needing another user's files
// (chown) are skipped when the test does not run as root.
#include <sys/stat.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <functional>
#include <string>

#include "nightsky/core/exit_codes.hpp"
#include "support/daemon_harness.hpp"

namespace nightsky::test {
namespace {

namespace fs = std::filesystem;
constexpr uid_t kNobody = 65534;

struct Victim {
  std::string path, content;
  struct timespec mtime {};
  explicit Victim(std::string p, std::string c = "root only\nlast line") : path(std::move(p)) {
    content = std::move(c);
    std::ofstream(path, std::ios::binary) << content;
    ::chmod(path.c_str(), 0600);
    struct stat st {};
    ::stat(path.c_str(), &st);
    mtime = st.st_mtim;
  }
  void expect_untouched() const {
    EXPECT_EQ(read_file(path), content) << path;
    struct stat st {};
    ASSERT_EQ(::stat(path.c_str(), &st), 0);
    EXPECT_EQ(st.st_mtim.tv_sec, mtime.tv_sec) << path;
    EXPECT_EQ(st.st_mtim.tv_nsec, mtime.tv_nsec) << path;
  }
};

struct Refusal {
  int status = -1;
  std::string log;
};

Refusal run_daemon(const std::string& dir, const std::string& state) {
  Child d;
  const std::string log = dir + "/daemon.log";
  d.start({bin("nightskyd"), "--device", dir + "/no-such-tty", "--state-dir", state, "--socket",
           dir + "/ns.sock"},
          log);
  const auto code = d.wait_exit(60s);
  return {code ? *code : -1, read_file(log)};
}

/// The names in `state` (to show that nothing was created).
std::set<std::string> names(const std::string& dir) {
  std::set<std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) out.insert(e.path().filename().string());
  return out;
}

struct Case {
  const char* what;
  std::function<void(const std::string& state, const Victim& v, const std::string& outside)> plant;
  const char* expect;  ///< in the message
  bool needs_root = false;
};

TEST(StateDirGuard, PlantedLinksAndForeignEntriesAreRefusedWith73AndNothingIsTouched) {
  const std::string id = "2026-12-01T00-00-00Z";
  const auto session = [&](const std::string& state) {
    fs::create_directory(state + "/" + id);
    ::chmod((state + "/" + id).c_str(), 0755);
    fs::create_directory_symlink(id, state + "/current");
  };
  const std::vector<Case> cases = {
      {".lock -> a root-only file",
       [](const std::string& s, const Victim& v, const std::string&) {
         fs::create_symlink(v.path, s + "/.lock");
       },
       "/.lock is a symbolic link (to "},
      {"current -> a directory outside",
       [](const std::string& s, const Victim&, const std::string& outside) {
         fs::create_directory_symlink(outside, s + "/current");
       },
       "/current points at "},
      {"current/capture -> a file",
       [&](const std::string& s, const Victim& v, const std::string&) {
         session(s);
         fs::create_symlink(v.path, s + "/" + id + "/capture");
       },
       "/capture is a symbolic link (to "},
      {"current/stats.json.tmp -> a file",
       [&](const std::string& s, const Victim& v, const std::string&) {
         session(s);
         std::ofstream(s + "/" + id + "/capture") << "# nightsky-capture 1\n";
         fs::create_symlink(v.path, s + "/" + id + "/stats.json.tmp");
       },
       "/stats.json.tmp is a symbolic link (to "},
      {"a session directory -> outside",
       [](const std::string& s, const Victim&, const std::string& outside) {
         fs::create_directory_symlink(outside, s + "/2026-11-30T00-00-00Z");
       },
       "/2026-11-30T00-00-00Z is a symbolic link (to "},
      {"stats.json.tmp of another user",
       [&](const std::string& s, const Victim&, const std::string&) {
         session(s);
         const std::string f = s + "/" + id + "/stats.json.tmp";
         std::ofstream(f) << "x";
         ASSERT_EQ(::chown(f.c_str(), kNobody, kNobody), 0);
       },
       "/stats.json.tmp is owned by uid 65534, not by nightskyd's uid ", true},
      {"a state directory writable by others",
       [](const std::string& s, const Victim&, const std::string&) {
         ASSERT_EQ(::chmod(s.c_str(), 01777), 0);
       },
       "is writable by others (mode 1777)"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.what);
    if (c.needs_root && ::geteuid() != 0) {
      std::printf("[ SKIPPED  ] %s: needs root (chown to another user)\n", c.what);
      continue;
    }
    TempDir tmp("nightsky-guard");
    const std::string state = tmp.path + "/state", outside = tmp.path + "/outside";
    ASSERT_EQ(::mkdir(state.c_str(), 0755), 0);
    ASSERT_EQ(::mkdir(outside.c_str(), 0755), 0);
    const Victim victim(tmp.path + "/victim");
    c.plant(state, victim, outside);
    const auto before = names(state);
    const Refusal r = run_daemon(tmp.path, state);
    EXPECT_EQ(r.status, kExitCantCreate) << r.log;
    EXPECT_NE(r.log.find(c.expect), std::string::npos) << r.log;
    EXPECT_NE(r.log.find("refused"), std::string::npos) << r.log;
    victim.expect_untouched();
    EXPECT_TRUE(fs::is_empty(outside));
    EXPECT_EQ(names(state), before);  // no session, no lock file, no socket created
  }
}

TEST(StateDirGuard, OutputsRefuseALinkTheProtectedSymlinksRuleWouldRefuse) {
  if (::geteuid() != 0) GTEST_SKIP() << "needs root: a link owned by another user (lchown)";
  TempDir tmp("nightsky-protected");
  const std::string sticky = tmp.path + "/tmp";
  ASSERT_EQ(::mkdir(sticky.c_str(), 0755), 0);
  ASSERT_EQ(::chmod(sticky.c_str(), 01777), 0);
  const Victim victim(tmp.path + "/secret");
  const std::string link = sticky + "/out";
  fs::create_symlink(victim.path, link);
  ASSERT_EQ(::lchown(link.c_str(), kNobody, kNobody), 0);
  const std::string cap = std::string(NIGHTSKY_TEST_DATA_DIR) + "/scalar-last.cap";
  for (const std::string& cmd : {bin("nightsky-report") + " " + cap + " -o " + link,
                                 bin("nightsky-replay") + " " + cap + " --samples-csv " + link}) {
    SCOPED_TRACE(cmd);
    const auto r = run_command(cmd, tmp.path + "/err");
    EXPECT_EQ(r.status, kExitCantCreate) << r.err;
    EXPECT_NE(r.err.find("fs.protected_symlinks"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("owned by uid 65534"), std::string::npos) << r.err;
    victim.expect_untouched();
  }
  // The same link owned by the directory's owner (root here) is followed as before.
  ASSERT_EQ(::lchown(link.c_str(), 0, 0), 0);
  const auto ok =
      run_command(bin("nightsky-replay") + " " + cap + " --samples-csv " + link, tmp.path + "/err");
  EXPECT_TRUE(ok.status == 0 || ok.status == 1) << ok.err;  // 1: its Earth-rate check
  EXPECT_NE(read_file(victim.path), victim.content);
}

}  // namespace
}  // namespace nightsky::test
