// The Pipeline's back: the front's typed events in (pipeline_front.hpp: FrontSink), figures out.
// The estimators (one per clock segment), the counters, the marks, the tracker's ident, the
// clock summary, the last decision, the sample hook and the stats document. It decodes nothing:
// the link counters it publishes are the front's, read by whoever composes the two (Pipeline:
// read_link_from(), the front beside it on the same thread) or handed to it (set_link():
// nightskyd's loop, with each stats request).
// nightsky-replay composes front and back in one Pipeline (pipeline.hpp); nightskyd keeps the
// front on its loop and the back on the stats builder's worker (daemon/stats_builder.hpp).
#pragma once

#include "nightsky/pipeline/layer.hpp"

#include <deque>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "nightsky/capture/capture_event.hpp"
#include "nightsky/estimator/estimator.hpp"
#include "nightsky/pipeline/mark_log.hpp"
#include "nightsky/pipeline/pipeline_config.hpp"
#include "nightsky/pipeline/pipeline_front.hpp"
#include "nightsky/protocol/link_tracker.hpp"
#include "nightsky/stats/stats_snapshot.hpp"

namespace nightsky {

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
  std::optional<StatsClockSegment> frozen;
  std::uint64_t accepted = 0;
};

/// Counters of the clock-discipline events seen in the capture.
struct ClockSummary {
  std::uint64_t events = 0;
  std::optional<ClockState> last;
  double worst_esterror_s = 0.0;
  std::uint64_t unsynchronised_events = 0;
};

class PipelineBack : public FrontSink {
 public:
  enum class Source { replay, live };
  using SampleHook = std::function<void(const SampleEvent&)>;

  PipelineBack(const PipelineConfig& cfg, Source source);
  PipelineBack(const PipelineBack&) = delete;
  PipelineBack& operator=(const PipelineBack&) = delete;

  // FrontSink: the front's events, in record order.
  void on_sample(SampleEvent&& ev) override;
  void on_ident(const std::string& raw) override;
  void on_clock(const ClockState& clock) override;
  void on_clock_step(UtcNs t, double step_s) override;
  void on_mark(UtcNs t, const std::string& text) override;
  void on_link_reset() override { ++link_resets_; }

  /// The front's link counters as of the events given so far (O(1): a copy).
  void set_link(const nsp::LinkCounters& l) { link_ = l; }
  /// From now on link() reads the front's counters where they are (`front` outlives this;
  /// the same thread): nothing is copied per record.
  void read_link_from(const nsp::LinkCounters* front) { link_from_ = front; }
  /// End of all the data (replay): samples still awaiting the start-up consensus are decided
  /// (Estimator::finish) and reach the hook.
  void finish();

  void set_sample_hook(SampleHook hook) { hook_ = std::move(hook); }

  /// The stats document (stats-json.md), computed now.
  nlohmann::json stats_json() const;
  /// The same document as C++ values (stats/stats_snapshot.hpp): to_json() of it is
  /// stats_json(). For readers in the same process (the report, the campaign).
  StatsSnapshot stats_snapshot() const;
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
  StatsClockSegments clock_segments() const;
  static constexpr std::size_t kMaxListedSegments = 64;
  /// The front's link counters (read_link_from(), else set_link()).
  const nsp::LinkCounters& link() const { return link_from_ ? *link_from_ : link_; }
  const std::string& ident() const { return ident_; }
  const ClockSummary& clock() const { return clock_; }
  /// The newest kMaxMarks marks, oldest first.
  const std::deque<Mark>& marks() const { return marks_.kept(); }
  const MarkLog& mark_log() const { return marks_; }
  std::uint64_t link_resets() const { return link_resets_; }
  const std::optional<LastDecision>& last_decision() const { return last_decision_; }
  const PipelineConfig& config() const { return cfg_; }
  void set_config_provenance(ConfigProvenance p) { provenance_ = std::move(p); }
  const ConfigProvenance& config_provenance() const { return provenance_; }

 private:
  void on_decision(const SampleDecision& d);
  /// A `clock_step` event: the current segment ends (its start-up samples decided, its figures
  /// frozen) and a new one begins.
  void begin_segment(UtcNs t, double step_s);
  std::unique_ptr<Estimator> make_estimator();
  StatsClockSegment segment(const Estimator& e, const ClockSegmentInfo& info) const;
  void emit(SampleEvent ev, bool awaits_decision);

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
  MarkLog marks_;
  nsp::LinkCounters link_;
  const nsp::LinkCounters* link_from_ = nullptr;
  std::uint64_t link_resets_ = 0;
};

}  // namespace nightsky
