#include "nightsky/daemon/night_boundary.hpp"

#include <cmath>
#include <utility>

namespace nightsky {

namespace {

std::int64_t step_ns(double step_s) {
  return static_cast<std::int64_t>(std::llround(step_s * 1e9));
}

}  // namespace

NightBoundary::NightBoundary(const PipelineConfig& pipeline, const SessionConfig& session,
                             const SiteConfig& site)
    : splitter_(session, site, pipeline.earth), latency_ns_(pipeline.tracker.protocol.latency_ns) {}

void NightBoundary::attach(const PipelineFront& front) {
  // (The previous session's front may be gone already: it is not touched.)
  front_ = &front;
  look_.reset();
}

void NightBoundary::attach(Pipeline& p) {
  attach(p.front());
  p.set_front_observer(this);
}

bool NightBoundary::request_pending() const {
  if (look_) return look_->front.request_pending();
  return front_ && front_->request_pending();
}

void NightBoundary::on_screened(UtcNs t, const std::optional<Rejection>& rejected) {
  if (!rejected) splitter_.add(t);
}

void NightBoundary::on_clock_step(double step_s) {
  splitter_.shift(step_ns(step_s));
}

void NightBoundary::Lookahead::on_sample(SampleEvent&& ev) {
  closed.emplace_back(ev.t, !ev.rejected.has_value());
}

void NightBoundary::Lookahead::on_clock_step(UtcNs /*t*/, double step_s) {
  shift_ns += step_ns(step_s);
}

bool NightBoundary::holds(Lookahead& look, UtcNs t) {
  if (!look.front.request_pending()) return false;
  // The splitter as it will be once the records before this tx are fed: moved by their steps
  // (exact in integers, undone at once). A request closed by a tx is never usable.
  splitter_.shift(look.shift_ns);
  const bool starts = splitter_.starts_new_night(UtcNs{t.ns + latency_ns_});
  splitter_.shift(-look.shift_ns);
  return starts;
}

NightBoundary::Release NightBoundary::feed(CaptureRecord rec) {
  const bool is_tx = rec.dir == CaptureRecord::Dir::tx;
  const UtcNs t{rec.t_ns};
  Release out;
  if (look_) {
    look_->closed.clear();
    look_->front.on_record(rec);
    if (is_tx) {
      // The next request closed the held one (a timeout, or it had closed unusable before):
      // the held records stay in the current night; this tx may start a new hold.
      out.records = std::exchange(held_, {});
      if (holds(*look_, t)) {
        // The look-ahead has read the released records and this tx: it reads on from here.
        look_->shift_ns = 0;
        held_.push_back(std::move(rec));
      } else {
        look_.reset();
        out.records.push_back(std::move(rec));
      }
      return out;
    }
    held_.push_back(std::move(rec));
    if (look_->front.request_pending()) return out;
    // This record closed the held request: it goes with it. (Its tag is in the splitter's time
    // base: a step since its tx would have made it a `clock` rejection, not usable.)
    for (const auto& [ct, usable] : look_->closed) {
      if (usable && splitter_.starts_new_night(ct)) {
        out.new_night = true;
        out.gap_s = seconds_between(*splitter_.last(), ct);
        out.dusk = splitter_.dusk_before(ct);
        splitter_.reset();
        break;
      }
    }
    look_.reset();
    out.records = std::exchange(held_, {});
    return out;
  }
  // A sample request may start a new night only if its sample would (the tag is tx + latency):
  // only then is the front copied to see whether this tx opens a request.
  if (is_tx && front_ && splitter_.starts_new_night(UtcNs{t.ns + latency_ns_})) {
    auto look = std::make_unique<Lookahead>(*front_);
    look->front.on_record(rec);
    if (holds(*look, t)) {
      look->closed.clear();
      look->shift_ns = 0;
      look_ = std::move(look);
      held_.push_back(std::move(rec));
      return out;
    }
  }
  out.records.push_back(std::move(rec));
  return out;
}

std::vector<CaptureRecord> NightBoundary::release() {
  look_.reset();
  return std::exchange(held_, {});
}

}  // namespace nightsky
