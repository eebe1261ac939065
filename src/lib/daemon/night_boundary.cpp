#include "nightsky/daemon/night_boundary.hpp"

#include <cmath>
#include <utility>

#include "nightsky/capture/capture_event.hpp"

namespace nightsky {

NightBoundary::NightBoundary(const PipelineConfig& pipeline, const SessionConfig& session,
                             const SiteConfig& site)
    : screen_(pipeline),
      splitter_(session, site, pipeline.earth),
      latency_ns_(pipeline.tracker.protocol.latency_ns) {}

void NightBoundary::note_usable() {
  for (const auto& c : screen_.closed()) {
    if (c.usable) splitter_.add(UtcNs{c.t.ns + closed_shift_ns_});
  }
}

void NightBoundary::on_clock_step(const CaptureRecord& rec) {
  if (rec.text.find("clock_step") == std::string::npos) return;  // cheap test first
  auto ev = parse_event(rec.text);
  if (!ev) return;
  if (const auto* s = std::get_if<ClockStepEvent>(&ev.value())) {
    const auto ns = static_cast<std::int64_t>(std::llround(s->step_s * 1e9));
    splitter_.shift(ns);
    shift_since_tx_ns_ += ns;
  }
}

NightBoundary::Release NightBoundary::feed(CaptureRecord rec) {
  const bool is_tx = rec.dir == CaptureRecord::Dir::tx;
  const UtcNs t{rec.t_ns};
  if (rec.dir == CaptureRecord::Dir::ev) on_clock_step(rec);
  // A tx closes the previous request (sent in the time base of the steps since its own tx);
  // anything else closes the pending one.
  closed_shift_ns_ = shift_since_tx_ns_;
  if (is_tx) shift_since_tx_ns_ = 0;
  screen_.on_record(rec);
  Release out;
  if (!held_.empty()) {
    if (is_tx) {
      // The next request closed the held one (a timeout, or it had closed unusable before):
      // the held records stay in the current night; this tx may start a new hold below.
      out.records = std::exchange(held_, {});
      note_usable();
    } else if (!screen_.request_pending()) {
      // This record closed the held request: it goes with it.
      held_.push_back(std::move(rec));
      for (const auto& c : screen_.closed()) {
        const UtcNs ct{c.t.ns + closed_shift_ns_};
        if (c.usable && splitter_.starts_new_night(ct)) {
          out.new_night = true;
          out.gap_s = seconds_between(*splitter_.last(), ct);
          out.dusk = splitter_.dusk_before(ct);
          splitter_.reset();
          break;
        }
      }
      note_usable();
      out.records = std::exchange(held_, {});
      return out;
    } else {
      held_.push_back(std::move(rec));
      return out;
    }
  } else {
    note_usable();
  }
  if (is_tx && screen_.request_pending() && splitter_.starts_new_night(UtcNs{t.ns + latency_ns_})) {
    held_.push_back(std::move(rec));
    return out;
  }
  out.records.push_back(std::move(rec));
  return out;
}

std::vector<CaptureRecord> NightBoundary::release() {
  return std::exchange(held_, {});
}

}  // namespace nightsky
