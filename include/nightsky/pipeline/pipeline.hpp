// The one path from link bytes to figures, for live acquisition and replay alike:
//   capture record (tx/rx bytes, ev events) -> LinkTracker -> outcome -> validity, convention,
//   clock gate -> Estimator.
// nightskyd feeds each record to the pipeline as it appends it to the capture; nightsky-replay
// feeds the records it reads back. Same records, same order, same figures.
#pragma once

#include "nightsky/pipeline/layer.hpp"

#include <deque>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "nightsky/capture/capture_event.hpp"
#include "nightsky/capture/capture_record.hpp"
#include "nightsky/estimator/estimator.hpp"
#include "nightsky/pipeline/mark_log.hpp"
#include "nightsky/pipeline/pipeline_config.hpp"
#include "nightsky/protocol/link_tracker.hpp"

namespace nightsky {

/// One sample with its final decision (for CSV export, the report, `watch`). Samples reach the
/// hook in request order, each once, after the estimator has decided them (samples waiting for
/// the start-up consensus are held back until it is reached).
struct SampleEvent {
  UtcNs t;                            ///< time tag
  std::optional<Rejection> rejected;  ///< link/validity/clock/outlier reason; nullopt: accepted
  std::optional<Mat3> C_body_gcrs;    ///< when the quaternion was valid
  std::optional<nsp::TrackerSolution> solution;
  /// When the sample reached the estimator (valid, clock ok): the sample in Earth-fixed axes and
  /// its error about the frame it was judged against (SampleDecision).
  std::optional<Observation> obs;
  std::optional<Vec3> error_rad;
};

/// The last sample the estimator decided (for `watch` and status).
struct LastDecision {
  UtcNs t;
  bool accepted = false;
  Vec3 error_rad = Vec3::Zero();
};

/// One clock segment of the night: the samples between two clock steps (`clock_step` events,
/// docs/method.md "Clock steps"). Each has its own estimator, so no sample is judged against a
/// frame built in another time base.
struct ClockSegmentInfo {
  std::size_t index = 0;
  std::optional<double> step_before_s;  ///< the step that began it (nullopt: the first)
  std::optional<UtcNs> began_t;         ///< time tag of that step's record
  /// Its figures (the stats document's `clock_segments.segments[]` entry), frozen when it ended;
  /// empty for the current segment (computed when asked).
  nlohmann::json frozen;
  std::uint64_t accepted = 0;
};

/// Counters of the clock-discipline events seen in the capture.
struct ClockSummary {
  std::uint64_t events = 0;
  std::optional<ClockState> last;
  double worst_esterror_s = 0.0;
  std::uint64_t unsynchronised_events = 0;
};

class Pipeline {
 public:
  enum class Source { replay, live };
  using SampleHook = std::function<void(const SampleEvent&)>;

  Pipeline(const PipelineConfig& cfg, Source source);
  Pipeline(const Pipeline&) = delete;
  Pipeline& operator=(const Pipeline&) = delete;

  /// Feeds one record; `ev` records carry clock states, marks and link resets.
  void on_record(const CaptureRecord& r);
  /// End of one stream (end of a capture file, device closed): closes the pending request.
  void end_stream();
  /// End of all the data (replay): samples still awaiting the start-up consensus are decided
  /// (Estimator::finish) and reach the hook.
  void finish();

  void set_sample_hook(SampleHook hook) { hook_ = std::move(hook); }

  /// The stats document (stats-json.md), computed now.
  nlohmann::json stats_json() const;
  /// The headline segment's figures (the whole night when the clock never stepped).
  EstimatorSummary summary(Estimator::Scope scope = Estimator::Scope::all) const {
    return estimator().summary(scope);
  }

