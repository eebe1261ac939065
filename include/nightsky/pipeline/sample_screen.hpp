// The checks a sample passes before it reaches the estimator, in one place for the Pipeline and
// for nightskyd's night boundary (daemon/night_boundary.hpp), which must know whether a reply
// will give the estimator a sample *before* that reply is written or fed anywhere:
//   a complete reply (else crc / timeout / nack, from the LinkTracker), a valid return code and
//   a unit quaternion (else invalid), the clock rule at the request's tx (else clock).
#pragma once

#include "nightsky/pipeline/layer.hpp"

#include <optional>
#include <vector>

#include "nightsky/capture/capture_event.hpp"
#include "nightsky/capture/capture_record.hpp"
#include "nightsky/core/linalg.hpp"
#include "nightsky/core/rejection.hpp"
#include "nightsky/pipeline/pipeline_config.hpp"
#include "nightsky/protocol/combination.hpp"
#include "nightsky/protocol/link_tracker.hpp"

namespace nightsky {

/// Why a solution the link delivered cannot reach the estimator (`invalid`: the return code
/// lacks valid_mask or the quaternion is not unit; `clock`: the clock rule failed at the
/// request's tx), nullopt when it can. `C_body_gcrs` is set whenever the quaternion is valid.
std::optional<Rejection> screen_solution(const nsp::TrackerSolution& s,
                                         const TrackerConfig& tracker, bool clock_ok_at_tx,
                                         std::optional<Mat3>& C_body_gcrs);

/// The Pipeline's front half alone (link tracker, clock events, screen_solution): fed the same
/// records in the same order, it closes the same requests with the same verdicts, and tells
/// whether a request is pending, at a tiny fraction of the Pipeline's cost (no estimator).
class SampleScreen {
 public:
  struct Closed {
    UtcNs t;              ///< the sample's time tag (tx + latency)
    bool usable = false;  ///< it would reach the estimator
  };

  explicit SampleScreen(const PipelineConfig& cfg);
  SampleScreen(const SampleScreen&) = delete;
  SampleScreen& operator=(const SampleScreen&) = delete;

  /// Feeds one record; closed() then holds the samples that record closed (usually 0 or 1).
  void on_record(const CaptureRecord& r);
  const std::vector<Closed>& closed() const { return closed_; }
  bool request_pending() const { return link_.request_pending(); }
  /// Whether the clock rule passes now (the latest clock event; none: it passes).
  bool clock_ok_now() const;

 private:
  void on_outcome(const nsp::LinkOutcome& o);

  TrackerConfig tracker_;
  ClockConfig clock_cfg_;
  nsp::LinkTracker link_;
  std::optional<ClockState> clock_;
  bool pending_clock_ok_ = true;
  std::vector<Closed> closed_;
};

}  // namespace nightsky
