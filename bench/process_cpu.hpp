#pragma once
// The benchmarks' CPU clock: this process's CPU seconds (user + system, every thread), which the
// project's shared VM makes a steadier figure than wall time (docs/performance.md).
#include <time.h>

namespace nightsky::bench {

inline double cpu_s() {
  timespec ts{};
  ::clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) * 1e-9;
}

}  // namespace nightsky::bench
