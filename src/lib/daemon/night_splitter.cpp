#include "nightsky/daemon/night_splitter.hpp"

#include <cassert>
#include <cmath>

namespace nightsky {

NightSplitter::NightSplitter(const SessionConfig& cfg)
    : gap_ns_(static_cast<std::int64_t>(std::llround(cfg.new_night_after_gap_s * 1e9))) {}

NightSplitter::NightSplitter(const SessionConfig& cfg, const SiteConfig& site,
                             const EarthConfig& earth)
    : NightSplitter(cfg) {
  if (cfg.new_night_at_sun_altitude_deg) {
    assert(site.latitude_deg && site.longitude_deg);  // validate_config requires them
    dusk_.emplace(*cfg.new_night_at_sun_altitude_deg, *site.latitude_deg, *site.longitude_deg,
                  earth);
  }
}

bool NightSplitter::starts_new_night(UtcNs t) {
  if (!last_) return false;
  if (gap_ns_ > 0 && t.ns - last_->ns >= gap_ns_) return true;
  return dusk_before(t).has_value();
}

std::optional<UtcNs> NightSplitter::dusk_before(UtcNs t) {
  if (!dusk_ || !last_) return std::nullopt;
  return dusk_->first_in(*last_, t);
}

void NightSplitter::add(UtcNs t) {
  last_ = t;
}

void NightSplitter::reset(std::optional<UtcNs> last) {
  last_ = last;
}

}  // namespace nightsky
