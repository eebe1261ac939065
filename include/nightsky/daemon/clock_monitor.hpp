// Clock discipline monitor (issue 4, item 1). Time tags are CLOCK_REALTIME, disciplined by
// chrony from gpsd (+ PPS). Every few seconds the daemon reads the kernel's NTP state with a
// read-only adjtimex (modes = 0: no privilege needed, changes nothing) and rejects samples taken
// while the clock is unsynchronised or too uncertain (Rejection::clock). Each change is written to
// the capture as an `ev` record whose text is format_clock_event(); replay reads it back with
// parse_clock_event() and applies the same clock_ok() rule, so live and replay agree exactly.
#pragma once

#include <memory>
#include <string>
#include <string_view>

#include "nightsky/app/config.hpp"
#include "nightsky/daemon/io_error.hpp"

struct timex;

namespace nightsky {

/// The kernel's clock-discipline state, in SI units.
struct ClockState {
  /// No TIME_ERROR return, maxerror < 16 s and STA_UNSYNC clear (see clock_state_from_timex).
  bool synchronised = false;
  double esterror_s = 0.0;     ///< estimated error (timex.esterror, us -> s)
  double maxerror_s = 0.0;     ///< maximum error bound (timex.maxerror, us -> s)
  double offset_s = 0.0;       ///< last PLL/FLL offset (timex.offset, us or ns per STA_NANO)
  double frequency_ppm = 0.0;  ///< frequency correction (timex.freq, ppm with 16-bit fraction)
  int status_bits = 0;         ///< timex.status (STA_*)
  int state = 0;               ///< adjtimex return: TIME_OK 0, INS 1, DEL 2, OOP 3, WAIT 4, ERROR 5

  friend bool operator==(const ClockState&, const ClockState&) = default;
};

/// The kernel's NTP_PHASE_LIMIT: maxerror reaching 16 s means the clock is unsynchronised.
inline constexpr double kClockMaxErrorLimit_s = 16.0;

/// Maps one adjtimex() answer (`adjtimex_return` is its return value) to a ClockState.
ClockState clock_state_from_timex(const struct timex& tx, int adjtimex_return);

/// "TIME_OK", "TIME_INS", "TIME_DEL", "TIME_OOP", "TIME_WAIT", "TIME_ERROR" or "unknown".
std::string_view clock_state_name(int state);

/// May samples time-tagged under `s` be accepted? Two independent rules, each configurable:
/// synchronised (when clock.require_sync) and esterror_s <= clock.max_error_s. With
/// require_sync = false an unsynchronised clock still has to meet the error bound.
bool clock_ok(const ClockState& s, const ClockConfig& cfg);

/// One-line JSON for the capture's `ev` record, e.g.
/// {"event":"clock","sync":true,"state":0,"state_name":"TIME_OK","esterror_s":2e-06,
///  "maxerror_s":0.0015,"offset_s":-1.2e-07,"frequency_ppm":-3.25,"status":8193}
/// Numbers are written with enough digits to read back bit for bit.
std::string format_clock_event(const ClockState& s);

/// Reads a format_clock_event() text back (unknown keys are ignored, so later writers may add
/// some). A failure names what is wrong; errno_value is 0.
IoResult<ClockState> parse_clock_event(std::string_view json);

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

/// A clock source a test sets by hand.
class FakeClockSource final : public ClockSource {
 public:
  explicit FakeClockSource(ClockState s = {}) : next_(std::move(s)) {}
  void set(ClockState s) { next_ = std::move(s); }
  void fail(IoError f) { next_ = Unexpected{std::move(f)}; }
  int reads() const { return reads_; }
  IoResult<ClockState> read() override {
    ++reads_;
    return next_;
  }

 private:
  IoResult<ClockState> next_;
  int reads_ = 0;
};

}  // namespace nightsky
