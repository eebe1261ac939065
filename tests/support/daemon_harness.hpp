// End-to-end helpers for nightskyd tests: child processes (the pty simulator, the daemon),
// deadline-bounded waits, control-socket requests. Header-only, POSIX.
#pragma once

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "support/temp_files.hpp"

// In the sanitizer build the daemon under test is the ASan one: its allocator keeps freed
// memory in quarantine (256 MB by default), so its RSS says nothing about growth. The memory
// bounds are asserted by the normal build's run of the same tests.
#if defined(__SANITIZE_ADDRESS__)
inline constexpr bool kRssIsMeaningful = false;
#else
inline constexpr bool kRssIsMeaningful = true;
#endif

namespace nightsky::test {

using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

inline std::string bin(const std::string& name) {
  return std::string(NIGHTSKY_BIN_DIR) + "/" + name;
}

/// Polls `pred` every 20 ms until it holds or `timeout` passes. The timeout is a failure bound
/// (generous: the suite runs on busy machines), never the condition a test measures.
inline bool wait_until(const std::function<bool()>& pred, std::chrono::milliseconds timeout) {
  const auto end = Clock::now() + timeout;
  while (Clock::now() < end) {
    if (pred()) return true;
    std::this_thread::sleep_for(20ms);
  }
  return pred();
}

/// A child process; stdout through a pipe (read_line), stderr to a file.
class Child {
 public:
  Child() = default;
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;
  ~Child() { kill_and_wait(SIGKILL); }

  bool start(const std::vector<std::string>& argv, const std::string& stderr_path,
             const std::vector<std::string>& extra_env = {}) {
    // A Child started again forgets the process before: without this, the exit status kept from
    // it made wait_exit() and signal() act on the old process, and the new one outlived the test.
    reset();
    int out[2];
    if (::pipe2(out, O_CLOEXEC) != 0) return false;
    pid_ = ::fork();
    if (pid_ < 0) return false;
    if (pid_ == 0) {
      ::dup2(out[1], 1);
      const int err = ::open(stderr_path.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
      if (err >= 0) ::dup2(err, 2);
      for (const auto& e : extra_env) ::putenv(const_cast<char*>(e.c_str()));
      std::vector<char*> args;
      for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
      args.push_back(nullptr);
      ::execv(args[0], args.data());
      ::_exit(127);
    }
    ::close(out[1]);
    out_fd_ = out[0];
    return true;
  }

  /// One line of the child's stdout, waiting at most `timeout`.
  std::optional<std::string> read_line(std::chrono::milliseconds timeout) {
    const auto end = Clock::now() + timeout;
    for (;;) {
      if (const auto nl = buf_.find('\n'); nl != std::string::npos) {
        std::string line = buf_.substr(0, nl);
        buf_.erase(0, nl + 1);
        return line;
      }
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(end - Clock::now());
      if (left.count() <= 0) return std::nullopt;
      pollfd p{out_fd_, POLLIN, 0};
      if (::poll(&p, 1, static_cast<int>(left.count())) <= 0) continue;
      char tmp[512];
      const ssize_t n = ::read(out_fd_, tmp, sizeof tmp);
      if (n <= 0) return std::nullopt;
      buf_.append(tmp, static_cast<std::size_t>(n));
    }
  }

  /// Kills (SIGKILL) and forgets the process, so start() can be called again.
  void reset() {
    kill_and_wait(SIGKILL);
    pid_ = -1;
    exited_ = false;
    status_ = 0;
    buf_.clear();
  }

  pid_t pid() const { return pid_; }
  bool running() {
    if (pid_ <= 0 || exited_) return false;
    int st = 0;
    if (::waitpid(pid_, &st, WNOHANG) == pid_) {
      exited_ = true;
      status_ = st;
      return false;
    }
    return true;
  }
  /// Waits for exit at most `timeout`; the exit code, or nullopt (still running / signalled).
  std::optional<int> wait_exit(std::chrono::milliseconds timeout) {
    wait_until([&] { return !running(); }, timeout);
    if (!exited_ || !WIFEXITED(status_)) return std::nullopt;
    return WEXITSTATUS(status_);
  }
  void signal(int sig) {
    if (pid_ > 0 && !exited_) ::kill(pid_, sig);
  }
  void kill_and_wait(int sig) {
    if (pid_ > 0 && running()) {
      ::kill(pid_, sig);
      wait_until([&] { return !running(); }, 5000ms);
    }
    if (out_fd_ >= 0) ::close(out_fd_);
    out_fd_ = -1;
  }

 private:
  pid_t pid_ = -1;
  int out_fd_ = -1;
  std::string buf_;
  bool exited_ = false;
  int status_ = 0;
};

/// The session directory the state directory's `current` link points at, or empty.
inline std::string current_target(const std::string& state) {
  std::error_code ec;
  const auto p = std::filesystem::canonical(state + "/current", ec);
  return ec ? std::string{} : p.string();
}

/// `text` parsed as JSON, or null when it is not JSON.
inline nlohmann::json parse_or_null(const std::string& text) {
  auto j = nlohmann::json::parse(text, nullptr, false);
  return j.is_discarded() ? nlohmann::json() : j;
}

/// A blocking client connection to the control socket at `socket_path`, or -1.
inline int connect_control(const std::string& socket_path) {
  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return -1;
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  std::strncpy(addr.sun_path, socket_path.c_str(), sizeof addr.sun_path - 1);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
    ::close(fd);
    return -1;
  }
  return fd;
}

/// One request on the control socket; the first reply line parsed, or nullopt.
inline std::optional<nlohmann::json> control_request(const std::string& socket_path,
                                                     const std::string& line,
                                                     std::chrono::milliseconds timeout = 30s) {
  const int fd = connect_control(socket_path);
  if (fd < 0) return std::nullopt;
  const std::string req = line + "\n";
  if (::send(fd, req.data(), req.size(), MSG_NOSIGNAL) != static_cast<ssize_t>(req.size())) {
    ::close(fd);
    return std::nullopt;
  }
  std::string buf;
  const auto end = Clock::now() + timeout;
  while (buf.find('\n') == std::string::npos && Clock::now() < end) {
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, 100) <= 0) continue;
    char tmp[65536];
    const ssize_t n = ::read(fd, tmp, sizeof tmp);
    if (n <= 0) break;
    buf.append(tmp, static_cast<std::size_t>(n));
  }
  ::close(fd);
  const auto nl = buf.find('\n');
  if (nl == std::string::npos) return std::nullopt;
  auto j = nlohmann::json::parse(buf.substr(0, nl), nullptr, false);
  if (j.is_discarded()) return std::nullopt;
  return j;
}

