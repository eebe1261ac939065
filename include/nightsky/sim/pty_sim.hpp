// `nightsky-sim pty`: the simulated ST-16RT2 served live on a pseudo-terminal,
// for the daemon's end-to-end tests and for trying nightskyd without hardware. The replies come
// from the same TrackerResponder as the capture generator (same truth, noise and fault model);
// the attitude is computed for CLOCK_REALTIME at the moment each request arrives. Link-level
// faults that a capture cannot express live here, on a time line from start-up or counted in
// requests: a hang-up and a return behind the same symlink, a garbage burst, a stall.
#pragma once

#include "nightsky/sim/layer.hpp"

#include <cstddef>
#include <optional>
#include <string>

#include "nightsky/sim/mount_model.hpp"
#include "nightsky/sim/sim_options.hpp"

namespace nightsky::sim {

// The hang-up and the stall can also be placed by the host's requests instead of the clock
// (--hangup-after-requests, --stall-after-requests, --stall-requests) and the return by a signal
// (--return-on-usr1): a test then waits on events only, however busy the machine is.
struct PtyOptions {
  std::string link;                      ///< symlink to the slave, repointed after a return
  double duration_s = 0.0;               ///< run time; 0 = until SIGTERM/SIGINT
  double reply_delay_ms = 30.0;          ///< request -> reply (capped below half the period)
  std::optional<double> hangup_after_s;  ///< close the master this long after start
  /// Answer this many requests; the next one is met with the hang-up (so every reply before it
  /// has been sent, and read by a host that waits for its replies).
  std::optional<std::size_t> hangup_after_requests;
  std::optional<double> return_after_s;   ///< a new pty this long after the hang-up
  bool return_on_usr1 = false;            ///< a new pty when SIGUSR1 arrives after the hang-up
  std::optional<double> garbage_after_s;  ///< start of the garbage burst
  std::size_t garbage_bytes = 0;          ///< burst length (random bytes, never FEND)
  std::optional<double> stall_after_s;    ///< start of the stall (requests read, not answered)
  std::optional<std::size_t> stall_after_requests;  ///< or: once this many were answered
  std::optional<double> stall_s;                    ///< stall length
  std::optional<std::size_t> stall_requests;        ///< or: the stall ends after ignoring this many
};

/// Adds --link, --duration-s, --reply-delay-ms, --hangup-after, --hangup-after-requests,
/// --return-after, --return-on-usr1, --garbage-after, --garbage-bytes, --stall-after,
/// --stall-after-requests, --stall-s, --stall-requests to `app`. Combinations that make no sense
/// (a stall length without a start, a return without a hang-up) are usage errors at parse time.
void add_pty_options(CLI::App& app, PtyOptions& o);

/// Runs the simulator until the duration ends or SIGTERM/SIGINT arrives. Makes --link, then prints
/// each slave path as a line on stdout (the first line at start-up, one more per return), logs
/// fault events to stderr. Returns the process exit code (0 on a clean stop, 74 when the pty
/// cannot be made, 73 when the link cannot; docs/exit-codes.md).
int run_pty_sim(const SimOptions& opt, const PtyOptions& pty);

/// `nightsky-sim pty --trackers N` (N >= 2): one simulated mount served on N pseudo-terminals by
/// one process, tracker k (1..N) with its own mounting, noise and seed and all of them moved by
/// the common mount motion and the host clock's rate error (make_mount_config, the model of
/// `nightsky-sim capture --trackers N`), evaluated at each request's true arrival time, so that
/// the common part is the same for every tracker at the same instant; its epoch is the start-up.
/// Prints the N slave paths, one a line in tracker order; with --link L makes L.1 ... L.N
/// (tracker_capture_path). The link faults (hang-up, garbage, stall) are one tracker's and are
/// not offered here (the caller refuses them). At a clean stop writes the mount's truth
/// (nightsky-sim-mount/1, as capture --trackers writes it, over the answered requests) to
/// `truth_path` when it is not empty. Exit codes as run_pty_sim; 73 also when the truth cannot
/// be written (checked before any pty is opened).
int run_mount_pty_sim(const SimOptions& opt, const PtyOptions& pty, const MountOptions& mount,
                      const std::string& truth_path);

}  // namespace nightsky::sim
