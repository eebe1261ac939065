// The unit generated from systemd/nightsky@.service.in for the configured prefix (build/systemd/,
// what `cmake --install` writes) passes `systemd-analyze verify` and keeps the settings the daemon
// depends on (notify + watchdog, adjtimex readable, tty devices allowed). package_test.cpp checks
// the one in the Debian package.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "support/temp_files.hpp"

namespace {

namespace fs = std::filesystem;
using nightsky::test::read_file;

const fs::path kUnit = fs::path(NIGHTSKY_BIN_DIR) / "systemd" / "nightsky@.service";

/// The absolute path of the program ExecStart names, empty when the line is not as expected.
std::string exec_start_binary(const std::vector<std::string>& settings) {
  static const std::regex exec(
      R"(ExecStart=(/\S+/nightskyd) --device /dev/%I --state-dir \$\{STATE_DIRECTORY\} )"
      R"(--config /\S+/nightsky/nightsky\.toml)");
  std::smatch m;
  for (const auto& l : settings)
    if (std::regex_match(l, m, exec)) return m[1];
  return {};
}

std::string find_in_path(const std::string& name) {
  const char* path = std::getenv("PATH");
  std::stringstream dirs(path != nullptr ? path : "/usr/bin:/bin");
  std::string d;
  while (std::getline(dirs, d, ':'))
    if (!d.empty() && ::access((fs::path(d) / name).c_str(), X_OK) == 0)
      return (fs::path(d) / name).string();
  return {};
}

/// The unit's settings as "Key=value" lines (comments and section headers left out).
std::vector<std::string> settings(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream s(text);
  std::string line;
  while (std::getline(s, line))
    if (!line.empty() && line[0] != '#' && line[0] != '[') out.push_back(line);
  return out;
}

struct Output {
  int status = -1;
  std::string text;
};

Output run(const std::string& cmd) {
  Output o;
  FILE* p = ::popen((cmd + " 2>&1").c_str(), "r");
  if (p == nullptr) return o;
  char buf[512];
  while (std::fgets(buf, sizeof buf, p) != nullptr) o.text += buf;
  const int st = ::pclose(p);
  o.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return o;
}

TEST(SystemdUnit, HasTheSettingsTheDaemonNeeds) {
  const auto s = settings(read_file(kUnit));
  const std::set<std::string> have(s.begin(), s.end());
  for (const char* want :
       {"Type=notify", "NotifyAccess=main", "WatchdogSec=30", "Restart=on-failure", "RestartSec=5",
        "StateDirectory=nightsky/%i", "RuntimeDirectory=nightsky/%i", "RuntimeDirectoryMode=0750",
        "SupplementaryGroups=dialout", "DynamicUser=no", "User=nightsky", "DevicePolicy=closed",
        "DeviceAllow=char-ttyUSB rw", "DeviceAllow=char-ttyACM rw", "DeviceAllow=/dev/%I rw",
        "DeviceAllow=char-pps r", "ProtectSystem=strict", "ProtectHome=yes", "PrivateTmp=yes",
        "NoNewPrivileges=yes", "ProtectKernelTunables=yes", "ProtectKernelModules=yes",
        "ProtectKernelLogs=yes", "RestrictAddressFamilies=AF_UNIX", "LockPersonality=yes",
        "MemoryDenyWriteExecute=yes", "RestrictRealtime=yes", "SystemCallArchitectures=native",
        "CapabilityBoundingSet=", "PrivateNetwork=yes", "IPAddressDeny=any",
        "ProtectProc=invisible", "ProcSubset=pid", "RemoveIPC=yes",
        "SystemCallFilter=@system-service",
        // adjtimex (in @clock, part of @privileged) allowed again after it
        "SystemCallFilter=adjtimex clock_adjtime"})
    EXPECT_TRUE(have.count(want)) << want;
  for (const auto& l : s) {
    // ProtectClock's filter denies even the read-only adjtimex the clock monitor needs.
    EXPECT_NE(l.rfind("ProtectClock", 0), 0U) << l;
    // PrivateDevices would hide /dev/ttyUSB*.
    EXPECT_NE(l.rfind("PrivateDevices", 0), 0U) << l;
  }
  // Usage and configuration errors are not retried (docs/exit-codes.md).
  EXPECT_TRUE(have.count("RestartPreventExitStatus=64 78"));
  EXPECT_FALSE(exec_start_binary(s).empty()) << read_file(kUnit);
  // Every placeholder of the template was replaced.
  EXPECT_EQ(read_file(kUnit).find("@NIGHTSKY_"), std::string::npos);
}

TEST(SystemdUnit, SystemdAnalyzeVerifyPasses) {
  const std::string analyze = find_in_path("systemd-analyze");
  if (analyze.empty()) GTEST_SKIP() << "systemd-analyze not installed";

  // verify checks that ExecStart's binary exists: point it at a built one.
  std::string bin = std::string(NIGHTSKY_BIN_DIR) + "/nightskyd";
  if (::access(bin.c_str(), X_OK) != 0) bin = std::string(NIGHTSKY_BIN_DIR) + "/nightsky-sim";
  ASSERT_EQ(::access(bin.c_str(), X_OK), 0) << bin;

  const nightsky::test::TempDir scratch("nightsky-unit");
  const fs::path dir = scratch.path;
  std::string unit = read_file(kUnit);
  const std::string from = exec_start_binary(settings(unit));
  ASSERT_FALSE(from.empty()) << unit;
  const auto at = unit.find("ExecStart=" + from);
  ASSERT_NE(at, std::string::npos);
  unit.replace(at + std::string("ExecStart=").size(), from.size(), bin);
  {
    std::ofstream f(dir / "nightsky@.service");
    f << unit;
  }
  // The template and an instance (which expands %i / %I).
  for (const char* name : {"nightsky@.service", "nightsky@ttyUSB0.service"}) {
    const auto out = run(analyze + " verify --man=no " + (dir / name).string());
    EXPECT_EQ(out.status, 0) << name << ":\n" << out.text;
    std::stringstream lines(out.text);
    std::string l;
    while (std::getline(lines, l)) {
      EXPECT_EQ(l.find("Unknown"), std::string::npos) << name << ": " << l;
      EXPECT_EQ(l.find("Failed"), std::string::npos) << name << ": " << l;
      EXPECT_EQ(l.find("not executable"), std::string::npos) << name << ": " << l;
    }
  }
}

TEST(SystemdUnit, ExposureIsAtMostTwo) {
  const std::string analyze = find_in_path("systemd-analyze");
  if (analyze.empty()) GTEST_SKIP() << "systemd-analyze not installed";
  // `systemd-analyze security` of an instance, offline (the unit file, no running manager):
  // systemd's own exposure score, 0 (locked down) to 10, from the sandboxing settings.
  const nightsky::test::TempDir scratch("nightsky-unit");
  const fs::path dir = scratch.path;
  {
    std::ofstream f(dir / "nightsky@.service");
    f << read_file(kUnit);
  }
  const auto out = run("cd " + dir.string() + " && " + analyze +
                       " security --offline=yes --no-pager ./nightsky@.service");
  ASSERT_EQ(out.status, 0) << out.text;
  std::smatch m;
  ASSERT_TRUE(std::regex_search(out.text, m,
                                std::regex(R"(Overall exposure level for \S+: ([0-9]+\.[0-9]+))")))
      << out.text;
  const double exposure = std::stod(m[1]);
  EXPECT_LE(exposure, 2.0) << out.text;
  EXPECT_GE(exposure, 0.0);
  // The settings the daemon needs cost what they cost; nothing else is left open.
  for (const char* open_setting :
       {"PrivateNetwork=", "IPAddressDeny=", "ProtectProc=", "ProcSubset=", "RemoveIPC=",
        "NoNewPrivileges=", "RestrictNamespaces=~user", "SystemCallArchitectures="}) {
    std::stringstream lines(out.text);
    std::string l;
    while (std::getline(lines, l))
      if (l.find(open_setting) != std::string::npos) {
        EXPECT_EQ(l.rfind("\u2717", 0), std::string::npos) << l;  // a cross: not protected
      }
  }
}

}  // namespace
