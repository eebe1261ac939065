#include "nightsky/app/pipeline.hpp"

#include <cmath>

#include "nightsky/core/rotation.hpp"
#include "nightsky/core/units.hpp"

namespace nightsky {

Pipeline::Pipeline(const Config& cfg, Source source)
    : cfg_(cfg),
      source_(source),
      estimator_(cfg.estimator, cfg.earth),
      link_(cfg.tracker.protocol, [this](const nsp::LinkOutcome& o) { on_outcome(o); }) {}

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
      // Outcomes emitted inside on_tx close the *previous* request: they keep its clock verdict.
      link_.on_tx(t, r.bytes);
      pending_clock_ok_ = clock_ok_now();
      break;
    case CaptureRecord::Dir::rx:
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
  ++link_resets_;
}

void Pipeline::on_event(UtcNs t, const std::string& text) {
  const auto j = nlohmann::json::parse(text, nullptr, false);
  if (j.is_discarded() || !j.is_object() || !j.contains("event") || !j["event"].is_string()) {
    ++bad_events_;
    return;
  }
  const std::string kind = j["event"].get<std::string>();
  if (kind == "clock") {
    auto st = parse_clock_event(text);
    if (!st) {
      ++bad_events_;
      return;
    }
    clock_.last = st.value();
    ++clock_.events;
    clock_.worst_esterror_s = std::max(clock_.worst_esterror_s, st.value().esterror_s);
    if (!st.value().synchronised) ++clock_.unsynchronised_events;
  } else if (kind == "mark") {
    marks_.push_back({t, j.value("text", std::string{})});
  } else if (kind == "link") {
    // The daemon closed the port (device lost, stop): the same reset happens in replay.
    if (j.value("state", std::string{}) == "closed") end_stream();
  }
}

void Pipeline::on_outcome(const nsp::LinkOutcome& o) {
  using Kind = nsp::LinkOutcome::Kind;
  if (o.kind == Kind::ping_reply) {
    ident_ = o.ident;
    return;
  }
  if (o.kind == Kind::init_reply) return;
  SampleEvent ev;
  ev.t = o.t_request;
  if (o.kind == Kind::rejected) {
    ev.rejected = o.reason;
  } else {
    ev.solution = o.solution;
    const std::uint32_t mask = cfg_.tracker.protocol.valid_mask;
    const auto C = tracker_to_C_body_gcrs(o.solution.q_raw, cfg_.tracker.convention);
    if (C) ev.C_body_gcrs = *C;
    if ((o.solution.return_code & mask) != mask || !C) {
      ev.rejected = Rejection::invalid;
    } else if (!pending_clock_ok_) {
      ev.rejected = Rejection::clock;
    }
  }
  if (ev.rejected) {
    estimator_.reject(*ev.rejected);
  } else {
    estimator_.add(ev.t, *ev.C_body_gcrs);
  }
  if (hook_) hook_(ev);
}

nlohmann::json Pipeline::stats_json() const {
  return make_stats_json(estimator_.summary(), *this,
                         source_ == Source::live ? "live" : "replay");
}

}  // namespace nightsky
