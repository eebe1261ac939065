#include "nightsky/daemon/night_boundary.hpp"

#include <utility>

namespace nightsky {

NightBoundary::NightBoundary(const PipelineConfig& pipeline, const SessionConfig& session,
                             const SiteConfig& site)
    : screen_(pipeline),
      splitter_(session, site, pipeline.earth),
      latency_ns_(pipeline.tracker.protocol.latency_ns) {}

void NightBoundary::note_usable() {
  for (const auto& c : screen_.closed()) {
    if (c.usable) splitter_.add(c.t);
  }
}

NightBoundary::Release NightBoundary::feed(CaptureRecord rec) {
  const bool is_tx = rec.dir == CaptureRecord::Dir::tx;
  const UtcNs t{rec.t_ns};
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
        if (c.usable && splitter_.starts_new_night(c.t)) {
          out.new_night = true;
          out.gap_s = seconds_between(*splitter_.last(), c.t);
          out.dusk = splitter_.dusk_before(c.t);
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
