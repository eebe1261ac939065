// nightskyctl: query a running nightskyd over its local control socket.
//   nightskyctl [--socket PATH] stats|status|watch|sessions|mark TEXT|new-session [--json]
#include <signal.h>
#include <unistd.h>
#include <cerrno>

#include <CLI/CLI.hpp>
#include <atomic>
#include <cstdlib>
#include <iostream>
#include <string>
#include <utility>
#include <variant>
#include <vector>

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

/// The command line: the options into `req` and `socket`, one subcommand a command.
struct Args {
  std::string socket;
  ctl::CtlRequest req;
  double timeout_s = 5.0;
  std::vector<std::string> words;  ///< mark's text
  std::vector<std::pair<CLI::App*, ControlCommand>> commands;
};

void add_options(CLI::App& app, Args& a) {
  app.require_subcommand(1);
  app.fallthrough();  // --socket / --json also after the command
  app.add_option("--socket", a.socket,
                 "control socket (default $NIGHTSKY_SOCKET, else the one under /run/nightsky)");
  app.add_flag("--json", a.req.json, "print the raw JSON replies");
  app.add_option("--timeout-s", a.timeout_s, "connect and reply timeout (watch: first reply only)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  const auto command = [&](const char* name, const char* what, ControlCommand c) {
    CLI::App* sub = app.add_subcommand(name, what);
    a.commands.emplace_back(sub, c);
    return sub;
  };
  command("stats", "the stats document as a table", ControlCommand::stats);
  command("status", "a short summary: device, link, clock, session, samples, figures (--json: all)",
          ControlCommand::status);
  command("watch", "one line per second until interrupted", ControlCommand::watch);
  command("mark", "annotate the capture and the summary", ControlCommand::mark)
      ->add_option("text", a.words, "annotation text")
      ->required();
  command("new-session", "start a new session (daemon's uid or root)", ControlCommand::new_session);
  command("sessions", "the nights under the state directory", ControlCommand::sessions);
  add_version_flag(app, "nightskyctl");
}

/// The request the parsed command line asks for.
void finish_request(Args& a) {
  for (const auto& [sub, c] : a.commands) {
    if (sub->parsed()) a.req.command = c;
  }
  for (const auto& w : a.words) a.req.text += (a.req.text.empty() ? "" : " ") + w;
  a.req.timeout = std::chrono::milliseconds(static_cast<long>(a.timeout_s * 1000.0));
}

/// The daemon's socket, connected; or the exit status (the error reported).
std::variant<UniqueFd, int> connect_daemon(const Args& a) {
  const auto path = ctl::find_control_socket(a.socket, std::getenv("NIGHTSKY_SOCKET"));
  if (!path) {
    std::cerr << "nightskyctl: " << path.error() << "\n";
    // Several daemons run and the command line must choose one, or none runs.
    return path.error().rfind("several", 0) == 0 ? kExitUsage : kExitNoInput;
  }
  auto fd = ctl::connect_unix(*path, a.req.timeout);
  if (!fd) {
    std::cerr << "nightskyctl: " << fd.error() << "\n";
    // No socket file: no daemon there (66). A socket nobody answers on, or one this user may
    // not reach (the socket's mode, or a directory it cannot search: also EACCES), is an I/O
    // error (74), whichever of the two refuses (docs/exit-codes.md).
    const bool missing =
        ::access(path->c_str(), F_OK) != 0 && (errno == ENOENT || errno == ENOTDIR);
    return missing ? kExitNoInput : kExitIoErr;
  }
  return std::move(*fd);
}

/// Ctrl-C ends a watch cleanly (the refreshing line gets its newline).
void stop_on_interrupt() {
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"nightskyctl: query a running nightskyd"};
  Args args;
  add_options(app, args);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return nightsky::command_line_exit(app, e, "nightskyctl");
  }
  finish_request(args);
  auto fd = connect_daemon(args);
  if (const int* rc = std::get_if<int>(&fd)) return *rc;
  stop_on_interrupt();
  const int rc = ctl::run_request(std::get<UniqueFd>(fd).get(), args.req, std::cout, std::cerr,
                                  ::isatty(STDOUT_FILENO) == 1, &g_stop);
  return rc == 0 ? kExitOk : kExitIoErr;
}
