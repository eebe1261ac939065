#include "nightsky/pipeline/pipeline.hpp"

#include "nightsky/pipeline/stats_json.hpp"

#include <cmath>

#include "nightsky/core/rotation.hpp"
#include "nightsky/core/units.hpp"
#include "nightsky/core/utf8.hpp"

namespace nightsky {

Pipeline::Pipeline(const PipelineConfig& cfg, Source source)
    : back_(cfg, source), front_(back_.config(), *this) {
  back_.read_link_from(&front_.link());
}

void Pipeline::on_record(const CaptureRecord& r) {
  front_.on_record(r);
}

void Pipeline::end_stream() {
  front_.end_stream();
}

void Pipeline::on_sample(SampleEvent&& ev) {
  if (observer_) observer_->on_screened(ev.t, ev.rejected);
  back_.on_sample(std::move(ev));
}

void Pipeline::on_clock_step(UtcNs t, double step_s) {
  back_.on_clock_step(t, step_s);
  if (observer_) observer_->on_clock_step(step_s);
}

PipelineBack::PipelineBack(const PipelineConfig& cfg, Source source)
    : cfg_(cfg), source_(source), current_(make_estimator()) {
  segments_.push_back(ClockSegmentInfo{});
}

std::unique_ptr<Estimator> PipelineBack::make_estimator() {
  auto e = std::make_unique<Estimator>(cfg_.estimator, cfg_.earth);
  e->set_decision_sink([this](const SampleDecision& d) { on_decision(d); });
  return e;
}

std::size_t PipelineBack::headline_segment() const {
  return best_ && best_->accepted() >= current_->accepted() ? best_index_ : clock_steps_;
}

void PipelineBack::begin_segment(UtcNs t, double step_s) {
  // The segment's samples still awaiting the start-up consensus are decided now, in their own
  // time base, as a capture ending here would decide them.
  current_->finish();
  ClockSegmentInfo& done = segments_.back();
  done.accepted = current_->accepted();
  done.frozen = segment(*current_, done);
  // Keep the finished segment with the most samples (the earlier on a tie) while the headline
  // may be it; memory holds two estimators whatever the number of steps.
  if (!best_ || current_->accepted() > best_->accepted()) {
    best_ = std::move(current_);
    best_index_ = clock_steps_;
  }
  ++clock_steps_;
  current_ = make_estimator();
  ClockSegmentInfo next;
  next.index = clock_steps_;
  next.step_before_s = step_s;
  next.began_t = t;
  segments_.push_back(std::move(next));
  if (segments_.size() > kMaxListedSegments) {
    // The first segment and the latest ones stay listed.
    segments_.erase(segments_.begin() + 1);
    ++segments_dropped_;
  }
}

void PipelineBack::finish() {
  current_->finish();
}

void PipelineBack::on_clock_step(UtcNs t, double step_s) {
  begin_segment(t, step_s);
}

void PipelineBack::on_clock(const ClockState& c) {
  clock_.last = c;
  ++clock_.events;
  clock_.worst_esterror_s = std::max(clock_.worst_esterror_s, c.esterror_s);
  if (!c.synchronised) ++clock_.unsynchronised_events;
}

void PipelineBack::on_mark(UtcNs t, const std::string& text) {
  marks_.add(t, text);
}

void PipelineBack::on_ident(const std::string& raw) {
  // The tracker's bytes as they came (any bytes: a flipped bit, another firmware); the stats
  // document and status carry text, so ill-formed UTF-8 becomes U+FFFD here, at the boundary.
  ident_ = sanitize_utf8(raw);
}

void PipelineBack::emit(SampleEvent ev, bool awaits_decision) {
  if (!hook_) return;
  if (held_.empty() && !awaits_decision) {
    hook_(ev);
    return;
  }
  held_.push_back({std::move(ev), awaits_decision});
}

void PipelineBack::on_decision(const SampleDecision& d) {
  last_decision_ = LastDecision{d.obs->t, d.accepted, d.error_rad};
  if (!hook_) return;
  // Decisions come in the order the samples were added: the first one still awaiting is this.
  for (Held& h : held_) {
    if (!h.awaiting) continue;
    h.awaiting = false;
    h.ev.obs = *d.obs;
    h.ev.error_rad = d.error_rad;
    if (!d.accepted) h.ev.rejected = Rejection::outlier;
    break;
  }
  while (!held_.empty() && !held_.front().awaiting) {
    hook_(held_.front().ev);
    held_.pop_front();
  }
}

void PipelineBack::on_sample(SampleEvent&& ev) {
  if (ev.rejected) {
    current_->reject(*ev.rejected);
    emit(std::move(ev), false);
  } else {
    const UtcNs t = ev.t;
    const Mat3 C = *ev.C_body_gcrs;
    const std::optional<double> temp_degC = ev.detector_temp_degC;  // the front's conversion
    emit(std::move(ev), true);  // held before add(): the decision may come from inside it
    current_->add(t, C, temp_degC);
  }
}

StatsSnapshot PipelineBack::stats_snapshot() const {
  StatsSnapshot s = make_stats_snapshot(estimator().summary(), *this,
                                        source_ == Source::live ? "live" : "replay");
  if (clock_steps_ > 0) s.clock_segments = clock_segments();
  return s;
}

nlohmann::json PipelineBack::stats_json() const {
  auto j =
      make_stats_json(estimator().summary(), *this, source_ == Source::live ? "live" : "replay");
  // Only after a step: a night without one keeps the document it always had.
  if (clock_steps_ > 0) j["clock_segments"] = to_json(clock_segments());
  return j;
}

StatsClockSegment PipelineBack::segment(const Estimator& e, const ClockSegmentInfo& info) const {
  return make_segment(e.summary(Estimator::Scope::without_windows), *this, info);
}

StatsClockSegments PipelineBack::clock_segments() const {
  StatsClockSegments c;
  c.steps = clock_steps_;
  c.headline = headline_segment();
  c.headline_rule = "most accepted samples (the earlier on a tie)";
  for (const ClockSegmentInfo& s : segments_) {
    c.segments.push_back(s.frozen ? *s.frozen : segment(*current_, s));
  }
  c.segments_not_listed = segments_dropped_;
  return c;
}

}  // namespace nightsky
