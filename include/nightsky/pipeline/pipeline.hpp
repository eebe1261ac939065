// The one path from link bytes to figures, for live acquisition and replay alike:
//   capture record (tx/rx bytes, ev events) -> front (pipeline_front.hpp: LinkTracker ->
//   outcome -> validity, convention, clock gate; typed events) -> back (pipeline_back.hpp:
//   Estimator, counters, marks, the stats document). This class composes the two.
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
#include "nightsky/pipeline/pipeline_back.hpp"
#include "nightsky/pipeline/pipeline_config.hpp"
#include "nightsky/pipeline/pipeline_front.hpp"
#include "nightsky/protocol/link_tracker.hpp"

namespace nightsky {

/// Watches the front of a Pipeline (a test's, or any composer's), called synchronously from
/// inside Pipeline::on_record / end_stream, in record order.
class FrontObserver {
 public:
  virtual ~FrontObserver() = default;
  /// A sample closed (request order); `rejected`: the front's reason (link, invalid, clock),
  /// nullopt: it reached the estimator (which may still reject it as an outlier).
  virtual void on_screened(UtcNs t, const std::optional<Rejection>& rejected) = 0;
  /// A `clock_step` event.
  virtual void on_clock_step(double step_s) = 0;
};

/// The front and the back composed: records in, figures out, in one thread.
class Pipeline : private FrontSink {
 public:
  using Source = PipelineBack::Source;
  using SampleHook = PipelineBack::SampleHook;

  Pipeline(const PipelineConfig& cfg, Source source);
  Pipeline(const Pipeline&) = delete;
  Pipeline& operator=(const Pipeline&) = delete;

  /// Feeds one record; `ev` records carry clock states, marks and link resets.
  void on_record(const CaptureRecord& r);
  /// End of one stream (end of a capture file, device closed): closes the pending request.
  void end_stream();
  /// End of all the data (replay): samples still awaiting the start-up consensus are decided
  /// (Estimator::finish) and reach the hook.
  void finish() { back_.finish(); }

  void set_sample_hook(SampleHook hook) { back_.set_sample_hook(std::move(hook)); }
  /// The observer of the front's events (nullptr: none). It must outlive its use here.
  void set_front_observer(FrontObserver* o) { observer_ = o; }
  /// The front (a look-ahead copies it: PipelineFront's copy constructor).
  const PipelineFront& front() const { return front_; }
  /// The back (the figures and the counters of the stats document).
  const PipelineBack& back() const { return back_; }

  /// The stats document (stats-json.md), computed now.
  nlohmann::json stats_json() const { return back_.stats_json(); }
  /// The same as C++ values (PipelineBack::stats_snapshot).
  StatsSnapshot stats_snapshot() const { return back_.stats_snapshot(); }
  /// The headline segment's figures (the whole night when the clock never stepped).
  EstimatorSummary summary(Estimator::Scope scope = Estimator::Scope::all) const {
    return back_.summary(scope);
  }
  /// The headline segment's estimator (PipelineBack::estimator).
  const Estimator& estimator() const { return back_.estimator(); }
  /// The estimator of the clock segment being recorded (the latest).
  const Estimator& current_estimator() const { return back_.current_estimator(); }
  std::size_t headline_segment() const { return back_.headline_segment(); }
  const std::deque<ClockSegmentInfo>& segments() const { return back_.segments(); }
  std::uint64_t segments_dropped() const { return back_.segments_dropped(); }
  std::uint64_t clock_steps() const { return back_.clock_steps(); }
  static constexpr std::size_t kMaxListedSegments = PipelineBack::kMaxListedSegments;
  const nsp::LinkCounters& link() const { return front_.link(); }
  /// A request is waiting for its reply (nightskyd's request engine: one request in flight).
  bool request_pending() const { return front_.request_pending(); }
  const std::string& ident() const { return back_.ident(); }
  const ClockSummary& clock() const { return back_.clock(); }
  /// The newest kMaxMarks marks, oldest first.
  const std::deque<Mark>& marks() const { return back_.marks(); }
  const MarkLog& mark_log() const { return back_.mark_log(); }
  std::uint64_t link_resets() const { return back_.link_resets(); }
  const std::optional<LastDecision>& last_decision() const { return back_.last_decision(); }
  const PipelineConfig& config() const { return back_.config(); }
  void set_config_provenance(ConfigProvenance p) { back_.set_config_provenance(std::move(p)); }
  const ConfigProvenance& config_provenance() const { return back_.config_provenance(); }

 private:
  // FrontSink: the front's events, to the observer and the back.
  void on_sample(SampleEvent&& ev) override;
  void on_ident(const std::string& raw) override { back_.on_ident(raw); }
  void on_clock(const ClockState& clock) override { back_.on_clock(clock); }
  void on_clock_step(UtcNs t, double step_s) override;
  void on_mark(UtcNs t, const std::string& text) override { back_.on_mark(t, text); }
  void on_link_reset() override { back_.on_link_reset(); }

  PipelineBack back_;
  FrontObserver* observer_ = nullptr;
  PipelineFront front_;
};

}  // namespace nightsky
