#include "nightsky/daemon/clock_monitor.hpp"

#include <sys/timex.h>

#include <cerrno>

#include "nightsky/core/errno_text.hpp"

namespace nightsky {

namespace {

constexpr double kUsToS = 1e-6;
constexpr double kNsToS = 1e-9;
// timex.freq is ppm scaled by 2^16 (adjtimex(2), "freq").
constexpr double kFreqScale = 65536.0;

}  // namespace

ClockState clock_state_from_timex(const struct timex& tx, int adjtimex_return) {
  ClockState s;
  s.state = adjtimex_return;
  s.status_bits = tx.status;
  s.esterror_s = static_cast<double>(tx.esterror) * kUsToS;
  s.maxerror_s = static_cast<double>(tx.maxerror) * kUsToS;
  // The offset is in nanoseconds when the kernel runs in nanosecond mode (STA_NANO, which
  // chrony and ntpd select), else microseconds (adjtimex(2)).
  s.offset_s = static_cast<double>(tx.offset) * ((tx.status & STA_NANO) != 0 ? kNsToS : kUsToS);
  s.frequency_ppm = static_cast<double>(tx.freq) / kFreqScale;
  // The rule ntp_gettime/chronyc use: TIME_ERROR (returned when STA_UNSYNC is set, or on some
  // PPS faults), the unsync bit itself, or maxerror grown to NTP_PHASE_LIMIT (16 s, the kernel
  // lets it grow by 500 us/s while no one disciplines the clock).
  s.synchronised = adjtimex_return != TIME_ERROR && (tx.status & STA_UNSYNC) == 0 &&
                   s.maxerror_s < kClockMaxErrorLimit_s;
  return s;
}

IoResult<ClockState> KernelClockSource::read() {
  struct timex tx {};
  tx.modes = 0;  // read only: no ADJ_* bit set, so no CAP_SYS_TIME needed
  const int r = ::adjtimex(&tx);
  if (r < 0) return Unexpected{last_os_error("adjtimex (read-only)")};
  return clock_state_from_timex(tx, r);
}

}  // namespace nightsky
