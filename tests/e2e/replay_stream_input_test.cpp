// Each input is opened and read once (issue 21): a named FIFO, a pipe (`<(cat x.cap)`) and `-`
// (standard input) give the same figures as the file itself. The programs read a capture more
// than once (the recorded configuration first, then the replay, then --samples-csv): before,
// a FIFO hung in its second open and `<(...)` failed "empty file". `timeout` turns a hang into a
// failure of the test rather than of the suite.
#include <sys/stat.h>

#include <gtest/gtest.h>

#include <string>

#include <nlohmann/json.hpp>

#include "nightsky/capture/capture_event.hpp"
#include "support/daemon_harness.hpp"

namespace nightsky::test {
namespace {

/// scalar-last.cap with the configuration it needs recorded in it (a config event, as nightskyd
/// writes): found by the pre-scan, it makes the Earth-rate check pass (without it: exit 1).
std::string capture_with_config(const std::string& dir) {
  const std::string text = read_file(std::string(NIGHTSKY_TEST_DATA_DIR) + "/scalar-last.cap");
  const auto first_record = text.find("\n1") + 1;
  const std::string ev =
      format_event(ConfigEvent{"test", "[tracker]\nquaternion_order = \"scalar-last\"\n"});
  const std::string t = text.substr(first_record, text.find(' ', first_record) - first_record);
  const std::string path = dir + "/night.cap";
  std::ofstream(path, std::ios::binary) << text.substr(0, first_record) << t << " ev " << ev << "\n"
                                        << text.substr(first_record);
  return path;
}

nlohmann::json figures(const std::string& out) {
  auto j = nlohmann::json::parse(out, nullptr, false);
  if (j.is_discarded()) return nullptr;
  j.erase("source");  // names the input
  return j;
}

TEST(ReplayStreamInput, AFifoAPipeAndStdinGiveTheFileFigures) {
  TempDir tmp("nightsky-stream");
  const std::string kCapture = capture_with_config(tmp.path);
  const std::string replay = "timeout 120 " + bin("nightsky-replay") + " --json";
  const auto file = run_command(replay + " " + kCapture, tmp.path + "/err");
  ASSERT_EQ(file.status, 0) << file.err;  // the recorded configuration was used
  const auto want = figures(file.out);
  ASSERT_FALSE(want.is_null()) << file.out;
  ASSERT_EQ(want["config"]["source"], "capture");
  ASSERT_EQ(want["earth_rate"]["check"], "pass");
  ASSERT_GT(want["samples"]["accepted"].get<std::uint64_t>(), 10u);

  const std::string fifo = tmp.path + "/night.fifo";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const std::string csv = tmp.path + "/samples.csv";
  struct Way {
    const char* what;
    std::string cmd;
  };
  const std::vector<Way> ways = {
      {"a named FIFO, with --samples-csv (a third read)", "(cat " + kCapture + " > " + fifo +
                                                              " &) ; " + replay +
                                                              " --samples-csv " + csv + " " + fifo},
      {"<(cat x.cap)", "bash -c '" + replay + " <(cat " + kCapture + ")'"},
      {"- (standard input)", "{ cat " + kCapture + " | " + replay + " -; }"},
  };
  for (const auto& w : ways) {
    SCOPED_TRACE(w.what);
    const auto r = run_command(w.cmd, tmp.path + "/err");
    EXPECT_EQ(r.status, 0) << r.err;
    EXPECT_EQ(figures(r.out), want) << r.err;
  }
  // The samples CSV from the FIFO: one row per sample, as from the file.
  const auto csv_file = run_command(replay + " --samples-csv - " + kCapture, tmp.path + "/err");
  EXPECT_EQ(read_file(csv), csv_file.out);
  EXPECT_GT(csv_file.out.size(), 100u);

  // The report too (it also reads the recorded configuration first).
  const auto rep = run_command("bash -c 'timeout 120 " + bin("nightsky-report") + " <(cat " +
                                   kCapture + ") -o " + tmp.path + "/r.html'",
                               tmp.path + "/err");
  EXPECT_EQ(rep.status, 0) << rep.err;
  EXPECT_NE(read_file(tmp.path + "/r.html").find("<html"), std::string::npos);
}

}  // namespace
}  // namespace nightsky::test
