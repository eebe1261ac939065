// The safe-output rule (core/safe_output.hpp) through the real programs: -o onto a FIFO is
// refused with 73 and the FIFO stays a FIFO, -o onto a symlink replaces its target and keeps the
// link, -o - writes to standard output. Never run against a device: /dev/null is only stat'ed
// (tests/unit/core/safe_output_test.cpp).
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "nightsky/core/exit_codes.hpp"
#include "support/temp_files.hpp"

namespace {

namespace fs = std::filesystem;
using nightsky::test::read_file;
using nightsky::test::TempDir;

const std::string kCapture = std::string(NIGHTSKY_TEST_DATA_DIR) + "/night-faults.cap";

std::string bin(const std::string& name) {
  return std::string(NIGHTSKY_BIN_DIR) + "/" + name;
}

struct Outcome {
  int status = -1;
  std::string out, err;
};

/// `cmd` through the shell, stdin from /dev/null, stdout and stderr to files of `dir`.
Outcome sh(const TempDir& dir, const std::string& cmd) {
  const std::string out = dir / "out", err = dir / "err";
  const int st = std::system(("(" + cmd + ") </dev/null >" + out + " 2>" + err).c_str());
  Outcome r;
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  r.out = read_file(out);
  r.err = read_file(err);
  return r;
}

bool is_fifo(const std::string& p) {
  struct stat st {};
  return ::lstat(p.c_str(), &st) == 0 && S_ISFIFO(st.st_mode);
}

}  // namespace

TEST(SafeOutputPrograms, ReportOntoAFifoIs73AndTheFifoStays) {
  TempDir dir("nightsky-safe");
  const std::string fifo = dir / "report.html";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  // Were the FIFO opened for writing, the program would block (no reader): it returns.
  const Outcome r = sh(dir, bin("nightsky-report") + " " + kCapture + " -o " + fifo);
  EXPECT_EQ(r.status, nightsky::kExitCantCreate) << r.err;
  EXPECT_NE(r.err.find(fifo + " is a FIFO (named pipe), not a regular file"), std::string::npos)
      << r.err;
  EXPECT_TRUE(is_fifo(fifo));
}

TEST(SafeOutputPrograms, ReportOntoASymlinkReplacesItsTargetAndKeepsTheLink) {
  TempDir dir("nightsky-safe");
  fs::create_directory(dir / "www");
  const std::string target = dir / "www" / "night.html", link = dir / "night.html";
  std::ofstream(target) << "yesterday's page";
  fs::create_symlink(target, link);
  const Outcome r = sh(dir, bin("nightsky-report") + " " + kCapture + " -o " + link);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(fs::is_symlink(link));
  EXPECT_EQ(fs::read_symlink(link), target);
  const std::string page = read_file(target);
  EXPECT_EQ(page.rfind("<!DOCTYPE html>", 0), 0u) << page.substr(0, 80);
  EXPECT_NE(page.find("</html>"), std::string::npos);
  // Nothing left beside the target (the temporary file was renamed).
  std::size_t files = 0;
  for (const auto& e : fs::directory_iterator(dir / "www")) files += e.is_regular_file();
  EXPECT_EQ(files, 1u);
}

TEST(SafeOutputPrograms, ReportDashWritesThePageToStandardOutput) {
  TempDir dir("nightsky-safe");
  const Outcome r = sh(dir, bin("nightsky-report") + " " + kCapture + " -o -");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.out.rfind("<!DOCTYPE html>", 0), 0u) << r.out.substr(0, 80);
  EXPECT_NE(r.out.find("</html>"), std::string::npos);
  // The note about what was written goes to standard error, not into the page.
  EXPECT_EQ(r.out.find("nightsky-report: wrote"), std::string::npos);
  EXPECT_NE(r.err.find("nightsky-report: wrote standard output"), std::string::npos) << r.err;
}

TEST(SafeOutputPrograms, SamplesCsvOntoAFifoIs73BeforeTheReplay) {
  TempDir dir("nightsky-safe");
  const std::string fifo = dir / "samples.csv";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const Outcome r = sh(dir, bin("nightsky-replay") + " --samples-csv " + fifo + " " + kCapture);
  EXPECT_EQ(r.status, nightsky::kExitCantCreate) << r.err;
  EXPECT_NE(r.err.find("--samples-csv: " + fifo + " is a FIFO"), std::string::npos) << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;  // refused before the replay: no summary either
  EXPECT_TRUE(is_fifo(fifo));
}

TEST(SafeOutputPrograms, SamplesCsvDashIsTheCsvOnStandardOutput) {
  TempDir dir("nightsky-safe");
  const Outcome r = sh(dir, bin("nightsky-replay") + " --samples-csv - " + kCapture);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.out.rfind("t_ns,utc,status,", 0), 0u) << r.out.substr(0, 80);
  // The summary moved to standard error; the CSV is one line per sample and the header.
  EXPECT_NE(r.err.find("accepted; rejected:"), std::string::npos) << r.err;
  EXPECT_EQ(r.out.find("accepted; rejected:"), std::string::npos);
  const std::string file = dir / "s.csv";
  ASSERT_EQ(sh(dir, bin("nightsky-replay") + " --samples-csv " + file + " " + kCapture).status, 0);
  EXPECT_EQ(read_file(file), r.out);
}

TEST(SafeOutputPrograms, SimCaptureOntoAFifoIs73AndDashPipesIntoReplay) {
  TempDir dir("nightsky-safe");
  const std::string fifo = dir / "night.cap";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const Outcome refused = sh(dir, bin("nightsky-sim") + " capture --duration-s 20 -o " + fifo);
  EXPECT_EQ(refused.status, nightsky::kExitCantCreate) << refused.err;
  EXPECT_TRUE(is_fifo(fifo));
  EXPECT_FALSE(fs::exists(fifo + ".truth.json"));

  // -o -: the capture on standard output (no default truth sidecar), read by replay from stdin.
  const Outcome piped = sh(dir, bin("nightsky-sim") + " capture --duration-s 20 -o - | " +
                                    bin("nightsky-replay") + " --json -");
  ASSERT_EQ(piped.status, 0) << piped.err;
  const auto stats = nlohmann::json::parse(piped.out, nullptr, false);
  ASSERT_FALSE(stats.is_discarded()) << piped.out.substr(0, 200);
  std::uint64_t outcomes = stats["samples"]["accepted"].get<std::uint64_t>();
  for (const auto& [reason, n] : stats["samples"]["rejected"].items())
    outcomes += n.get<std::uint64_t>();
  EXPECT_EQ(outcomes, 40u);  // 20 s at 2 Hz: every request of the piped capture was replayed
  EXPECT_GT(stats["samples"]["accepted"].get<std::uint64_t>(), 30u);
  EXPECT_FALSE(fs::exists("-.truth.json"));
}
