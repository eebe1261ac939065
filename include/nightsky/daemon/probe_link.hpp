// nightsky-probe's side of the link (issue 20): opens the port like nightskyd (the same lock),
// sends INIT, waits, PINGs, finds the GO flags the tracker ACKs (the configured ones, then
// 0x0B, COSMOS's agent, on a NACK) and polls COMBINATION for a while, one request in flight,
// recording every byte as nightskyd does (a capture: the probe's run is replayable). Replies are
// waited for under every candidate image base at once, so a tracker read with the wrong base
// costs no timeout. The judgement is pipeline/reading_probe's; this only talks.
#pragma once

#include "nightsky/daemon/layer.hpp"

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "nightsky/capture/capture_record.hpp"
#include "nightsky/config/config.hpp"
#include "nightsky/core/io_error.hpp"

namespace nightsky {

struct ProbeLinkOptions {
  double duration_s = 300.0;        ///< polling time after the start-up
  double poll_interval_s = 0.5;     ///< COMBINATION period
  double reply_timeout_s = 1.0;     ///< per request
  std::string capture_path;         ///< where every byte goes (empty: kept in memory only)
  std::vector<int> image_bases;     ///< candidates waited on besides the configured one
  std::uint8_t go_fallback = 0x0B;  ///< tried when the configured GO flags are NACKed
};

struct GoAttempt {
  std::uint8_t flags = 0;
  std::string outcome;  ///< "ack", "nack", "timeout", "crc"
};

struct ProbeLinkResult {
  std::optional<IoError> open_error;  ///< the port could not be opened
  std::optional<IoError> capture_error;
  std::string device_description;
  bool init_answered = false;
  bool ping_answered = false;
  std::string ident;
  std::vector<GoAttempt> go_attempts;
  std::optional<std::uint8_t> go_acked;
  std::uint64_t polls = 0;
  std::uint64_t answered = 0;          ///< polls closed by a reply (solution or NACK)
  std::vector<double> latencies_s;     ///< request written -> reply complete, answered polls
  std::vector<CaptureRecord> records;  ///< everything written to the capture, in order
};

/// Runs the probe's session on cfg.acquisition.device. Stops early on SIGINT/SIGTERM (set by the
/// caller's handler through `stop`).
ProbeLinkResult run_probe_link(const Config& cfg, const ProbeLinkOptions& opt,
                               const volatile bool* stop = nullptr);

}  // namespace nightsky
