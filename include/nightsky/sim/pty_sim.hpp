// `nightsky-sim pty`: the simulated ST-16RT2 served live on a pseudo-terminal,
// for the daemon's end-to-end tests and for trying nightskyd without hardware. The replies come
// from the same TrackerResponder as the capture generator (same truth, noise and fault model);
// the attitude is computed for CLOCK_REALTIME at the moment each request arrives. Link-level
// faults that a capture cannot express live here, on a time line from start-up: a hang-up and a
// return behind the same symlink, a garbage burst, a stall.
#pragma once

#include "nightsky/sim/layer.hpp"

#include <CLI/CLI.hpp>
#include <cstddef>
#include <optional>
#include <string>

#include "nightsky/sim/sim_options.hpp"

namespace nightsky::sim {

struct PtyOptions {
  std::string link;                       ///< symlink to the slave, repointed after a return
  double duration_s = 0.0;                ///< run time; 0 = until SIGTERM/SIGINT
  double reply_delay_ms = 30.0;           ///< request -> reply (capped below half the period)
  std::optional<double> hangup_after_s;   ///< close the master this long after start
  std::optional<double> return_after_s;   ///< a new pty this long after the hang-up
  std::optional<double> garbage_after_s;  ///< start of the garbage burst
  std::size_t garbage_bytes = 0;          ///< burst length (random bytes, never FEND)
  std::optional<double> stall_after_s;    ///< start of the stall (requests read, not answered)
  double stall_s = 0.0;                   ///< stall length
};

/// Adds --link, --duration-s, --reply-delay-ms, --hangup-after, --return-after, --garbage-after,
/// --garbage-bytes, --stall-after, --stall-s to `app`.
void add_pty_options(CLI::App& app, PtyOptions& o);

/// Runs the simulator until the duration ends or SIGTERM/SIGINT arrives. Makes --link, then prints
/// each slave path as a line on stdout (the first line at start-up, one more per return), logs
/// fault events to stderr. Returns the process exit code (0 on a clean stop, 1 when the pty or the
/// link cannot be made).
int run_pty_sim(const SimOptions& opt, const PtyOptions& pty);

}  // namespace nightsky::sim
