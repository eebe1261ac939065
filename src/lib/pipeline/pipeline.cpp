#include "nightsky/pipeline/pipeline.hpp"

#include "nightsky/pipeline/sample_screen.hpp"
#include "nightsky/pipeline/stats_json.hpp"

#include <cmath>

#include "nightsky/core/rotation.hpp"
#include "nightsky/core/units.hpp"
#include "nightsky/core/utf8.hpp"
#include "nightsky/protocol/temperature.hpp"

namespace nightsky {

Pipeline::Pipeline(const PipelineConfig& cfg, Source source)
    : cfg_(cfg),
      source_(source),
      estimator_(cfg.estimator, cfg.earth),
      link_(cfg.tracker.protocol, [this](const nsp::LinkOutcome& o) { on_outcome(o); }) {
  estimator_.set_decision_sink([this](const SampleDecision& d) { on_decision(d); });
}

bool Pipeline::clock_ok_now() const {
  // Before any clock event (a capture from the simulator or another tool) the time tags are
  // taken as they are; nightskyd writes its first clock event before its first request.
  if (!clock_.last) return true;
  return clock_ok(*clock_.last, cfg_.clock);
}

void Pipeline::on_record(const CaptureRecord& r) {
  ++records_;
  const UtcNs t{r.t_ns};
  last_t_ = t;
  switch (r.dir) {
    case CaptureRecord::Dir::tx:
      link_idle_since_reset_ = false;
      // Outcomes emitted inside on_tx close the *previous* request: they keep its clock verdict.
      link_.on_tx(t, r.bytes);
      pending_clock_ok_ = clock_ok_now();
      break;
    case CaptureRecord::Dir::rx:
      link_idle_since_reset_ = false;
      link_.on_rx(t, r.bytes);
      break;
    case CaptureRecord::Dir::ev:
      on_event(t, r.text);
      break;
    case CaptureRecord::Dir::other:
      break;
  }
}

void Pipeline::end_stream() {
  link_.finish();
  if (link_idle_since_reset_) return;
  link_idle_since_reset_ = true;
  ++link_resets_;
}

void Pipeline::finish() {
  estimator_.finish();
}

void Pipeline::on_event(UtcNs t, const std::string& text) {
  auto parsed = parse_event(text);
  if (!parsed) {
    ++bad_events_;
    return;
  }
  if (const auto* c = std::get_if<ClockEvent>(&parsed.value())) {
    clock_.last = c->clock;
    ++clock_.events;
    clock_.worst_esterror_s = std::max(clock_.worst_esterror_s, c->clock.esterror_s);
    if (!c->clock.synchronised) ++clock_.unsynchronised_events;
  } else if (auto* m = std::get_if<MarkEvent>(&parsed.value())) {
    marks_.add(t, m->text);
  } else if (const auto* l = std::get_if<LinkEvent>(&parsed.value())) {
    // The daemon closed the port (device lost, stop): the same reset happens in replay.
    if (l->state == LinkEvent::State::closed) end_stream();
  }
}

void Pipeline::emit(SampleEvent ev, bool awaits_decision) {
  if (!hook_) return;
  if (held_.empty() && !awaits_decision) {
    hook_(ev);
    return;
  }
  held_.push_back({std::move(ev), awaits_decision});
}

void Pipeline::on_decision(const SampleDecision& d) {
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

void Pipeline::on_outcome(const nsp::LinkOutcome& o) {
  using Kind = nsp::LinkOutcome::Kind;
  if (o.kind == Kind::ping_reply) {
    // The tracker's bytes as they came (any bytes: a flipped bit, another firmware); the stats
    // document and status carry text, so ill-formed UTF-8 becomes U+FFFD here, at the boundary.
    ident_ = sanitize_utf8(o.ident);
    return;
  }
  if (o.kind == Kind::init_reply) return;
  SampleEvent ev;
  ev.t = o.t_request;
  if (o.kind == Kind::rejected) {
    ev.rejected = o.reason;
  } else {
    ev.solution = o.solution;
    ev.rejected = screen_solution(o.solution, cfg_.tracker, pending_clock_ok_, ev.C_body_gcrs);
  }
  if (ev.rejected) {
    estimator_.reject(*ev.rejected);
    emit(std::move(ev), false);
  } else {
    const UtcNs t = ev.t;
    const Mat3 C = *ev.C_body_gcrs;
    std::optional<double> temp_degC;
    if (ev.solution && ev.solution->hw)
      temp_degC =
          nsp::detector_temp_degC(cfg_.tracker.detector_temp, ev.solution->hw->detector_temp_raw);
    emit(std::move(ev), true);  // held before add(): the decision may come from inside it
    estimator_.add(t, C, temp_degC);
  }
}

nlohmann::json Pipeline::stats_json() const {
  return make_stats_json(estimator_.summary(), *this, source_ == Source::live ? "live" : "replay");
}

}  // namespace nightsky
