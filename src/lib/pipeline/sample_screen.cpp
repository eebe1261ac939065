#include "nightsky/pipeline/sample_screen.hpp"

#include "nightsky/core/rotation.hpp"

namespace nightsky {

std::optional<Rejection> screen_solution(const nsp::TrackerSolution& s,
                                         const TrackerConfig& tracker, bool clock_ok_at_tx,
                                         std::optional<Mat3>& C_body_gcrs) {
  const std::uint32_t mask = tracker.protocol.valid_mask;
  C_body_gcrs = tracker_to_C_body_gcrs(s.q_raw, tracker.convention);
  if ((s.return_code & mask) != mask || !C_body_gcrs) return Rejection::invalid;
  if (!clock_ok_at_tx) return Rejection::clock;
  return std::nullopt;
}

SampleScreen::SampleScreen(const PipelineConfig& cfg)
    : tracker_(cfg.tracker),
      clock_cfg_(cfg.clock),
      link_(cfg.tracker.protocol, [this](const nsp::LinkOutcome& o) { on_outcome(o); }) {}

bool SampleScreen::clock_ok_now() const {
  return !clock_ || clock_ok(*clock_, clock_cfg_);
}

void SampleScreen::on_record(const CaptureRecord& r) {
  closed_.clear();
  const UtcNs t{r.t_ns};
  // The same dispatch as Pipeline::on_record / on_event (what decides a sample, nothing else).
  switch (r.dir) {
    case CaptureRecord::Dir::tx:
      link_.on_tx(t, r.bytes);
      pending_clock_ok_ = clock_ok_now();
      break;
    case CaptureRecord::Dir::rx:
      link_.on_rx(t, r.bytes);
      break;
    case CaptureRecord::Dir::ev: {
      auto parsed = parse_event(r.text);
      if (!parsed) break;
      if (const auto* c = std::get_if<ClockEvent>(&parsed.value())) {
        clock_ = c->clock;
      } else if (const auto* l = std::get_if<LinkEvent>(&parsed.value())) {
        if (l->state == LinkEvent::State::closed) link_.finish();
      }
      break;
    }
    case CaptureRecord::Dir::other:
      break;
  }
}

void SampleScreen::on_outcome(const nsp::LinkOutcome& o) {
  using Kind = nsp::LinkOutcome::Kind;
  if (o.kind == Kind::ping_reply || o.kind == Kind::init_reply) return;
  Closed c{o.t_request, false};
  if (o.kind == Kind::solution) {
    std::optional<Mat3> C;
    c.usable = !screen_solution(o.solution, tracker_, pending_clock_ok_, C).has_value();
  }
  closed_.push_back(c);
}

}  // namespace nightsky
