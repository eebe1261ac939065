// nightsky-sim: a simulated ST-16RT2. `nightsky-sim capture -o night.cap` writes a simulated night
// as a capture with a JSON sidecar of the injected truth; `nightsky-sim pty` serves the protocol
// live on a pseudo-terminal.
#include <CLI/CLI.hpp>
#include <iostream>

#include "nightsky/core/exit_codes.hpp"
#include "nightsky/core/json_text.hpp"
#include "nightsky/core/safe_output.hpp"
#include "nightsky/sim/capture_generator.hpp"
#include "nightsky/sim/mount_model.hpp"
#include "nightsky/sim/pty_sim.hpp"
#include "nightsky/sim/sim_options.hpp"

using namespace nightsky;

int main(int argc, char** argv) {
  CLI::App app{"nightsky-sim: a simulated Sinclair ST-16RT2 star tracker"};
  app.require_subcommand(1);
  sim::SimOptions opt;

  auto* cap = app.add_subcommand("capture", "write a simulated night as a capture file");
  std::string out, truth;
  cap->add_option("-o,--out", out, "capture file to write (- for standard output)")->required();
  cap->add_option("--truth", truth,
                  "JSON sidecar with the injected truth (default OUT.truth.json; none with -o -)");
  cap->add_option("--duration-s", opt.gen.duration_s, "length of the night")->capture_default_str();
  cap->add_flag("!--no-split-reads", opt.gen.split_reads, "deliver each reply in one read");
  cap->add_option("--session-id", opt.gen.session_id,
                  "open the capture with a session event of this id (captures with one id are "
                  "one night of a campaign)");
  sim::add_model_options(*cap, opt);
  sim::MountOptions mount_opt;
  sim::add_mount_options(*cap, mount_opt);

  sim::PtyOptions pty_opt;
  auto* pty = app.add_subcommand("pty", "serve the protocol live on a pseudo-terminal");
  sim::add_pty_options(*pty, pty_opt);
  sim::add_model_options(*pty, opt);
  sim::MountOptions pty_mount;
  sim::add_mount_options(*pty, pty_mount, true);
  std::string pty_truth;
  pty->add_option("--truth", pty_truth,
                  "with --trackers: write the mount's truth (own and common, over the answered "
                  "requests) to FILE at a clean stop");
  add_version_flag(app, "nightsky-sim");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return nightsky::command_line_exit(app, e, "nightsky-sim");
  }
  try {
    sim::finish_model_options(opt);
  } catch (const CLI::ValidationError& e) {
    std::cerr << "nightsky-sim: " << e.what() << "\n";
    return kExitUsage;
  }
  if (cap->parsed()) {
    if (!(opt.gen.duration_s > 0.0)) {
      std::cerr << "nightsky-sim: --duration-s must be positive\n";
      return kExitUsage;
    }
    if (truth.empty() && out != "-") truth = out + ".truth.json";
    if (out == "-" && truth == "-") {
      std::cerr << "nightsky-sim: -o - and --truth - would both write to standard output\n";
      return kExitUsage;
    }
    // Both outputs are checked before the night is simulated (core/safe_output.hpp).
    for (const std::string& path : {out, truth}) {
      if (path.empty()) continue;
      if (auto t = resolve_output(path); !t) {
        std::cerr << "nightsky-sim: " << t.error().message << "\n";
        return kExitCantCreate;
      }
    }
    if (mount_opt.trackers == 1) {
      for (const std::string& name : sim::given_mount_options(*cap)) {
        std::cerr << "nightsky-sim: " << name << " needs --trackers N (N >= 2)\n";
        return kExitUsage;
      }
    }
    if (mount_opt.trackers > 1) {
      try {
        return sim::run_mount_capture(opt, mount_opt, out, truth);
      } catch (const CLI::ValidationError& e) {
        std::cerr << "nightsky-sim: " << e.what() << "\n";
        return kExitUsage;
      }
    }
    try {
      const auto res = sim::generate_capture(opt.gen, out);
      if (!truth.empty()) {
        if (auto w = write_output(truth, json_text(res.truth, 2) + "\n"); !w) {
          std::cerr << "nightsky-sim: " << w.error().message << "\n";
          return kExitCantCreate;
        }
      }
      std::cerr << "nightsky-sim: wrote " << (out == "-" ? "standard output" : out) << " ("
                << res.records << " records, " << res.injected.requests << " samples)"
                << (truth.empty() ? std::string() : " and " + truth) << "\n";
    } catch (const std::exception& e) {
      // What can fail here is writing the capture.
      std::cerr << "nightsky-sim: " << e.what() << "\n";
      return kExitCantCreate;
    }
    return kExitOk;
  }
  if (pty->parsed()) {
    // The capture generator's time line: a live night's time tags are the host's clock, so these
    // would be silently ignored.
    for (const char* name : {"--start", "--leap-midnight", "--gap-start-s", "--gap-s"}) {
      if (pty->count(name) > 0) {
        std::cerr << "nightsky-sim pty: " << name
                  << " is an option of `nightsky-sim capture` (a live night is timed by the "
                     "host's clock)\n";
        return kExitUsage;
      }
    }
    if (pty_mount.trackers == 1) {
      std::vector<std::string> given = sim::given_mount_options(*pty);
      if (pty->count("--truth") > 0) given.emplace_back("--truth");
      for (const std::string& name : given) {
        std::cerr << "nightsky-sim pty: " << name << " needs --trackers N (N >= 2)\n";
        return kExitUsage;
      }
      return sim::run_pty_sim(opt, pty_opt);
    }
    // The link faults are one tracker's (one pty that hangs up, stalls or sends garbage).
    for (const char* name :
         {"--hangup-after", "--hangup-after-requests", "--return-after", "--return-on-usr1",
          "--garbage-after", "--garbage-bytes", "--stall-after", "--stall-after-requests",
          "--stall-s", "--stall-requests"}) {
      if (pty->count(name) > 0) {
        std::cerr << "nightsky-sim pty: " << name
                  << " is a link fault of one tracker, not offered with --trackers N\n";
        return kExitUsage;
      }
    }
    try {
      return sim::run_mount_pty_sim(opt, pty_opt, pty_mount, pty_truth);
    } catch (const CLI::ValidationError& e) {
      std::cerr << "nightsky-sim pty: " << e.what() << "\n";
      return kExitUsage;
    }
  }
  return kExitUsage;
}
