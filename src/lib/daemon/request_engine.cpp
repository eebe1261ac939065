#include "nightsky/daemon/request_engine.hpp"

#include <array>
#include <cmath>
#include <vector>

#include "nightsky/daemon/operator_warnings.hpp"
#include "nightsky/daemon/utc_grid.hpp"
#include "nightsky/protocol/nsp.hpp"

namespace nightsky {

namespace {
std::chrono::nanoseconds seconds_to_ns(double s) {
  return std::chrono::nanoseconds(static_cast<std::int64_t>(std::llround(s * 1e9)));
}
}  // namespace

std::string_view to_string(RequestEngine::Phase p) {
  // Indexed by the enumerator, in request_engine.hpp's order (`polling` is the last).
  static constexpr std::array<std::string_view, 4> kNames = {"stopped", "init", "ping", "polling"};
  static_assert(static_cast<std::size_t>(RequestEngine::Phase::polling) + 1 == kNames.size());
  const auto i = static_cast<std::size_t>(p);
  return i < kNames.size() ? kNames[i] : "unknown";
}

RequestEngine::RequestEngine(const AcquisitionConfig& acq, const nsp::ProtocolConfig& proto)
    : period_(seconds_to_ns(acq.poll_interval_s)),
      timeout_(seconds_to_ns(acq.reply_timeout_s)),
      send_init_(acq.send_init),
      align_to_utc_(acq.align_to_utc),
      init_to_ping_(seconds_to_ns(proto.init_to_ping_delay_ms * 1e-3)),
      init_wire_(nsp::encode_message(nsp::make_init_request(proto))),
      ping_wire_(nsp::encode_message(nsp::make_ping_request(proto))),
      poll_wire_(nsp::encode_message(nsp::make_combination_request(proto))) {}

void RequestEngine::start(MonoTime now) {
  ++counters_.starts;
  phase_ = send_init_ ? Phase::init : Phase::ping;
  in_flight_ = false;
  init_in_flight_ = false;
  grid_pending_ = false;
  next_slot_ = now;
}

void RequestEngine::stop() {
  phase_ = Phase::stopped;
  in_flight_ = false;
  init_in_flight_ = false;
}

void RequestEngine::identify() {
  if (phase_ != Phase::polling) return;
  // An already pending start of the grid (a PING in flight) needs nothing more.
  if (grid_pending_) return;
  phase_ = Phase::ping;  // sent at next_slot_, the slot it replaces
}

MonoTime RequestEngine::grid_slot(MonoTime now, MonoTime not_before) const {
  if (!align_to_utc_ || !utc_clock_ || period_.count() <= 0) return not_before;
  return next_utc_multiple(not_before, now, utc_clock_(), period_);
}

void RequestEngine::send(MonoTime now, RequestPort& port, std::span<const std::uint8_t> wire,
                         bool poll) {
  auto r = port.send_request(wire);
  if (!r) {
    ++counters_.send_errors;
    last_error_ = r.error();
    if (!poll) next_slot_ = now + period_;  // retry the start-up request a period later
    return;
  }
  ++counters_.requests_sent;
  if (poll) ++counters_.polls_sent;
  in_flight_ = true;
  sent_at_ = now;
}

void RequestEngine::service(MonoTime now, RequestPort& port) {
  if (phase_ == Phase::stopped) return;
  if (in_flight_) {
    if (!port.reply_pending()) {
      in_flight_ = false;
      ++counters_.replies;
      last_latency_ = now - sent_at_;
      last_reply_at_ = now;
    } else if (now - sent_at_ >= timeout_) {
      // Stop waiting; the tracker counts the timeout when the next request is written.
      in_flight_ = false;
      ++counters_.timeouts;
    }
    if (!in_flight_ && init_in_flight_) {
      // The tracker leaves its boot loader after the INIT reply: public drivers wait before the
      // PING (st16-protocol.md "Start-up sequence").
      init_in_flight_ = false;
      next_slot_ = now + init_to_ping_;
    }
  }
  switch (phase_) {
    case Phase::stopped:
      return;
    case Phase::init:
      if (in_flight_ || now < next_slot_) return;
      send(now, port, init_wire_, false);
      if (in_flight_) {
        phase_ = Phase::ping;
        init_in_flight_ = true;
      }
      return;
    case Phase::ping:
      if (in_flight_ || now < next_slot_) return;
      send(now, port, ping_wire_, false);
      if (in_flight_) {
        phase_ = Phase::polling;
        grid_pending_ = true;  // the grid starts when the PING is answered (or times out)
      }
      return;
    case Phase::polling:
      break;
  }
  if (grid_pending_) {
    if (in_flight_) return;
    grid_pending_ = false;
    next_slot_ = grid_slot(now, now);
  }
  if (now < next_slot_) return;
  if (period_.count() <= 0) return;
  // Slots whose time has passed: next_slot_ + k * period_ <= now.
  const auto behind = now - next_slot_;
  const std::int64_t k = behind / period_;
  const auto lateness = behind - k * period_;
  counters_.slots_missed += static_cast<std::uint64_t>(k);  // passed without a call at all
  next_slot_ += (k + 1) * period_;
  // Aligned: the next multiple more than half a period ahead (the same slot when on time).
  if (align_to_utc_ && utc_clock_)
    next_slot_ = grid_slot(now, now + period_ / 2 + std::chrono::nanoseconds(1));
  if (in_flight_ || lateness * 2 > period_) {
    ++counters_.slots_missed;
    return;
  }
  send(now, port, poll_wire_, true);
}

std::optional<MonoTime> RequestEngine::next_wakeup() const {
  if (phase_ == Phase::stopped) return std::nullopt;
  std::optional<MonoTime> t;
  if (in_flight_) t = sent_at_ + timeout_;
  if (phase_ == Phase::polling && grid_pending_) {
    if (!t) t = sent_at_;  // due now
  } else if (phase_ == Phase::polling) {
    if (!t || next_slot_ < *t) t = next_slot_;
  } else if (!in_flight_) {
    t = next_slot_;  // a start-up request is due (now, or a period after a failed send)
  }
  return t;
}

StatusAcquisition acquisition_status(const RequestEngine& engine, const SilenceMonitor& silence,
                                     const AcquisitionConfig& acq, MonoTime now) {
  using Seconds = std::chrono::duration<double>;
  const auto& e = engine.counters();
  StatusAcquisition a;
  a.phase = std::string(to_string(engine.phase()));
  a.poll_interval_s = acq.poll_interval_s;
  a.polls_sent = e.polls_sent;
  a.slots_missed = e.slots_missed;
  a.requests_sent = e.requests_sent;
  a.timeouts_waited = e.timeouts;
  a.send_errors = e.send_errors;
  if (engine.last_reply_latency())
    a.last_reply_latency_s = Seconds(*engine.last_reply_latency()).count();
  if (engine.last_reply_at()) a.last_reply_age_s = Seconds(now - *engine.last_reply_at()).count();
  // Seconds since the last valid reply while the port is open (null while it is closed);
  // tracker_silent: that passed acquisition.silence_warning_s and was warned about.
  if (const auto silent = silence.silent_for(now)) a.tracker_silent_s = Seconds(*silent).count();
  a.tracker_silent = silence.warned();
  a.host_stalls = silence.host_stalls();
  a.longest_host_stall_s = Seconds(silence.longest_host_stall()).count();
  a.silence_warnings = silence.warnings();
  a.silence_warning_s = acq.silence_warning_s;
  return a;
}

}  // namespace nightsky