  /// The headline segment's estimator: the clock segment with the most accepted samples (the
  /// earlier on a tie); the only one when the clock never stepped.
  const Estimator& estimator() const {
    return best_ && best_->accepted() >= current_->accepted() ? *best_ : *current_;
  }
  /// The estimator of the clock segment being recorded (the latest).
  const Estimator& current_estimator() const { return *current_; }
  /// The headline segment's number (its ClockSegmentInfo::index: 0 before the first step).
  std::size_t headline_segment() const;
  /// Every clock segment so far, oldest first (at most kMaxListedSegments kept: the first and
  /// the latest ones; segments_dropped() counts the others).
  const std::deque<ClockSegmentInfo>& segments() const { return segments_; }
  std::uint64_t segments_dropped() const { return segments_dropped_; }
  std::uint64_t clock_steps() const { return clock_steps_; }
  /// The stats document's `clock_segments` block (only meaningful after a step).
  nlohmann::json clock_segments_json() const;
  static constexpr std::size_t kMaxListedSegments = 64;
  const nsp::LinkCounters& link() const { return link_.counters(); }
  /// A request is waiting for its reply (nightskyd's request engine: one request in flight).
  bool request_pending() const { return link_.request_pending(); }
  const std::string& ident() const { return ident_; }
  const ClockSummary& clock() const { return clock_; }
  /// The newest kMaxMarks marks, oldest first.
  const std::deque<Mark>& marks() const { return marks_.kept(); }
  const MarkLog& mark_log() const { return marks_; }
  std::uint64_t link_resets() const { return link_resets_; }
  std::uint64_t records() const { return records_; }
  std::uint64_t bad_events() const { return bad_events_; }
  std::optional<UtcNs> last_record_t() const { return last_t_; }
  const std::optional<LastDecision>& last_decision() const { return last_decision_; }
  const PipelineConfig& config() const { return cfg_; }
  void set_config_provenance(ConfigProvenance p) { provenance_ = std::move(p); }
  const ConfigProvenance& config_provenance() const { return provenance_; }

 private:
  void on_outcome(const nsp::LinkOutcome& o);
  void on_event(UtcNs t, const std::string& text);
  void on_decision(const SampleDecision& d);
  /// A `clock_step` event: the current segment ends (its start-up samples decided, its figures
  /// frozen) and a new one begins.
  void begin_segment(UtcNs t, double step_s);
  std::unique_ptr<Estimator> make_estimator();
  nlohmann::json segment_json(const Estimator& e, const ClockSegmentInfo& info) const;
  void emit(SampleEvent ev, bool awaits_decision);
  bool clock_ok_now() const;

  PipelineConfig cfg_;
  ConfigProvenance provenance_;
  Source source_;
  std::unique_ptr<Estimator> current_;  ///< the segment being recorded
  /// The finished segment with the most accepted samples (the headline while it has at least as
  /// many as current_), replaced only by a finished segment with more.
  std::unique_ptr<Estimator> best_;
  std::size_t best_index_ = 0;
  std::deque<ClockSegmentInfo> segments_;
  std::uint64_t segments_dropped_ = 0;
  std::uint64_t clock_steps_ = 0;
  std::size_t pending_segment_ = 0;  ///< segment index at the tx of the pending request
  nsp::LinkTracker link_;
  SampleHook hook_;
  /// Samples not yet given to the hook, in request order (only while a hook is set): those with
  /// `awaiting` wait for the estimator's decision, the others for the ones before them.
  struct Held {
    SampleEvent ev;
    bool awaiting = false;
  };
  std::deque<Held> held_;
  std::optional<LastDecision> last_decision_;
  std::string ident_;
  ClockSummary clock_;
  bool pending_clock_ok_ = true;  ///< clock verdict at the tx of the pending request
  MarkLog marks_;
  std::uint64_t link_resets_ = 0;
  /// No byte since the last reset: an end of the file right after the daemon's `link closed`
  /// (a clean stop) is the same reset, not a second one (so live and replay count alike).
  bool link_idle_since_reset_ = false;
  std::uint64_t records_ = 0;
  std::uint64_t bad_events_ = 0;
  std::optional<UtcNs> last_t_;
};

}  // namespace nightsky
