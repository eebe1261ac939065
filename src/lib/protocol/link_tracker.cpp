#include "nightsky/protocol/link_tracker.hpp"

#include <algorithm>
#include <cassert>
#include <utility>

#include "nightsky/protocol/nsp.hpp"

namespace nightsky::nsp {
namespace {

std::uint32_t load_selection(const std::uint8_t* p) noexcept {
  return static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8) |
         (static_cast<std::uint32_t>(p[2]) << 16);
}

/// The known fields lying wholly inside image bytes [address, address + length).
std::uint32_t fields_in_range(std::size_t address, std::size_t length) noexcept {
  std::uint32_t sel = 0;
  for (const ResultField& f : kResultFields) {
    if (f.offset >= address && f.offset + f.bytes <= address + length) sel |= f.selection_bit;
  }
  return sel;
}

/// The selection a result request asked for. COMBINATION: GO flags then 3 selection bytes
/// (st16-protocol.md "Commands used here"). READ_RESULT: u16 LE address + u16 LE length (the one
/// layout, docs/protocol.md "READ_RESULT"): the known fields inside that range; a request of
/// another length falls back to the configured selection.
std::uint32_t request_selection(const ProtocolConfig& cfg, std::uint8_t command,
                                std::span<const std::uint8_t> data) noexcept {
  if (command == kCmdCombination && data.size() >= 1 + kSelectionWireBytes) {
    return load_selection(data.data() + 1);
  }
  if (command == kCmdReadResult && data.size() == kReadResultRequestBytes) {
    return fields_in_range(data[0] | (std::size_t{data[1]} << 8),
                           data[2] | (std::size_t{data[3]} << 8));
  }
  return cfg.selection & kSelectionWireMask;
}

}  // namespace

LinkTracker::LinkTracker(const ProtocolConfig& cfg, Sink sink)
    : cfg_(cfg),
      sink_(std::move(sink)),
      tx_decoder_(max_message_bytes(cfg.max_data_bytes)),
      rx_decoder_(max_message_bytes(cfg.max_data_bytes)) {
  assembler_.set_image_base(cfg.image_base_offset);
}

LinkTracker::LinkTracker(const LinkTracker& other, Sink sink) : LinkTracker(other) {
  sink_ = std::move(sink);
}

std::optional<UtcNs> LinkTracker::pending_t_request() const noexcept {
  if (!active_) return std::nullopt;
  return t_request_;
}

void LinkTracker::on_tx(UtcNs t, std::span<const std::uint8_t> wire) {
  counters_.bytes_tx += wire.size();
  last_t_ = std::max(last_t_, t);
  tx_decoder_.feed(
      wire, [&](std::span<const std::uint8_t> frame) { handle_tx_frame(t, frame); },
      [&](SlipError) { ++counters_.tx_bad; });
}

void LinkTracker::on_rx(UtcNs t, std::span<const std::uint8_t> wire) {
  counters_.bytes_rx += wire.size();
  last_t_ = std::max(last_t_, t);
  rx_decoder_.feed(
      wire, [&](std::span<const std::uint8_t> frame) { handle_rx_frame(t, frame); },
      [&](SlipError e) {
        rx_link_event(e == SlipError::junk ? counters_.junk_runs : counters_.framing_errors);
        // A frame mangled in transit is as much a corrupted reply as a CRC mismatch; initial
        // junk is not (it predates the stream).
        if (e != SlipError::junk) corrupt_seen_ = true;
      });
}

void LinkTracker::finish() {
  if (rx_decoder_.has_partial_frame()) rx_link_event(counters_.truncated_frames);
  if (tx_decoder_.has_partial_frame()) ++counters_.tx_bad;
  close_unanswered(last_t_);
  tx_decoder_.reset();
  rx_decoder_.reset();
}

void LinkTracker::rx_link_event(std::uint64_t& breakdown) {
  ++counters_.bad_frames;
  ++breakdown;
}

LinkOutcome LinkTracker::outcome(UtcNs t, LinkOutcome::Kind kind) const {
  // Built only when one is emitted: most rx frames (the chunks before the last) emit none.
  LinkOutcome o;
  o.kind = kind;
  o.t_request = t_request_;
  o.t_closed = t;
  o.command = command_;
  return o;
}

void LinkTracker::emit_rejected(UtcNs t, Rejection reason) {
  LinkOutcome o = outcome(t, LinkOutcome::Kind::rejected);
  o.reason = reason;
  switch (reason) {
    case Rejection::nack:
      ++counters_.nacks;
      break;
    case Rejection::crc:
      ++counters_.crc_rejections;
      break;
    default:
      ++counters_.timeouts;
      break;
  }
  sink_(o);
}

