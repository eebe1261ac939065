// Small file helpers shared by the unit and end-to-end tests: a temporary directory removed at
// the end of the test, a whole file as a string, a shell command's exit status and output.
#pragma once

#include <stdio.h>
#include <stdlib.h>
#include <sys/wait.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace nightsky::test {

/// A temporary directory (TMPDIR/<prefix>-XXXXXX) removed at the end of the test.
struct TempDir {
  std::string path;
  explicit TempDir(const std::string& prefix = "nightsky-test") {
    std::string tmpl = std::filesystem::temp_directory_path().string() + "/" + prefix + "-XXXXXX";
    path = ::mkdtemp(tmpl.data());
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
  std::filesystem::path operator/(const std::string& name) const {
    return std::filesystem::path(path) / name;
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
};

/// A whole file, byte for byte ("" when it cannot be read).
inline std::string read_file(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

/// What a shell command left: its exit status (-1 if it did not exit), stdout and stderr.
struct CommandResult {
  int status = -1;
  std::string out, err;
};

/// Runs `cmd` by the shell with stdin from /dev/null and stderr kept in `err_path`.
inline CommandResult run_command(const std::string& cmd, const std::string& err_path) {
  CommandResult r;
  FILE* p = ::popen((cmd + " 2>" + err_path + " </dev/null").c_str(), "r");
  if (p == nullptr) return r;
  char buf[4096];
  std::size_t n = 0;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) r.out.append(buf, n);
  const int st = ::pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  r.err = read_file(err_path);
  return r;
}

/// The standard output of `cmd` run by the shell (empty if it cannot be started).
inline std::string run_capture(const std::string& cmd) {
  std::string out;
  FILE* p = ::popen(cmd.c_str(), "r");
  if (p == nullptr) return out;
  char buf[4096];
  std::size_t n = 0;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
  ::pclose(p);
  return out;
}

}  // namespace nightsky::test
