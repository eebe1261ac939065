#include "nightsky/daemon/clock_monitor.hpp"

#include <sys/timex.h>

#include <cerrno>
#include <nlohmann/json.hpp>

#include "nightsky/daemon/errno_text.hpp"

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

std::string_view clock_state_name(int state) {
  switch (state) {
    case TIME_OK:
      return "TIME_OK";
    case TIME_INS:
      return "TIME_INS";
    case TIME_DEL:
      return "TIME_DEL";
    case TIME_OOP:
      return "TIME_OOP";
    case TIME_WAIT:
      return "TIME_WAIT";
    case TIME_ERROR:
      return "TIME_ERROR";
    default:
      return "unknown";
  }
}

bool clock_ok(const ClockState& s, const ClockConfig& cfg) {
  if (cfg.require_sync && !s.synchronised) return false;
  return s.esterror_s <= cfg.max_error_s;
}

std::string format_clock_event(const ClockState& s) {
  // nlohmann::json keeps insertion order only with ordered_json; the order is for people.
  nlohmann::ordered_json j;
  j["event"] = "clock";
  j["sync"] = s.synchronised;
  j["state"] = s.state;
  j["state_name"] = clock_state_name(s.state);
  j["esterror_s"] = s.esterror_s;
  j["maxerror_s"] = s.maxerror_s;
  j["offset_s"] = s.offset_s;
  j["frequency_ppm"] = s.frequency_ppm;
  j["status"] = s.status_bits;
  // dump() writes the shortest decimal that reads back to the same double.
  return j.dump();
}

IoResult<ClockState> parse_clock_event(std::string_view text) {
  const nlohmann::json j = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded() || !j.is_object())
    return Unexpected{plain_error("clock event: not a JSON object")};
  const auto ev = j.find("event");
  if (ev == j.end() || !ev->is_string() || ev->get<std::string>() != "clock") {
    return Unexpected{plain_error("clock event: \"event\" is not \"clock\"")};
  }
  ClockState s;
  std::string missing;
  auto number = [&](const char* key, double& out) {
    const auto it = j.find(key);
    if (it == j.end() || !it->is_number()) {
      missing += missing.empty() ? key : std::string(", ") + key;
      return;
    }
    out = it->get<double>();
  };
  auto integer = [&](const char* key, int& out) {
    const auto it = j.find(key);
    if (it == j.end() || !it->is_number_integer()) {
      missing += missing.empty() ? key : std::string(", ") + key;
      return;
    }
    out = it->get<int>();
  };
  const auto sync = j.find("sync");
  if (sync == j.end() || !sync->is_boolean()) {
    missing = "sync";
  } else {
    s.synchronised = sync->get<bool>();
  }
  integer("state", s.state);
  integer("status", s.status_bits);
  number("esterror_s", s.esterror_s);
  number("maxerror_s", s.maxerror_s);
  number("offset_s", s.offset_s);
  number("frequency_ppm", s.frequency_ppm);
  if (!missing.empty())
    return Unexpected{plain_error("clock event: missing or mistyped " + missing)};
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