void LinkTracker::close_unanswered(UtcNs t) {
  if (!active_) return;
  active_ = false;
  if (kind_ == PendingKind::sample) {
    emit_rejected(t, corrupt_seen_ ? Rejection::crc : Rejection::timeout);
  } else {
    ++counters_.unanswered_control;
  }
}

void LinkTracker::handle_tx_frame(UtcNs t, std::span<const std::uint8_t> frame) {
  const auto m = parse_message_view(frame, cfg_.max_data_bytes);
  if (!m) {
    ++counters_.tx_bad;
    return;
  }
  if (m->dst != cfg_.tracker_address || m->src != cfg_.host_address) {
    ++counters_.tx_other;  // e.g. another device on the RS-485 bus
    return;
  }
  ++counters_.requests;
  close_unanswered(t);  // half duplex: a new request means the old one will not be answered
  if (!mcf_poll(m->mcf)) return;  // no reply wanted (st16-protocol.md "MCF bits")

  command_ = mcf_command(m->mcf);
  t_request_ = UtcNs{t.ns + cfg_.latency_ns};
  corrupt_seen_ = false;
  active_ = true;
  switch (command_) {
    case kCmdCombination:
    case kCmdReadResult:
      kind_ = PendingKind::sample;
      ++counters_.sample_requests;
      assembler_.reset(request_selection(cfg_, command_, m->data));
      break;
    case kCmdPing:
      kind_ = PendingKind::ping;
      ident_.clear();
      break;
    case kCmdInit:
      kind_ = PendingKind::init;
      break;
    default:
      kind_ = PendingKind::other;
      break;
  }
}

void LinkTracker::handle_rx_frame(UtcNs t, std::span<const std::uint8_t> frame) {
  const auto m = parse_message_view(frame, cfg_.max_data_bytes);
  if (!m) {
    if (m.error() == ParseError::crc_mismatch) ++counters_.crc_errors;
    rx_link_event(counters_.parse_errors);
    corrupt_seen_ = true;  // only read while a sample is pending; reset when one opens
    return;
  }
  ++counters_.frames_ok;
  if (m->dst != cfg_.host_address || m->src != cfg_.tracker_address || !active_ ||
      mcf_command(m->mcf) != command_) {
    rx_link_event(counters_.stray_frames);
    return;
  }
  const bool final_frame = mcf_poll(m->mcf);

  if (!mcf_ack(m->mcf)) {  // NACK closes the request whatever else the frame holds
    active_ = false;
    ++counters_.replies;
    switch (kind_) {
      case PendingKind::sample:
        emit_rejected(t, Rejection::nack);
        return;
      case PendingKind::ping: {
        LinkOutcome o = outcome(t, LinkOutcome::Kind::ping_reply);
        o.ack = false;
        sink_(o);
        return;
      }
      case PendingKind::init: {
        LinkOutcome o = outcome(t, LinkOutcome::Kind::init_reply);
        o.ack = false;
        sink_(o);
        return;
      }
      case PendingKind::other:
        return;
    }
    return;
  }

  switch (kind_) {
    case PendingKind::sample: {
      if (assembler_.add_chunk(m->data, final_frame) != ResultAssembler::ChunkStatus::accepted) {
        rx_link_event(counters_.stray_frames);
        return;
      }
      if (!assembler_.complete()) return;
      auto s = parse_result_image(assembler_.image(), assembler_.selection());
      assert(s.has_value());  // the assembler's image always holds every known field
      active_ = false;
      ++counters_.replies;
      ++counters_.solutions;
      LinkOutcome o = outcome(t, LinkOutcome::Kind::solution);
      o.solution = *s;
      sink_(o);
      return;
    }
    case PendingKind::ping: {
      ident_.append(reinterpret_cast<const char*>(m->data.data()), m->data.size());
      if (!final_frame) return;
      active_ = false;
      ++counters_.replies;
      LinkOutcome o = outcome(t, LinkOutcome::Kind::ping_reply);
      o.ident = std::move(ident_);
      ident_.clear();
      sink_(o);
      return;
    }
    case PendingKind::init:
    case PendingKind::other: {
      if (!final_frame) return;
      active_ = false;
      ++counters_.replies;
      if (kind_ == PendingKind::init) sink_(outcome(t, LinkOutcome::Kind::init_reply));
      return;
    }
  }
}

}  // namespace nightsky::nsp
