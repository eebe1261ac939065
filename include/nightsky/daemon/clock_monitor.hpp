// Clock discipline monitor. Time tags are CLOCK_REALTIME, disciplined by
// chrony from gpsd (+ PPS). Every few seconds the daemon reads the kernel's NTP state with a
// read-only adjtimex (modes = 0: no privilege needed, changes nothing) and rejects samples taken
// while the clock is unsynchronised or too uncertain (Rejection::clock). Each change is written to
// the capture as a ClockEvent (capture/capture_event.hpp); replay reads it back and applies the
// same clock_ok() rule (pipeline/clock_rule.hpp), so live and replay agree exactly.
#pragma once

#include "nightsky/daemon/layer.hpp"

#include <memory>
#include <string>
#include <string_view>

#include "nightsky/capture/capture_event.hpp"
#include "nightsky/core/io_error.hpp"
#include "nightsky/pipeline/clock_rule.hpp"

struct timex;

namespace nightsky {

/// The kernel's NTP_PHASE_LIMIT: maxerror reaching 16 s means the clock is unsynchronised.
inline constexpr double kClockMaxErrorLimit_s = 16.0;

/// Maps one adjtimex() answer (`adjtimex_return` is its return value) to a ClockState.
ClockState clock_state_from_timex(const struct timex& tx, int adjtimex_return);

/// Clock states are written to the capture as ClockEvent records (capture/capture_event.hpp)
/// and gated by clock_ok() (pipeline/clock_rule.hpp).

/// Where clock states come from: the kernel, or a fake in tests.
class ClockSource {
 public:
  virtual ~ClockSource() = default;
  virtual IoResult<ClockState> read() = 0;
};

/// The real one: adjtimex() with modes = 0, which only reads. Under systemd this needs the
/// unit not to set ProtectClock= (its seccomp filter refuses adjtimex even read-only).
class KernelClockSource final : public ClockSource {
 public:
  IoResult<ClockState> read() override;
};

}  // namespace nightsky
