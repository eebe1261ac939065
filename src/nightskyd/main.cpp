// nightskyd: live acquisition from the ST-16RT2. Flags -> config -> Daemon.
#include <signal.h>

#include <cstdio>
#include <iostream>
#include <string>

#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include "nightsky/config/config.hpp"
#include "nightsky/core/exit_codes.hpp"
#include "nightsky/core/safe_output.hpp"
#include "nightsky/daemon/daemon.hpp"
#include "nightsky/daemon/journal_log.hpp"
#include "nightsky/daemon/serial_port.hpp"

int main(int argc, char** argv) {
  CLI::App app{"nightskyd: polls the star tracker, captures the link, publishes figures"};
  std::string device, state_dir, config_file, socket;
  bool new_session = false, list = false, verbose = false;
  app.add_option("--device", device, "serial device (e.g. /dev/serial/by-id/...)");
  app.add_option("--state-dir", state_dir, "state directory (sessions, lock)");
  app.add_option("--config", config_file, "TOML configuration file")->check(CLI::ExistingFile);
  app.add_option("--socket", socket, "control socket path");
  app.add_flag("--new-session", new_session, "start a new session instead of resuming");
  app.add_flag("--list-ports", list, "list serial ports and exit");
  app.add_flag("-v,--verbose", verbose, "debug logging");
  nightsky::add_version_flag(app, "nightskyd");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return nightsky::command_line_exit(app, e, "nightskyd");
  }
  // Logs go to stderr, with "<N>" priorities and no timestamp when that is the journal
  // (journal_log.hpp); stdout is for --list-ports.
  nightsky::setup_daemon_logging("nightskyd", verbose ? spdlog::level::debug : spdlog::level::info);

  if (list) {
    auto ports = nightsky::list_ports();
    if (!ports) {
      std::cerr << "nightskyd: " << ports.error().message << "\n";
      return nightsky::kExitIoErr;
    }
    for (const auto& p : ports.value()) std::cout << nightsky::describe(p) << "\n";
    return 0;
  }

  nightsky::DaemonOptions opts;
  try {
    if (!config_file.empty()) opts.config = nightsky::load_config_file(config_file);
    if (!device.empty()) opts.config.acquisition.device = device;
    if (!state_dir.empty()) opts.config.daemon.state_dir = state_dir;
    nightsky::validate_config(opts.config);
  } catch (const nightsky::ConfigError& e) {
    std::cerr << "nightskyd: configuration errors:\n";
    for (const auto& p : e.problems()) std::cerr << "  " << p << "\n";
    return nightsky::kExitConfig;
  } catch (const std::exception& e) {
    std::cerr << "nightskyd: " << e.what() << "\n";
    return nightsky::kExitConfig;
  }
  if (opts.config.acquisition.device.empty()) {
    std::cerr << "nightskyd: no device: give --device PATH (or acquisition.device)\n";
    return nightsky::kExitUsage;
  }
  // Checked before any session is made: the textfile is outside the state directory, so it
  // follows the safe-output rule (a FIFO, device or directory is refused; docs/monitoring.md).
  if (const std::string& prom = opts.config.exports.prometheus_textfile; !prom.empty()) {
    if (auto t = nightsky::resolve_output(prom); !t) {
      std::cerr << "nightskyd: export.prometheus_textfile: " << t.error().message << "\n";
      return nightsky::kExitCantCreate;
    }
  }
  opts.socket_path = nightsky::daemon_socket_path(socket, opts.config);
  opts.new_session = new_session;

  ::signal(SIGPIPE, SIG_IGN);  // sockets use MSG_NOSIGNAL; this is belt and braces
  auto d = nightsky::Daemon::create(std::move(opts));
  if (!d) {
    spdlog::error("cannot start: {}", d.error().message);
    return d.error().code;
  }
  return d.value()->run() == 0 ? nightsky::kExitOk : nightsky::kExitIoErr;
}
