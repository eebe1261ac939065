// [export] prometheus_textfile end to end: nightskyd over the pty simulator, with accepted
// samples, rewrites the textfile at each stats interval (mode 0644, atomically: no temporary
// file left), and a real exposition-format parser (Debian's python3-prometheus-client,
// tests/e2e/prometheus_textfile_check.py) reads the same values as stats.json.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <filesystem>

#include "support/daemon_harness.hpp"

namespace nightsky::test {
namespace {

// Debian's interpreter, where python3-prometheus-client is installed (tools/install-deps.sh);
// not whatever python3 comes first on PATH.
constexpr const char* kDebianPython = "/usr/bin/python3";

TEST(PrometheusExport, TextfileAgreesWithStatsJsonThroughARealParser) {
  TempDir tmp;
  DaemonRig rig(tmp.path);
  const std::string dir = tmp.path + "/textfile";
  std::filesystem::create_directory(dir);
  const std::string prom = dir + "/nightsky.prom";
  rig.write_config(0.1, 1.0, 0.5, "[export]\nprometheus_textfile = \"" + prom + "\"\n");
  ASSERT_TRUE(rig.start_sim({"--seed", "11", "--crc", "0.05", "--timeouts", "0.05"}));
  ASSERT_TRUE(rig.start_daemon()) << rig.daemon_log();

  // Written at the stats interval: wait for one that holds the night's errors.
  ASSERT_TRUE(wait_until(
      [&] {
        return read_file(prom).find("nightsky_error_std_arcsec{axis=\"z\",window=\"night\"}") !=
               std::string::npos;
      },
      30s))
      << read_file(prom) << rig.daemon_log();
  ASSERT_TRUE(wait_until([&] { return rig.accepted() >= 50; }, 30s)) << rig.daemon_log();
  EXPECT_NE(read_file(prom).find("nightsky_device_connected 1"), std::string::npos)
      << read_file(prom);

  // The last write, at the stop, is of the same document as the last stats.json.
  rig.daemon.signal(SIGTERM);
  ASSERT_EQ(rig.daemon.wait_exit(10s), 0) << rig.daemon_log();
  const std::string stats = rig.state + "/current/stats.json";

  struct stat st {};
  ASSERT_EQ(::stat(prom.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 07777, 0644u);
  std::size_t entries = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir)) ++entries;
  EXPECT_EQ(entries, 1u);  // no temporary file left beside it

  const std::string cmd = std::string(kDebianPython) + " " + NIGHTSKY_SOURCE_DIR +
                          "/tests/e2e/prometheus_textfile_check.py " + prom + " " + stats +
                          " " NIGHTSKY_VERSION " 2>&1; echo exit=$?";
  const std::string out = run_capture(cmd);
  EXPECT_NE(out.find("\nexit=0"), std::string::npos) << out << "\n" << read_file(prom);
  EXPECT_EQ(out.rfind("ok ", 0), 0u) << out;
  const auto doc = nlohmann::json::parse(read_file(stats));
  EXPECT_GE(doc["samples"]["accepted"].get<std::uint64_t>(), 50u);
  EXPECT_GT(doc["samples"]["rejected"]["crc"].get<std::uint64_t>() +
                doc["samples"]["rejected"]["timeout"].get<std::uint64_t>(),
            0u);
}

TEST(PrometheusExport, ATextfilePathOntoAFifoStopsTheStartWith73) {
  TempDir tmp;
  DaemonRig rig(tmp.path);
  const std::string fifo = tmp.path + "/nightsky.prom";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  rig.write_config(0.1, 1.0, 0.5, "[export]\nprometheus_textfile = \"" + fifo + "\"\n");
  ASSERT_TRUE(rig.start_sim({}));
  ASSERT_TRUE(rig.daemon.start({bin("nightskyd"), "--device", rig.link, "--state-dir", rig.state,
                                "--config", rig.config, "--socket", rig.socket},
                               tmp.path + "/daemon.log"));
  EXPECT_EQ(rig.daemon.wait_exit(10s), 73) << rig.daemon_log();
  EXPECT_NE(rig.daemon_log().find(fifo + " is a FIFO"), std::string::npos) << rig.daemon_log();
  struct stat st {};
  ASSERT_EQ(::lstat(fifo.c_str(), &st), 0);
  EXPECT_TRUE(S_ISFIFO(st.st_mode));
  EXPECT_FALSE(std::filesystem::exists(rig.state));  // refused before any session was made
}

}  // namespace
}  // namespace nightsky::test
