#include "nightsky/daemon/clock_step.hpp"

#include <time.h>

#include <cmath>
#include <cstdlib>

namespace nightsky {

namespace {
std::int64_t read_clock(clockid_t id) {
  timespec ts{};
  ::clock_gettime(id, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * kNsPerSecond + ts.tv_nsec;
}
}  // namespace

std::int64_t KernelTimeSource::realtime_ns() {
  return read_clock(CLOCK_REALTIME);
}

std::int64_t KernelTimeSource::monotonic_ns() {
  return read_clock(CLOCK_BOOTTIME);
}

ClockStepDetector::ClockStepDetector(double threshold_s)
    : threshold_ns_(static_cast<std::int64_t>(std::llround(threshold_s * 1e9))) {}

ClockStepDetector::Reading ClockStepDetector::read(TimeSource& src) {
  Reading r;
  r.t = UtcNs{src.realtime_ns()};
  const std::int64_t offset = r.t.ns - src.monotonic_ns();
  if (offset_ns_) {
    const std::int64_t d = offset - *offset_ns_;
    if (std::llabs(d) > threshold_ns_) {
      ClockStep s;
      s.step_s = static_cast<double>(d) * 1e-9;
      s.expected = UtcNs{r.t.ns - d};
      s.now = r.t;
      ++steps_;
      largest_abs_s_ = std::max(largest_abs_s_, std::fabs(s.step_s));
      last_ = s;
      r.step = s;
    }
  }
  offset_ns_ = offset;
  return r;
}

}  // namespace nightsky
