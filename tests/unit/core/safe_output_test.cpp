// Tier 2: the safe-output rule (core/safe_output.hpp) on real files in a temporary directory:
// regular files replaced atomically with their mode, symlinks followed (also dangling ones),
// FIFOs, devices and directories refused before anything is opened, "-" on standard output.
// /dev/null is only ever looked at (resolve_output: lstat), never written.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "nightsky/core/safe_output.hpp"
#include "support/temp_files.hpp"

using namespace nightsky;
using nightsky::test::read_file;
using nightsky::test::TempDir;
namespace fs = std::filesystem;

namespace {

void put(const std::string& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

mode_t lmode(const std::string& path) {
  struct stat st {};
  EXPECT_EQ(::lstat(path.c_str(), &st), 0) << path;
  return st.st_mode;
}

/// Names in `dir` (temporary files would show here).
std::vector<std::string> names(const std::string& dir) {
  std::vector<std::string> v;
  for (const auto& e : fs::directory_iterator(dir)) v.push_back(e.path().filename().string());
  std::sort(v.begin(), v.end());
  return v;
}

/// Sets the umask for the test's lifetime.
struct Umask {
  mode_t old;
  explicit Umask(mode_t m) : old(::umask(m)) {}
  ~Umask() { ::umask(old); }
};

}  // namespace

TEST(SafeOutput, RegularFileIsReplacedKeepingItsMode) {
  TempDir dir("safe-out");
  const std::string p = dir / "report.html";
  put(p, "old page");
  ASSERT_EQ(::chmod(p.c_str(), 0640), 0);
  struct stat before {};
  ASSERT_EQ(::stat(p.c_str(), &before), 0);
  ASSERT_TRUE(write_output(p, "new page"));
  EXPECT_EQ(read_file(p), "new page");
  EXPECT_EQ(lmode(p) & 07777, 0640u);
  struct stat after {};
  ASSERT_EQ(::stat(p.c_str(), &after), 0);
  EXPECT_NE(after.st_ino, before.st_ino);  // a new file renamed over it, not rewritten in place
  EXPECT_EQ(names(dir.path), std::vector<std::string>{"report.html"});
}

TEST(SafeOutput, NewFileGetsTheUmaskOrTheModeAsked) {
  TempDir dir("safe-out");
  const Umask u(027);
  const std::string a = dir / "a.csv", b = dir / "b.prom";
  ASSERT_TRUE(write_output(a, "x"));
  EXPECT_EQ(lmode(a) & 07777, 0640u);
  ASSERT_TRUE(write_output(b, "y", OutputOptions{0644}));
  EXPECT_EQ(lmode(b) & 07777, 0644u);
  EXPECT_EQ(read_file(b), "y");
}

TEST(SafeOutput, SymlinkIsFollowedAndKept) {
  TempDir dir("safe-out");
  fs::create_directory(dir / "real");
  const std::string target = dir / "real" / "night.html", link = dir / "night.html";
  put(target, "old");
  fs::create_symlink("real/night.html", link);  // relative, resolved from the link's directory
  auto t = resolve_output(link);
  ASSERT_TRUE(t) << t.error().message;
  EXPECT_EQ(t->path, dir.path + "/real/night.html");
  EXPECT_TRUE(t->exists);
  ASSERT_TRUE(write_output(link, "new"));
  EXPECT_TRUE(S_ISLNK(lmode(link)));
  EXPECT_EQ(fs::read_symlink(link), "real/night.html");
  EXPECT_EQ(read_file(target), "new");
  EXPECT_EQ(names(dir.path + "/real"), std::vector<std::string>{"night.html"});
}

TEST(SafeOutput, DanglingSymlinkCreatesItsTarget) {
  TempDir dir("safe-out");
  const std::string link = dir / "out.cap", target = dir / "elsewhere.cap";
  fs::create_symlink(target, link);
  ASSERT_TRUE(write_output(link, "capture"));
  EXPECT_TRUE(S_ISLNK(lmode(link)));
  EXPECT_EQ(read_file(target), "capture");
}

TEST(SafeOutput, SymlinkLoopIsRefused) {
  TempDir dir("safe-out");
  fs::create_symlink(dir / "b", dir / "a");
  fs::create_symlink(dir / "a", dir / "b");
  auto t = resolve_output((dir / "a").string());
  ASSERT_FALSE(t);
  EXPECT_EQ(t.error().errno_value, ELOOP);
}

TEST(SafeOutput, FifoIsRefusedBeforeOpening) {
  TempDir dir("safe-out");
  const std::string fifo = dir / "pipe";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  // Opening a FIFO for writing without a reader would block: the call returning at all shows
  // it was not opened.
  auto w = write_output(fifo, "data");
  ASSERT_FALSE(w);
  EXPECT_NE(w.error().message.find(fifo), std::string::npos) << w.error().message;
  EXPECT_NE(w.error().message.find("FIFO"), std::string::npos) << w.error().message;
  EXPECT_TRUE(S_ISFIFO(lmode(fifo)));
  EXPECT_EQ(names(dir.path), std::vector<std::string>{"pipe"});
}

TEST(SafeOutput, SymlinkToFifoIsRefusedNamingBoth) {
  TempDir dir("safe-out");
  const std::string fifo = dir / "pipe", link = dir / "out.html";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  fs::create_symlink(fifo, link);
  auto w = write_output(link, "data");
  ASSERT_FALSE(w);
  EXPECT_NE(w.error().message.find(link + " (a symlink to " + fifo + ")"), std::string::npos)
      << w.error().message;
  EXPECT_TRUE(S_ISLNK(lmode(link)));
  EXPECT_TRUE(S_ISFIFO(lmode(fifo)));
}

TEST(SafeOutput, DeviceIsRefusedWithoutBeingTouched) {
  // Only resolved (lstat): a bug here must not be able to replace /dev/null.
  auto t = resolve_output("/dev/null");
  ASSERT_FALSE(t);
  EXPECT_EQ(t.error().message,
            "/dev/null is a character device, not a regular file: not written (name a regular "
            "file, or - for standard output)");
  EXPECT_TRUE(S_ISCHR(lmode("/dev/null")));
}

TEST(SafeOutput, DirectoryIsRefused) {
  TempDir dir("safe-out");
  fs::create_directory(dir / "reports");
  put(dir / "reports" / "keep", "k");
  auto w = write_output((dir / "reports").string(), "data");
  ASSERT_FALSE(w);
  EXPECT_NE(w.error().message.find("is a directory"), std::string::npos) << w.error().message;
  EXPECT_EQ(read_file(dir / "reports" / "keep"), "k");
  EXPECT_EQ(names(dir.path), std::vector<std::string>{"reports"});
}

TEST(SafeOutput, MissingDirectoryIsNamed) {
  TempDir dir("safe-out");
  const std::string p = dir / "no-such-dir" / "x.html";
  auto t = resolve_output(p);
  ASSERT_FALSE(t);
  EXPECT_EQ(t.error().errno_value, ENOENT);
  EXPECT_NE(t.error().message.find(dir.path + "/no-such-dir"), std::string::npos)
      << t.error().message;
}

TEST(SafeOutput, DashIsStandardOutput) {
  TempDir dir("safe-out");
  const std::string sink = dir / "stdout";
  const int saved = ::dup(STDOUT_FILENO);
  const int fd = ::open(sink.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0600);
  ASSERT_GE(fd, 0);
  ASSERT_GE(::dup2(fd, STDOUT_FILENO), 0);
  auto t = resolve_output("-");
  const auto w = write_output("-", "<html>page</html>\n");
  ::dup2(saved, STDOUT_FILENO);
  ::close(saved);
  ::close(fd);
  ASSERT_TRUE(t);
  EXPECT_TRUE(t->to_stdout);
  EXPECT_TRUE(t->path.empty());
  ASSERT_TRUE(w) << w.error().message;
  EXPECT_EQ(read_file(sink), "<html>page</html>\n");
}

TEST(SafeOutput, AnAbandonedOutputLeavesTheOldFileAndNoTemporary) {
  TempDir dir("safe-out");
  const std::string p = dir / "samples.csv";
  put(p, "old,rows\n");
  {
    auto out = AtomicOutput::open(p);
    ASSERT_TRUE(out);
    EXPECT_TRUE(fs::exists(out->temp_path()));
    EXPECT_EQ(fs::path(out->temp_path()).parent_path(), fs::path(dir.path));
    ASSERT_TRUE(out->write("half of the new"));
    // Destroyed without commit(): the program failed half-way.
  }
  EXPECT_EQ(read_file(p), "old,rows\n");
  EXPECT_EQ(names(dir.path), std::vector<std::string>{"samples.csv"});
}

TEST(SafeOutput, TargetSwappedForAFifoWhileWritingIsNotReplaced) {
  TempDir dir("safe-out");
  const std::string p = dir / "report.html";
  put(p, "old");
  auto out = AtomicOutput::open(p);
  ASSERT_TRUE(out);
  ASSERT_TRUE(out->write("new"));
  ASSERT_EQ(::unlink(p.c_str()), 0);
  ASSERT_EQ(::mkfifo(p.c_str(), 0600), 0);
  auto c = out->commit();
  ASSERT_FALSE(c);
  EXPECT_NE(c.error().message.find("FIFO"), std::string::npos) << c.error().message;
  EXPECT_TRUE(S_ISFIFO(lmode(p)));
  EXPECT_EQ(names(dir.path), std::vector<std::string>{"report.html"});
}

TEST(SafeOutput, TemporaryFileIsHiddenAndLacksTheExtension) {
  // node-exporter's textfile collector reads *.prom: a half-written file must never match.
  TempDir dir("safe-out");
  auto out = AtomicOutput::open((dir / "nightsky.prom").string());
  ASSERT_TRUE(out);
  const std::string name = fs::path(out->temp_path()).filename().string();
  EXPECT_EQ(name.rfind(".nightsky.prom.", 0), 0u) << name;
  EXPECT_FALSE(name.ends_with(".prom")) << name;
}
