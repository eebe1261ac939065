#include "nightsky/pipeline/pipeline_front.hpp"

#include "nightsky/core/rotation.hpp"
#include "nightsky/protocol/temperature.hpp"

namespace nightsky {

PipelineFront::PipelineFront(const PipelineConfig& cfg, FrontSink& sink)
    : tracker_(cfg.tracker),
      clock_cfg_(cfg.clock),
      sink_(&sink),
      link_(cfg.tracker.protocol, [this](const nsp::LinkOutcome& o) { on_outcome(o); }) {}

PipelineFront::PipelineFront(const PipelineFront& other, FrontSink& sink)
    : tracker_(other.tracker_),
      clock_cfg_(other.clock_cfg_),
      sink_(&sink),
      link_(other.link_, [this](const nsp::LinkOutcome& o) { on_outcome(o); }),
      clock_(other.clock_),
      pending_clock_ok_(other.pending_clock_ok_),
      steps_(other.steps_),
      pending_segment_(other.pending_segment_),
      link_idle_since_reset_(other.link_idle_since_reset_) {}

bool PipelineFront::clock_ok_now() const {
  // Before any clock event (a capture from the simulator or another tool) the time tags are
  // taken as they are; nightskyd writes its first clock event before its first request.
  if (!clock_) return true;
  return clock_ok(*clock_, clock_cfg_);
}

void PipelineFront::on_record(const CaptureRecord& r) {
  const UtcNs t{r.t_ns};
  switch (r.dir) {
    case CaptureRecord::Dir::tx:
      link_idle_since_reset_ = false;
      // Outcomes emitted inside on_tx close the *previous* request: they keep its clock verdict.
      link_.on_tx(t, r.bytes);
      pending_clock_ok_ = clock_ok_now();
      pending_segment_ = steps_;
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

void PipelineFront::end_stream() {
  link_.finish();
  if (link_idle_since_reset_) return;
  link_idle_since_reset_ = true;
  sink_->on_link_reset();
}

void PipelineFront::on_event(UtcNs t, const std::string& text) {
  auto parsed = parse_event(text);
  if (!parsed) return;  // an event this version does not know: nothing to decide
  if (const auto* st = std::get_if<ClockStepEvent>(&parsed.value())) {
    ++steps_;
    sink_->on_clock_step(t, st->step_s);
  } else if (const auto* c = std::get_if<ClockEvent>(&parsed.value())) {
    clock_ = c->clock;
    sink_->on_clock(c->clock);
  } else if (const auto* m = std::get_if<MarkEvent>(&parsed.value())) {
    sink_->on_mark(t, m->text);
  } else if (const auto* l = std::get_if<LinkEvent>(&parsed.value())) {
    // The daemon closed the port (device lost, stop): the same reset happens in replay.
    if (l->state == LinkEvent::State::closed) end_stream();
  }
}

void PipelineFront::on_outcome(const nsp::LinkOutcome& o) {
  using Kind = nsp::LinkOutcome::Kind;
  if (o.kind == Kind::ping_reply) {
    sink_->on_ident(o.ident);
    return;
  }
  if (o.kind == Kind::init_reply) return;
  SampleEvent ev;
  ev.t = o.t_request;
  if (o.kind == Kind::rejected) {
    ev.rejected = o.reason;
  } else {
    ev.solution = o.solution;
    if (o.solution.hw)
      ev.detector_temp_degC =
          nsp::detector_temp_degC(tracker_.detector_temp, o.solution.hw->detector_temp_raw);
    const std::uint32_t mask = tracker_.protocol.valid_mask;
    ev.C_body_gcrs = tracker_to_C_body_gcrs(o.solution.q_raw, tracker_.convention);
    if ((o.solution.return_code & mask) != mask || !ev.C_body_gcrs) {
      ev.rejected = Rejection::invalid;
    } else if (!pending_clock_ok_) {
      ev.rejected = Rejection::clock;
    } else if (pending_segment_ != steps_) {
      // A request sent before a clock step and answered after it: its time tag is of the old
      // time base, the segment it belonged to has ended (one sample per step).
      ev.rejected = Rejection::clock;
    }
  }
  sink_->on_sample(std::move(ev));
}

}  // namespace nightsky
