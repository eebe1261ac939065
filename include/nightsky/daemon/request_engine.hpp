// The acquisition logic of nightskyd, the top layer of the serial path
// (style.md): which request to send and when. No I/O and no clock of its own: the daemon passes
// the monotonic time and a RequestPort that writes (and captures) the bytes, so the engine is
// tested with a fake port and a fake clock.
//
// Sequence: INIT (when acquisition.send_init), then PING, each sent as soon as the previous
// request is answered or timed out; then COMBINATION on a fixed grid of poll slots,
// acquisition.poll_interval_s apart, the first one as soon as the PING is answered or given up.
//
// One request in flight (RS-485 is half duplex). Whether the reply has completed is not decided
// here but by the LinkTracker that the capture records are fed to (RequestPort::reply_pending):
// one rule for live and replay. A request still unanswered after acquisition.reply_timeout_s is
// simply no longer waited for; the tracker counts it as a timeout when the next request is sent
// (link_tracker.hpp), so replay counts it identically.
//
// Missed slots: a slot is missed (no request sent for it) when the previous request is still
// in flight within its timeout at the slot time, or when service() is called more than half a
// period after the slot time (the loop was late), or when whole slots passed without a call.
// A late slot is skipped rather than served late, so every request is within half a period of
// its grid time.
//
// With acquisition.align_to_utc the grid's slots are whole multiples of the period in UTC
// (utc_grid.hpp): the first slot after the PING is the next multiple, and after every slot the
// next one is the first multiple more than half a period ahead, read afresh from the UTC clock
// the daemon gives (set_utc_clock), so the grid follows a clock step within one slot.
#pragma once

#include "nightsky/daemon/layer.hpp"

#include <chrono>
#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <string_view>
#include <vector>

#include "nightsky/acquisition/acquisition_config.hpp"
#include "nightsky/core/io_error.hpp"
#include "nightsky/core/time.hpp"
#include "nightsky/protocol/protocol_config.hpp"
#include "nightsky/stats/daemon_status.hpp"

namespace nightsky {

/// The daemon's monotonic time (CLOCK_MONOTONIC): for scheduling only, never a time tag.
using MonoTime = std::chrono::steady_clock::time_point;

/// Where requests go: the daemon writes the bytes to the serial port, takes the time tag,
/// appends the tx record to the capture and feeds it to the pipeline.
class RequestPort {
 public:
  virtual ~RequestPort() = default;
  /// Writes one request (wire bytes); the time tag (CLOCK_REALTIME right after the write).
  virtual IoResult<UtcNs> send_request(std::span<const std::uint8_t> wire) = 0;
  /// True while the link tracker holds a request awaiting its reply.
  virtual bool reply_pending() const = 0;
};

struct RequestEngineCounters {
  std::uint64_t requests_sent = 0;  ///< all requests written (INIT, PING, COMBINATION)
  std::uint64_t polls_sent = 0;     ///< COMBINATION requests written: poll slots served
  std::uint64_t slots_missed = 0;   ///< see the header comment
  std::uint64_t replies = 0;        ///< requests seen answered before their timeout
  std::uint64_t timeouts = 0;       ///< requests given up after reply_timeout_s
  std::uint64_t send_errors = 0;    ///< RequestPort::send_request failures
  std::uint64_t starts = 0;         ///< start() calls (first open and each reconnect)
};

class RequestEngine {
 public:
  enum class Phase : std::uint8_t { stopped, init, ping, polling };

  RequestEngine(const AcquisitionConfig& acq, const nsp::ProtocolConfig& proto);

  /// The port was (re)opened at `now`: start again with INIT/PING (the tracker may have been
  /// power-cycled), then polling on a new grid.
  void start(MonoTime now);
  /// The port was closed: nothing is sent until start().
  void stop();
  /// Asks the tracker for its identification again: while polling, the next poll slot sends a
  /// PING instead of a COMBINATION, and polling resumes on a new grid once it is answered or
  /// given up (as after start()). nightskyd does this when it begins a new session, so that the
  /// new capture holds the PING reply and replays with the tracker's identification. Before
  /// polling (INIT or PING still to come) nothing changes: a PING is on its way anyway.
  void identify();

  /// The UTC clock for acquisition.align_to_utc (the daemon's CLOCK_REALTIME; a fake in tests).
  /// Without one the grid is not aligned.
  void set_utc_clock(std::function<UtcNs()> clock) { utc_clock_ = std::move(clock); }

  /// Does whatever is due at `now` (notices a completed reply or a timeout, sends the next
  /// request). Call after every rx record and when next_wakeup() is reached.
  void service(MonoTime now, RequestPort& port);
  /// When service() must be called next even if no byte arrives; nullopt when stopped.
  std::optional<MonoTime> next_wakeup() const;

  Phase phase() const { return phase_; }
  bool in_flight() const { return in_flight_; }
  const RequestEngineCounters& counters() const { return counters_; }
  /// Time from the write of the latest answered request to service() seeing its reply.
  std::optional<std::chrono::nanoseconds> last_reply_latency() const { return last_latency_; }
  /// When service() last saw a reply (nullopt: none yet).
  std::optional<MonoTime> last_reply_at() const { return last_reply_at_; }
  /// The last send failure (for the daemon: a device that went away must be reopened).
  const std::optional<IoError>& last_send_error() const { return last_error_; }

 private:
  void send(MonoTime now, RequestPort& port, std::span<const std::uint8_t> wire, bool poll);
  /// The first slot at or after not_before: on the UTC grid when aligned, else not_before.
  MonoTime grid_slot(MonoTime now, MonoTime not_before) const;

  std::chrono::nanoseconds period_;
  std::chrono::nanoseconds timeout_;
  bool send_init_;
  bool align_to_utc_;
  std::function<UtcNs()> utc_clock_;
  std::chrono::nanoseconds init_to_ping_;  ///< ProtocolConfig::init_to_ping_delay_ms
  bool init_in_flight_ = false;            ///< the request in flight is the INIT
  std::vector<std::uint8_t> init_wire_, ping_wire_, poll_wire_;

  Phase phase_ = Phase::stopped;
  bool in_flight_ = false;
  bool grid_pending_ = false;  ///< polling starts once the PING is answered or given up
  MonoTime sent_at_{};
  MonoTime next_slot_{};
  RequestEngineCounters counters_;
  std::optional<std::chrono::nanoseconds> last_latency_;
  std::optional<MonoTime> last_reply_at_;
  std::optional<IoError> last_error_;
};

std::string_view to_string(RequestEngine::Phase p);

class SilenceMonitor;  // operator_warnings.hpp

/// The status reply's `acquisition` block at `now`: the engine's phase and counters, its last
/// reply's latency and age, and the tracker-silence monitor's figures (tracker_silent_s null
/// while the monitor is stopped: the port is closed); poll_interval_s and silence_warning_s
/// from `acq`.
StatusAcquisition acquisition_status(const RequestEngine& engine, const SilenceMonitor& silence,
                                     const AcquisitionConfig& acq, MonoTime now);

}  // namespace nightsky
