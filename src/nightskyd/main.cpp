// nightskyd: live acquisition from the ST-16RT2. Flags -> config -> Daemon.
#include <signal.h>

#include <cstdio>
#include <iostream>
#include <sstream>
#include <string>
#include <variant>

#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include "nightsky/config/config.hpp"
#include "nightsky/core/exit_codes.hpp"
#include "nightsky/core/safe_output.hpp"
#include "nightsky/daemon/daemon.hpp"
#include "nightsky/daemon/journal_log.hpp"
#include "nightsky/daemon/serial_port.hpp"

namespace {

/// A start-up failure (usage, configuration, output, ports): every line at error priority when
/// stderr is the journal ("<3>", sd-daemon(3)), so that `journalctl -p err` shows why a start
/// failed; plain lines on a terminal or in a file.
void startup_failure(const std::string& text) {
  const bool journal = nightsky::stderr_is_journal();
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) std::cerr << (journal ? "<3>" : "") << line << "\n";
  std::cerr.flush();
}

/// The command line.
struct Args {
  std::string device, state_dir, config_file, socket;
  bool new_session = false, list = false, verbose = false;
};

void add_options(CLI::App& app, Args& a) {
  app.add_option("--device", a.device, "serial device (e.g. /dev/serial/by-id/...)");
  app.add_option("--state-dir", a.state_dir, "state directory (sessions, lock)");
  app.add_option("--config", a.config_file, "TOML configuration file")->check(CLI::ExistingFile);
  app.add_option("--socket", a.socket, "control socket path");
  app.add_flag("--new-session", a.new_session, "start a new session instead of resuming");
  app.add_flag("--list-ports", a.list, "list serial ports and exit");
  app.add_flag("-v,--verbose", a.verbose, "debug logging");
  nightsky::add_version_flag(app, "nightskyd");
}

/// --list-ports: one line per serial port on stdout.
int list_ports() {
  auto ports = nightsky::list_ports();
  if (!ports) {
    startup_failure("nightskyd: " + ports.error().message);
    return nightsky::kExitIoErr;
  }
  for (const auto& p : ports.value()) std::cout << nightsky::describe(p) << "\n";
  return nightsky::kExitOk;
}

/// The configuration file, the flags over it, validated; the daemon's options, or the exit
/// status of a start-up failure (already reported).
std::variant<nightsky::DaemonOptions, int> daemon_options(const Args& a) {
  nightsky::DaemonOptions opts;
  try {
    if (!a.config_file.empty()) opts.config = nightsky::load_config_file(a.config_file);
    if (!a.device.empty()) opts.config.acquisition.device = a.device;
    if (!a.state_dir.empty()) opts.config.daemon.state_dir = a.state_dir;
    nightsky::validate_config(opts.config);
  } catch (const nightsky::ConfigError& e) {
    std::string text = "nightskyd: configuration errors:";
    for (const auto& p : e.problems()) text += "\n  " + p;
    startup_failure(text);
    return nightsky::kExitConfig;
  } catch (const std::exception& e) {
    startup_failure(std::string("nightskyd: ") + e.what());
    return nightsky::kExitConfig;
  }
  if (opts.config.acquisition.device.empty()) {
    startup_failure("nightskyd: no device: give --device PATH (or acquisition.device)");
    return nightsky::kExitUsage;
  }
  // Checked before any session is made: the textfile is outside the state directory, so it
  // follows the safe-output rule (a FIFO, device or directory is refused; docs/monitoring.md).
  if (const std::string& prom = opts.config.exports.prometheus_textfile; !prom.empty()) {
    if (auto t = nightsky::resolve_output(prom); !t) {
      startup_failure("nightskyd: export.prometheus_textfile: " + t.error().message);
      return nightsky::kExitCantCreate;
    }
  }
  opts.socket_path = nightsky::daemon_socket_path(a.socket, opts.config);
  opts.new_session = a.new_session;
  return opts;
}

int run_daemon(nightsky::DaemonOptions opts) {
  ::signal(SIGPIPE, SIG_IGN);  // sockets use MSG_NOSIGNAL; this is belt and braces
  auto d = nightsky::Daemon::create(std::move(opts));
  if (!d) {
    spdlog::error("cannot start: {}", d.error().message);
    return d.error().code;
  }
  return d.value()->run() == 0 ? nightsky::kExitOk : nightsky::kExitIoErr;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"nightskyd: polls the star tracker, captures the link, publishes figures"};
  Args args;
  add_options(app, args);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    std::ostringstream err;
    const int rc = nightsky::command_line_exit(app, e, "nightskyd", std::cout, err);
    startup_failure(err.str());
    return rc;
  }
  // Logs go to stderr, with "<N>" priorities and no timestamp when that is the journal
  // (journal_log.hpp); stdout is for --list-ports.
  nightsky::setup_daemon_logging("nightskyd",
                                 args.verbose ? spdlog::level::debug : spdlog::level::info);
  if (args.list) return list_ports();
  auto opts = daemon_options(args);
  if (const int* rc = std::get_if<int>(&opts)) return *rc;
  return run_daemon(std::move(std::get<nightsky::DaemonOptions>(opts)));
}
