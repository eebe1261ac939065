// The one place where the byte streams of the tracker link become sample outcomes. Live
// acquisition and capture replay both feed it the same (time, bytes) pairs in the same order
// (the capture holds exactly what the daemon fed), so their figures agree exactly. It never
// reads a clock and does no I/O (style.md "The serial path has three layers").
//
// Rules (stats-json.md `samples.rejected` / `link.bad_frames`, method.md section 7):
// - A host -> tracker COMBINATION or READ_RESULT request with P set opens a pending sample,
//   time-tagged with the tx time plus ProtocolConfig::latency_ns (capture-format.md). Half
//   duplex (st16-protocol.md "Physical"): at most one request is pending.
// - A pending sample closes exactly once: `solution` on a complete reply, `rejected/nack` on a
//   NACK, and `rejected/timeout` when the next request is sent or at finish() with no complete
//   reply -- `rejected/crc` instead if a corrupted frame (CRC mismatch, unparseable frame or
//   SLIP framing error) arrived while it was pending.
// - PING / INIT replies are outcomes but not samples. Other commands' replies are absorbed.
// - Junk, framing errors, CRC-failed frames and frames that answer nothing pending (wrong
//   address, wrong command code, nothing pending, e.g. a late reply after its request closed)
//   are link events, counted in bad_frames, never rejected samples.
// Limitation: a late reply to an older request with the *same* command code, arriving after the
// next request was sent, cannot be told from the new reply (NSP replies carry no request id).
#pragma once

#include "nightsky/protocol/layer.hpp"

#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <string>

#include "nightsky/core/rejection.hpp"
#include "nightsky/core/time.hpp"
#include "nightsky/protocol/combination.hpp"
#include "nightsky/protocol/protocol_config.hpp"
#include "nightsky/protocol/slip.hpp"

namespace nightsky::nsp {

struct LinkOutcome {
  enum class Kind : std::uint8_t { solution, rejected, ping_reply, init_reply };
  Kind kind = Kind::rejected;
  UtcNs t_request;  ///< tx time of the request + latency_ns: the sample's time tag
  UtcNs t_closed;   ///< time of the rx / tx / finish() event that closed the request
  Rejection reason = Rejection::timeout;  ///< kind == rejected: crc, timeout or nack
  std::uint8_t command = 0;               ///< the request's command code
  TrackerSolution solution;               ///< kind == solution: the fields as sent
  std::string ident;                      ///< kind == ping_reply: identification string
  bool ack = true;                        ///< ping_reply / init_reply: A bit of the reply
};

struct LinkCounters {
  /// Link events (stats-json.md link.bad_frames): the sum of the five breakdown counters below.
  std::uint64_t bad_frames = 0;
  std::uint64_t crc_errors = 0;  ///< rx frames with a CRC mismatch (also in parse_errors)
  std::uint64_t frames_ok = 0;   ///< rx frames that parsed with a good CRC
  std::uint64_t requests = 0;    ///< host -> tracker messages sent
  std::uint64_t replies = 0;     ///< requests answered (complete reply, NACK, PING/INIT reply)
  std::uint64_t bytes_rx = 0;
  std::uint64_t bytes_tx = 0;

  // Breakdown of bad_frames.
  std::uint64_t junk_runs = 0;         ///< bytes before the first FEND of the rx stream
  std::uint64_t framing_errors = 0;    ///< SLIP bad escape or oversize
  std::uint64_t parse_errors = 0;      ///< rx frames too short, oversize or CRC mismatch
  std::uint64_t stray_frames = 0;      ///< good frames answering nothing pending / wrong address
  std::uint64_t truncated_frames = 0;  ///< an rx frame cut off by finish()

  // Samples (COMBINATION / READ_RESULT requests with P set) and how they closed.
  std::uint64_t sample_requests = 0;
  std::uint64_t solutions = 0;
  std::uint64_t nacks = 0;
  std::uint64_t timeouts = 0;
  std::uint64_t crc_rejections = 0;

  // Host side (not link events: the host's own bytes).
  std::uint64_t tx_bad = 0;              ///< tx bytes that did not decode into a valid message
  std::uint64_t tx_other = 0;            ///< valid tx messages not host -> tracker
  std::uint64_t unanswered_control = 0;  ///< PING / INIT / other requests closed with no reply
};

class LinkTracker {
 public:
  using Sink = std::function<void(const LinkOutcome&)>;

  /// sink receives each outcome, synchronously, from inside on_tx / on_rx / finish; it must not
  /// call back into this tracker's on_tx / on_rx / finish.
  LinkTracker(const ProtocolConfig& cfg, Sink sink);
  /// A copy of `other`'s state (decoders, counters, the pending request) that gives its outcomes
  /// to `sink`: a look-ahead that leaves `other` as it was (nightskyd's night boundary).
  LinkTracker(const LinkTracker& other, Sink sink);
  LinkTracker& operator=(const LinkTracker&) = delete;

  /// Bytes the host wrote; t = when the write finished.
  void on_tx(UtcNs t, std::span<const std::uint8_t> wire);
  /// Bytes one read returned; t = when the read returned.
  void on_rx(UtcNs t, std::span<const std::uint8_t> wire);
  /// End of the streams (end of capture, port closed): closes the pending request and resets the
  /// decoders, so the tracker can be reused for the next stream (bytes before its first FEND are
  /// junk again). Live and replay must call it at the same points.
  void finish();

  const LinkCounters& counters() const noexcept { return counters_; }
  bool request_pending() const noexcept { return active_; }
  /// Time tag of the pending request, if any.
  std::optional<UtcNs> pending_t_request() const noexcept;
  const ProtocolConfig& config() const noexcept { return cfg_; }

 private:
  LinkTracker(const LinkTracker&) = default;  // keeps the sink: only with a new one, above
  enum class PendingKind : std::uint8_t { sample, ping, init, other };

  void handle_tx_frame(UtcNs t, std::span<const std::uint8_t> frame);
  void handle_rx_frame(UtcNs t, std::span<const std::uint8_t> frame);
  void rx_link_event(std::uint64_t& breakdown);
  void close_unanswered(UtcNs t);
  /// An outcome of the pending request, closed at t.
  LinkOutcome outcome(UtcNs t, LinkOutcome::Kind kind) const;
  void emit_rejected(UtcNs t, Rejection reason);

  ProtocolConfig cfg_;
  Sink sink_;
  SlipDecoder tx_decoder_;
  SlipDecoder rx_decoder_;
  LinkCounters counters_;
  UtcNs last_t_;  ///< latest time seen, for finish()

  // The pending request (half duplex: at most one).
  bool active_ = false;
  PendingKind kind_ = PendingKind::other;
  std::uint8_t command_ = 0;
  UtcNs t_request_;
  bool corrupt_seen_ = false;  ///< a corrupted rx frame arrived while pending
  std::string ident_;          ///< PING reply text so far
  ResultAssembler assembler_;
};

}  // namespace nightsky::nsp
