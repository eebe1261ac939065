#include "nightsky/daemon/clock_recorder.hpp"

#include <cmath>

namespace nightsky {

namespace {
bool moved(double before, double after) {
  if (before == after) return false;
  const double scale = std::max(std::fabs(before), std::fabs(after));
  return std::fabs(after - before) > kClockEventRelativeChange * std::fabs(before) ||
         scale == 0.0 || before == 0.0;
}
}  // namespace

bool ClockRecorder::should_record(const ClockState& s, MonoTime now) {
  const bool due = !last_ || s.synchronised != last_->synchronised ||
                   clock_ok(s, cfg_) != clock_ok(*last_, cfg_) ||
                   moved(last_->esterror_s, s.esterror_s) ||
                   moved(last_->maxerror_s, s.maxerror_s) || now - last_t_ >= kClockEventHeartbeat;
  if (due) {
    last_ = s;
    last_t_ = now;
  }
  return due;
}

}  // namespace nightsky
