// The poll grid aligned to UTC ([acquisition] align_to_utc): poll slots at whole multiples of the
// period in UTC, so that several nightskyd instances (several trackers on one mount, on one host
// or on hosts with disciplined clocks) request at the same instants and their samples pair to
// within the link latency (docs/method.md section 11). The request engine schedules on the
// monotonic clock; this maps a UTC multiple to the monotonic instant at which the system clock
// shows it, from one reading of both clocks, and the engine re-derives its next slot from a fresh
// reading at every slot (a clock step or slew moves the grid with the clock).
#pragma once

#include "nightsky/daemon/layer.hpp"

#include <chrono>

#include "nightsky/core/time.hpp"

namespace nightsky {

/// The first monotonic instant t >= not_before at which UTC is a whole multiple of `period`
/// (> 0), UTC being utc_now at mono_now and running with the monotonic clock from there.
template <class MonoTimePoint>
MonoTimePoint next_utc_multiple(MonoTimePoint not_before, MonoTimePoint mono_now, UtcNs utc_now,
                                std::chrono::nanoseconds period) {
  const std::int64_t p = period.count();
  const std::int64_t utc_at =
      utc_now.ns +
      std::chrono::duration_cast<std::chrono::nanoseconds>(not_before - mono_now).count();
  const std::int64_t r = ((utc_at % p) + p) % p;  // floor modulo: before 1970 too
  return not_before + std::chrono::nanoseconds(r == 0 ? 0 : p - r);
}

}  // namespace nightsky
