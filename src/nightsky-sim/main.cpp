// nightsky-sim: a simulated ST-16RT2. `nightsky-sim capture -o night.cap` writes a simulated night
// as a capture with a JSON sidecar of the injected truth; `nightsky-sim pty` serves the protocol
// live on a pseudo-terminal.
#include <CLI/CLI.hpp>
#include <initializer_list>
#include <iostream>

#include "nightsky/core/exit_codes.hpp"
#include "nightsky/core/json_text.hpp"
#include "nightsky/core/safe_output.hpp"
#include "nightsky/sim/capture_generator.hpp"
#include "nightsky/sim/mount_model.hpp"
#include "nightsky/sim/pty_sim.hpp"
#include "nightsky/sim/sim_options.hpp"

using namespace nightsky;

namespace {

/// The command line: the model's options (both subcommands) and each subcommand's own.
struct Args {
  sim::SimOptions opt;
  CLI::App* cap = nullptr;
  std::string out, truth;
  sim::MountOptions mount_opt;
  CLI::App* pty = nullptr;
  sim::PtyOptions pty_opt;
  sim::MountOptions pty_mount;
  std::string pty_truth;
};

void add_capture_command(CLI::App& app, Args& a) {
  a.cap = app.add_subcommand("capture", "write a simulated night as a capture file");
  CLI::App& cap = *a.cap;
  cap.add_option("-o,--out", a.out, "capture file to write (- for standard output)")->required();
  cap.add_option("--truth", a.truth,
                 "JSON sidecar with the injected truth (default OUT.truth.json; none with -o -)");
  cap.add_option("--duration-s", a.opt.gen.duration_s, "length of the night")
      ->capture_default_str();
  cap.add_flag("!--no-split-reads", a.opt.gen.split_reads, "deliver each reply in one read");
  cap.add_option("--session-id", a.opt.gen.session_id,
                 "open the capture with a session event of this id (captures with one id are "
                 "one night of a campaign)");
  sim::add_model_options(cap, a.opt);
  sim::add_mount_options(cap, a.mount_opt);
}

void add_pty_command(CLI::App& app, Args& a) {
  a.pty = app.add_subcommand("pty", "serve the protocol live on a pseudo-terminal");
  CLI::App& pty = *a.pty;
  sim::add_pty_options(pty, a.pty_opt);
  sim::add_model_options(pty, a.opt);
  sim::add_mount_options(pty, a.pty_mount, true);
  pty.add_option("--truth", a.pty_truth,
                 "with --trackers: write the mount's truth (own and common, over the answered "
                 "requests) to FILE at a clean stop");
}

/// `capture` of one tracker: the night and its truth sidecar.
int write_capture(Args& a) {
  try {
    const auto res = sim::generate_capture(a.opt.gen, a.out);
    if (!a.truth.empty()) {
      if (auto w = write_output(a.truth, json_text(res.truth, 2) + "\n"); !w) {
        std::cerr << "nightsky-sim: " << w.error().message << "\n";
        return kExitCantCreate;
      }
    }
    std::cerr << "nightsky-sim: wrote " << (a.out == "-" ? "standard output" : a.out) << " ("
              << res.records << " records, " << res.injected.requests << " samples)"
              << (a.truth.empty() ? std::string() : " and " + a.truth) << "\n";
  } catch (const std::exception& e) {
    // What can fail here is writing the capture.
    std::cerr << "nightsky-sim: " << e.what() << "\n";
    return kExitCantCreate;
  }
  return kExitOk;
}

/// `nightsky-sim capture`: the outputs checked, then one tracker's night or a mount's.
int capture_command(Args& a) {
  if (!(a.opt.gen.duration_s > 0.0)) {
    std::cerr << "nightsky-sim: --duration-s must be positive\n";
    return kExitUsage;
  }
  if (a.truth.empty() && a.out != "-") a.truth = a.out + ".truth.json";
  if (a.out == "-" && a.truth == "-") {
    std::cerr << "nightsky-sim: -o - and --truth - would both write to standard output\n";
    return kExitUsage;
  }
  // Both outputs are checked before the night is simulated (core/safe_output.hpp).
  for (const std::string& path : {a.out, a.truth}) {
    if (path.empty()) continue;
    if (auto t = resolve_output(path); !t) {
      std::cerr << "nightsky-sim: " << t.error().message << "\n";
      return kExitCantCreate;
    }
  }
  if (a.mount_opt.trackers == 1) {
    for (const std::string& name : sim::given_mount_options(*a.cap)) {
      std::cerr << "nightsky-sim: " << name << " needs --trackers N (N >= 2)\n";
      return kExitUsage;
    }
  }
  if (a.mount_opt.trackers > 1) {
    try {
      return sim::run_mount_capture(a.opt, a.mount_opt, a.out, a.truth);
    } catch (const CLI::ValidationError& e) {
      std::cerr << "nightsky-sim: " << e.what() << "\n";
      return kExitUsage;
    }
  }
  return write_capture(a);
}

/// Whether one of `names` was given to `pty`; the first such is refused with `why`.
bool refuse_given(const CLI::App& pty, std::initializer_list<const char*> names, const char* why) {
  for (const char* name : names) {
    if (pty.count(name) > 0) {
      std::cerr << "nightsky-sim pty: " << name << why << "\n";
      return true;
    }
  }
  return false;
}

/// `nightsky-sim pty`: one tracker on one pty, or a mount of several.
int pty_command(Args& a) {
  // The capture generator's time line: a live night's time tags are the host's clock, so these
  // would be silently ignored.
  if (refuse_given(*a.pty, {"--start", "--leap-midnight", "--gap-start-s", "--gap-s"},
                   " is an option of `nightsky-sim capture` (a live night is timed by the "
                   "host's clock)"))
    return kExitUsage;
  if (a.pty_mount.trackers == 1) {
    std::vector<std::string> given = sim::given_mount_options(*a.pty);
    if (a.pty->count("--truth") > 0) given.emplace_back("--truth");
    for (const std::string& name : given) {
      std::cerr << "nightsky-sim pty: " << name << " needs --trackers N (N >= 2)\n";
      return kExitUsage;
    }
    return sim::run_pty_sim(a.opt, a.pty_opt);
  }
  // The link faults are one tracker's (one pty that hangs up, stalls or sends garbage).
  if (refuse_given(*a.pty,
                   {"--hangup-after", "--hangup-after-requests", "--return-after",
                    "--return-on-usr1", "--garbage-after", "--garbage-bytes", "--stall-after",
                    "--stall-after-requests", "--stall-s", "--stall-requests"},
                   " is a link fault of one tracker, not offered with --trackers N"))
    return kExitUsage;
  try {
    return sim::run_mount_pty_sim(a.opt, a.pty_opt, a.pty_mount, a.pty_truth);
  } catch (const CLI::ValidationError& e) {
    std::cerr << "nightsky-sim pty: " << e.what() << "\n";
    return kExitUsage;
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"nightsky-sim: a simulated Sinclair ST-16RT2 star tracker"};
  app.require_subcommand(1);
  Args args;
  add_capture_command(app, args);
  add_pty_command(app, args);
  add_version_flag(app, "nightsky-sim");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return nightsky::command_line_exit(app, e, "nightsky-sim");
  }
  try {
    sim::finish_model_options(args.opt);
  } catch (const CLI::ValidationError& e) {
    std::cerr << "nightsky-sim: " << e.what() << "\n";
    return kExitUsage;
  }
  if (args.cap->parsed()) return capture_command(args);
  if (args.pty->parsed()) return pty_command(args);
  return kExitUsage;
}
