// The Pipeline's front: records in, typed events out, in record order. The only place a record
// is decoded: the LinkTracker (link bytes -> outcomes), parse_event (ev records), the quaternion
// conversion, the detector temperature's from counts, and the checks a sample passes before the
// estimator:
//   a complete reply (else crc / timeout / nack, from the LinkTracker), a valid return code and
//   a unit quaternion (else invalid), the clock rule at the request's tx (else clock), the same
//   clock segment at the reply as at the request (else clock: its tag is of the old time base).
// Its sink is the back (pipeline_back.hpp: the estimator and the counters of the stats
// document), directly or through a composer (Pipeline, nightskyd's loop). nightskyd's night
// boundary (daemon/night_boundary.hpp) observes the front's events and, while it holds a
// request back, looks ahead with a copy of it.
#pragma once

#include "nightsky/pipeline/layer.hpp"

#include <optional>
#include <string>

#include "nightsky/capture/capture_event.hpp"
#include "nightsky/capture/capture_record.hpp"
#include "nightsky/core/linalg.hpp"
#include "nightsky/core/rejection.hpp"
#include "nightsky/estimator/estimator.hpp"
#include "nightsky/pipeline/pipeline_config.hpp"
#include "nightsky/protocol/combination.hpp"
#include "nightsky/protocol/link_tracker.hpp"

namespace nightsky {

/// One sample with its final decision (for CSV export, the report, `watch`). Samples reach the
/// hook in request order, each once, after the estimator has decided them (samples waiting for
/// the start-up consensus are held back until it is reached). The front fills t, rejected (the
/// checks before the estimator), C_body_gcrs and solution; the back the rest.
struct SampleEvent {
  UtcNs t;                            ///< time tag
  std::optional<Rejection> rejected;  ///< link/validity/clock/outlier reason; nullopt: accepted
  std::optional<Mat3> C_body_gcrs;    ///< when the quaternion was valid
  std::optional<nsp::TrackerSolution> solution;
  /// The solution's detector temperature (hardware telemetry) converted from counts by
  /// [tracker.detector_temp_*]: the one conversion, which the estimator and the report both take.
  std::optional<double> detector_temp_degC;
  /// When the sample reached the estimator (valid, clock ok): the sample in Earth-fixed axes and
  /// its error about the frame it was judged against (SampleDecision).
  std::optional<Observation> obs;
  std::optional<Vec3> error_rad;
};

/// What the front produces, in record order, synchronously from inside on_record / end_stream.
class FrontSink {
 public:
  virtual ~FrontSink() = default;
  /// A sample request closed (request order). ev.rejected: why it cannot reach the estimator
  /// (nullopt: it reaches it).
  virtual void on_sample(SampleEvent&& ev) = 0;
  /// A PING reply: the tracker's identification, the bytes as they came.
  virtual void on_ident(const std::string& /*raw*/) {}
  virtual void on_clock(const ClockState& /*clock*/) {}
  /// A `clock_step` event: a new clock segment begins.
  virtual void on_clock_step(UtcNs /*t*/, double /*step_s*/) {}
  virtual void on_mark(UtcNs /*t*/, const std::string& /*text*/) {}
  /// The link was reset (end of a stream, `link closed`), counted once per reset.
  virtual void on_link_reset() {}
};

class PipelineFront {
 public:
  PipelineFront(const PipelineConfig& cfg, FrontSink& sink);
  /// A copy of `other`'s state giving its events to `sink` (a look-ahead: `other` is unchanged).
  PipelineFront(const PipelineFront& other, FrontSink& sink);
  PipelineFront(const PipelineFront&) = delete;
  PipelineFront& operator=(const PipelineFront&) = delete;

  void on_record(const CaptureRecord& r);
  /// End of one stream (end of a capture file, device closed): closes the pending request.
  void end_stream();

  const nsp::LinkCounters& link() const { return link_.counters(); }
  /// A request is waiting for its reply (nightskyd's request engine: one request in flight).
  bool request_pending() const { return link_.request_pending(); }

 private:
  void on_outcome(const nsp::LinkOutcome& o);
  void on_event(UtcNs t, const std::string& text);
  bool clock_ok_now() const;

  TrackerConfig tracker_;
  ClockConfig clock_cfg_;
  FrontSink* sink_;
  nsp::LinkTracker link_;
  std::optional<ClockState> clock_;    ///< the latest clock event
  bool pending_clock_ok_ = true;       ///< clock verdict at the tx of the pending request
  std::uint64_t steps_ = 0;            ///< clock steps seen
  std::uint64_t pending_segment_ = 0;  ///< steps_ at the tx of the pending request
  /// No byte since the last reset: an end of the file right after the daemon's `link closed`
  /// (a clean stop) is the same reset, not a second one (so live and replay count alike).
  bool link_idle_since_reset_ = false;
};

}  // namespace nightsky
