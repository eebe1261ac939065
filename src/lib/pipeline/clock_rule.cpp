#include "nightsky/pipeline/clock_rule.hpp"

namespace nightsky {

bool clock_ok(const ClockState& s, const ClockConfig& cfg) {
  if (cfg.require_sync && !s.synchronised) return false;
  return s.esterror_s <= cfg.max_error_s;
}

}  // namespace nightsky
