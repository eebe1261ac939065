// The exit status of every nightsky program: one table, from sysexits(3), so that a script or
// systemd (RestartPreventExitStatus= in nightsky@.service) can tell a mistyped command line or a
// broken configuration, which no retry fixes, from a missing device or an I/O error, which may
// go away. docs/exit-codes.md and the EXIT STATUS section of each man page list the same table.
#pragma once

#include "nightsky/core/layer.hpp"

#include <array>
#include <iostream>
#include <string>
#include <string_view>

namespace nightsky {

/// Unscoped so that a main can `return kExitUsage;`.
enum ExitCode : int {
  kExitOk = 0,            ///< success
  kExitFailed = 1,        ///< the program ran to the end and the measured result is a failure
  kExitUsage = 64,        ///< EX_USAGE: the command line is wrong
  kExitDataErr = 65,      ///< EX_DATAERR: an input file is malformed
  kExitNoInput = 66,      ///< EX_NOINPUT: an input file (or device, or socket) does not exist
  kExitUnavailable = 69,  ///< EX_UNAVAILABLE: nothing answers (nightsky-probe: no tracker)
  kExitCantCreate = 73,   ///< EX_CANTCREAT: an output file cannot be created or written
  kExitIoErr = 74,        ///< EX_IOERR: an I/O error on a device, socket or file in use
  kExitTempFail = 75,     ///< EX_TEMPFAIL: not decided yet, try again (nightsky-probe: longer)
  kExitConfig = 78,       ///< EX_CONFIG: the configuration file is invalid
};

struct ExitCodeInfo {
  ExitCode code;
  std::string_view name;     ///< the sysexits.h name, or EXIT_SUCCESS / EXIT_FAILURE
  std::string_view meaning;  ///< one line, as in the man pages
};

inline constexpr std::array<ExitCodeInfo, 10> kExitCodes = {{
    {kExitOk, "EXIT_SUCCESS", "success"},
    {kExitFailed, "EXIT_FAILURE", "the measured result is a failure"},
    {kExitUsage, "EX_USAGE", "command line usage error"},
    {kExitDataErr, "EX_DATAERR", "an input file is malformed"},
    {kExitNoInput, "EX_NOINPUT", "an input file, device or socket does not exist"},
    {kExitUnavailable, "EX_UNAVAILABLE", "nothing answers (no tracker on the port)"},
    {kExitCantCreate, "EX_CANTCREAT", "an output file cannot be created"},
    {kExitIoErr, "EX_IOERR", "I/O error"},
    {kExitTempFail, "EX_TEMPFAIL", "not decided yet: run again, longer"},
    {kExitConfig, "EX_CONFIG", "configuration error"},
}};

/// `--version`: prints "<program> <version>" and exits 0. A template so that core does not
/// depend on CLI11: it is instantiated in the programs, which do.
template <class App>
void add_version_flag(App& app, std::string_view program) {
  app.set_version_flag("--version", std::string(program) + " " + NIGHTSKY_VERSION);
}

/// The exit status for a command line CLI11 rejected, after printing CLI11's message
/// (`app.exit`) to `err` (help and version to `out`). CLI11 reports --help and --version as
/// errors of status 0, and its usage errors with statuses of its own (105, 106, 109, ...); here
/// every usage error is 64, except an input file named on the command line that does not exist
/// (CLI::ExistingFile, ExistingPath), which is 66 like a file that disappears later. The help
/// names the program by `program`, not by the path it was started with. A program with
/// subcommands names them when none (or an unknown word) was given, because CLI11's own message
/// does not; an unknown option before any command is named (CLI11 would only say that a
/// subcommand is required).
template <class App, class Error>
int command_line_exit(App& app, const Error& e, std::string_view program,
                      std::ostream& out = std::cout, std::ostream& err = std::cerr) {
  app.name(std::string(program));
  const auto all = app.get_subcommands([](const auto*) { return true; });
  const auto rest = app.remaining();
  const bool no_command = !all.empty() && app.get_subcommands().empty();
  if (no_command && !rest.empty() && rest.front().size() > 1 && rest.front()[0] == '-' &&
      e.get_exit_code() != 0) {
    err << program << ": unknown option '" << rest.front() << "'\n"
        << "Run with --help for more information.\n";
  } else if (app.exit(e, out, err) == 0) {
    return kExitOk;
  }
  const std::string_view what = e.what();
  // The texts of CLI11's ExistingFile and ExistingPath validators.
  if (what.find("File does not exist: ") != std::string_view::npos ||
      what.find("Path does not exist: ") != std::string_view::npos ||
      what.find("File is actually a directory: ") != std::string_view::npos)
    return kExitNoInput;
  if (no_command) {
    err << program << ": ";
    if (!rest.empty() && !rest.front().empty() && rest.front()[0] != '-')
      err << "unknown command '" << rest.front() << "'; ";
    err << "the commands are:";
    for (const auto* sub : all) err << " " << sub->get_name();
    err << "\n";
  }
  return kExitUsage;
}

}  // namespace nightsky
