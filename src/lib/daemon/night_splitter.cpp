#include "nightsky/daemon/night_splitter.hpp"

#include <cmath>

namespace nightsky {

NightSplitter::NightSplitter(const SessionConfig& cfg)
    : gap_ns_(static_cast<std::int64_t>(std::llround(cfg.new_night_after_gap_s * 1e9))) {}

bool NightSplitter::starts_new_night(UtcNs t) const {
  if (gap_ns_ <= 0 || !last_) return false;
  return t.ns - last_->ns >= gap_ns_;
}

void NightSplitter::add(UtcNs t) {
  last_ = t;
}

void NightSplitter::reset(std::optional<UtcNs> last) {
  last_ = last;
}

}  // namespace nightsky
