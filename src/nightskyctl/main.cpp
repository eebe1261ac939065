// nightskyctl: query a running nightskyd over its local control socket.
//   nightskyctl [--socket PATH] stats|status|watch|sessions|mark TEXT|new-session [--json]
#include <signal.h>
#include <unistd.h>
#include <cerrno>

#include <CLI/CLI.hpp>
#include <atomic>
#include <cstdlib>
#include <iostream>

#include "nightsky/control/control_client.hpp"
#include "nightsky/core/exit_codes.hpp"

using namespace nightsky;

namespace {
// Set from the signal handler: a lock-free atomic is async-signal-safe.
std::atomic<bool> g_stop{false};
static_assert(std::atomic<bool>::is_always_lock_free);
extern "C" void on_signal(int) {
  g_stop.store(true);
}
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"nightskyctl: query a running nightskyd"};
  app.require_subcommand(1);
  app.fallthrough();  // --socket / --json also after the command
  std::string socket;
  ctl::CtlRequest req;
  double timeout_s = 5.0;
  app.add_option("--socket", socket,
                 "control socket (default $NIGHTSKY_SOCKET, else the one under /run/nightsky)");
  app.add_flag("--json", req.json, "print the raw JSON replies");
  app.add_option("--timeout-s", timeout_s, "connect and reply timeout (watch: first reply only)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  auto* stats = app.add_subcommand("stats", "the stats document as a table");
  auto* status = app.add_subcommand(
      "status", "a short summary: device, link, clock, session, samples, figures (--json: all)");
  auto* watch = app.add_subcommand("watch", "one line per second until interrupted");
  auto* mark = app.add_subcommand("mark", "annotate the capture and the summary");
  std::vector<std::string> words;
  mark->add_option("text", words, "annotation text")->required();
  auto* fresh = app.add_subcommand("new-session", "start a new session (daemon's uid or root)");
  auto* nights = app.add_subcommand("sessions", "the nights under the state directory");
  add_version_flag(app, "nightskyctl");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return nightsky::command_line_exit(app, e, "nightskyctl");
  }

  if (stats->parsed()) req.command = ControlCommand::stats;
  if (status->parsed()) req.command = ControlCommand::status;
  if (watch->parsed()) req.command = ControlCommand::watch;
  if (fresh->parsed()) req.command = ControlCommand::new_session;
  if (nights->parsed()) req.command = ControlCommand::sessions;
  if (mark->parsed()) {
    req.command = ControlCommand::mark;
    for (const auto& w : words) req.text += (req.text.empty() ? "" : " ") + w;
  }
  req.timeout = std::chrono::milliseconds(static_cast<long>(timeout_s * 1000.0));

  const auto path = ctl::find_control_socket(socket, std::getenv("NIGHTSKY_SOCKET"));
  if (!path) {
    std::cerr << "nightskyctl: " << path.error() << "\n";
    // Several daemons run and the command line must choose one, or none runs.
    return path.error().rfind("several", 0) == 0 ? kExitUsage : kExitNoInput;
  }
  auto fd = ctl::connect_unix(*path, req.timeout);
  if (!fd) {
    std::cerr << "nightskyctl: " << fd.error() << "\n";
    // No socket file: no daemon there (66). A socket nobody answers on, or one this user may
    // not reach (the socket's mode, or a directory it cannot search: also EACCES), is an I/O
    // error (74), whichever of the two refuses (docs/exit-codes.md).
    const bool missing =
        ::access(path->c_str(), F_OK) != 0 && (errno == ENOENT || errno == ENOTDIR);
    return missing ? kExitNoInput : kExitIoErr;
  }
  // Ctrl-C ends a watch cleanly (the refreshing line gets its newline).
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  const int rc =
      ctl::run_request(fd->get(), req, std::cout, std::cerr, ::isatty(STDOUT_FILENO) == 1, &g_stop);
  return rc == 0 ? kExitOk : kExitIoErr;
}