/// VmRSS of `pid` in KiB (0 when unreadable).
inline long vm_rss_kib(pid_t pid) {
  std::ifstream f("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(f, line)) {
    if (line.rfind("VmRSS:", 0) == 0) return std::strtol(line.c_str() + 6, nullptr, 10);
  }
  return 0;
}

/// Open descriptors of `pid`.
inline std::size_t fd_count(pid_t pid) {
  std::size_t n = 0;
  std::error_code ec;
  for (auto it = std::filesystem::directory_iterator("/proc/" + std::to_string(pid) + "/fd", ec);
       !ec && it != std::filesystem::directory_iterator(); ++it) {
    ++n;
  }
  return n;
}

/// The simulator plus a daemon on it, in `dir`. The device is the simulator's --link symlink.
struct DaemonRig {
  std::string dir;
  std::string link, state, socket, config;
  /// More `[daemon]` keys for write_config, one per line (e.g. "max_clients = 64\n"): TOML
  /// does not allow the table to be opened twice, so they cannot go in write_config's `extra`.
  std::string daemon_extra;
  Child sim, daemon;

  explicit DaemonRig(std::string d) : dir(std::move(d)) {
    link = dir + "/tty";
    state = dir + "/state";
    socket = dir + "/nightsky.sock";
    config = dir + "/nightsky.toml";
  }

  /// A config for tests: fast polling; the clock is not gated (a test VM is rarely synchronised).
  void write_config(double poll_s, double fsync_s = 1.0, double stats_s = 2.0,
                    const std::string& extra = {}) {
    std::ofstream f(config);
    f << "[acquisition]\npoll_interval_s = " << poll_s
      << "\nreply_timeout_s = " << std::min(1.0, poll_s * 0.9)
      << "\n[daemon]\nfsync_interval_s = " << fsync_s << "\nstats_interval_s = " << stats_s << "\n"
      << daemon_extra << "[clock]\nrequire_sync = false\nmax_error_s = 1000.0\n"
      << extra;
  }

  bool start_sim(const std::vector<std::string>& args) {
    std::vector<std::string> argv = {bin("nightsky-sim"), "pty", "--link", link};
    argv.insert(argv.end(), args.begin(), args.end());
    if (!sim.start(argv, dir + "/sim.log")) return false;
    return sim.read_line(120s).has_value();
  }

  bool start_daemon(const std::vector<std::string>& extra = {},
                    const std::vector<std::string>& env = {}) {
    std::vector<std::string> argv = {bin("nightskyd"), "--device", link,       "--state-dir", state,
                                     "--config",       config,     "--socket", socket};
    argv.insert(argv.end(), extra.begin(), extra.end());
    if (!daemon.start(argv, dir + "/daemon.log", env)) return false;
    return wait_until([&] { return control_request(socket, "status", 5s).has_value(); }, 120s);
  }

  std::optional<nlohmann::json> request(const std::string& line) {
    return control_request(socket, line);
  }
  std::uint64_t accepted() {
    auto s = request("status");
    return s ? (*s)["samples"]["accepted"].get<std::uint64_t>() : 0;
  }
  std::string daemon_log() const { return read_file(dir + "/daemon.log"); }
};

}  // namespace nightsky::test
