// Writes a simulated night as a capture (capture-format.md), exactly as nightskyd would have
// recorded it from a real tracker: INIT and PING at start-up, then COMBINATION requests at the
// configured rate, each answered after a latency, the reply bytes split into reads the way a
// USB-serial adapter delivers them. Deterministic for a seed.
#pragma once

#include "nightsky/sim/layer.hpp"

#include <cstdint>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "nightsky/capture/capture_writer.hpp"
#include "nightsky/protocol/protocol_config.hpp"
#include "nightsky/sim/responder.hpp"
#include "nightsky/sim/sky_model.hpp"

namespace nightsky::sim {

struct GeneratorConfig {
  SkyConfig sky;
  FaultModel faults;
  TrackerVariant variant;  ///< which reading of the public sources the tracker follows
  nsp::ProtocolConfig protocol;
  UtcNs start{1797620400000000000};  ///< 2026-12-18T19:00:00Z
  double duration_s = 3600.0;
  double rate_hz = 2.0;
  double reply_latency_s = 0.15;  ///< request -> first reply byte
  bool split_reads = true;        ///< deliver replies in random read-sized pieces
  bool telemetry = false;         ///< select hardware telemetry (detector temperature)
  /// The PING reply's identification, as bytes (not necessarily UTF-8: a tracker may send any).
  std::string ident = "ST-16RT2 nightsky-sim 1.0";
  /// A long gap: no COMBINATION requests from gap_start_s (after start) for gap_s seconds
  /// (clouds, a host stall). 0: none.
  double gap_start_s = 0.0;
  double gap_s = 0.0;
  /// The POSIX instant of the 0h UTC that follows an inserted leap second inside the night (e.g.
  /// 2017-01-01T00:00:00Z), if any: requests are made at true instants, and the host's tag of one
  /// made during 23:59:60 repeats 23:59:59 (Linux's CLOCK_REALTIME); every later tag is 1 s behind
  /// the true elapsed time (as tests/support/sim_night.hpp's NightPlan).
  std::optional<UtcNs> leap_midnight;
  /// Non-empty: a session event with this id opens the capture (as nightskyd writes it), so
  /// that several captures can be one session (a night split over files, for campaign tests).
  std::string session_id;
};

struct GeneratorResult {
  std::uint64_t records = 0;
  InjectedCounts injected;
  nlohmann::json truth;  ///< the sidecar: truth, configuration and injected counts
};

/// Writes the capture to `path` and returns the truth; throws std::runtime_error when the file
/// cannot be written. `path` follows core/safe_output.hpp: "-" is standard output, a symlink is
/// followed, a FIFO, device or directory is refused, a file is replaced atomically.
GeneratorResult generate_capture(const GeneratorConfig& cfg, const std::string& path);

}  // namespace nightsky::sim
