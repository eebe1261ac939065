#include "nightsky/daemon/probe_link.hpp"

#include <poll.h>
#include <time.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <memory>
#include <thread>

#include "nightsky/capture/capture_event.hpp"
#include "nightsky/capture/capture_writer.hpp"
#include "nightsky/daemon/serial_port.hpp"
#include "nightsky/protocol/link_tracker.hpp"
#include "nightsky/protocol/nsp.hpp"

namespace nightsky {
namespace {

std::int64_t clock_ns(clockid_t c) {
  timespec ts{};
  ::clock_gettime(c, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

std::int64_t ns_of(double s) {
  return static_cast<std::int64_t>(s * 1e9);
}

/// The link as the probe sees it: the port, the capture, and one LinkTracker per candidate image
/// base (the request is over when any of them has closed it).
class ProbeLink {
 public:
  ProbeLink(SerialPort& port, const nsp::ProtocolConfig& proto, const std::vector<int>& bases,
            CaptureWriter* writer, ProbeLinkResult& out)
      : port_(port), writer_(writer), out_(out) {
    std::vector<int> all{proto.image_base_offset};
    for (int b : bases)
      if (std::find(all.begin(), all.end(), b) == all.end()) all.push_back(b);
    for (int b : all) {
      nsp::ProtocolConfig p = proto;
      p.image_base_offset = b;
      trackers_.push_back(std::make_unique<nsp::LinkTracker>(p, [this](const nsp::LinkOutcome& o) {
        if (!closed_) last_ = o;
        closed_ = true;
      }));
    }
  }

  void record(CaptureRecord r) {
    if (writer_ != nullptr) writer_->append(r);
    out_.records.push_back(std::move(r));
  }
  void event(const CaptureEvent& ev) {
    CaptureRecord r;
    r.t_ns = clock_ns(CLOCK_REALTIME);
    r.dir = CaptureRecord::Dir::ev;
    r.type = "ev";
    r.text = format_event(ev);
    record(std::move(r));
  }

  /// Sends `m` and waits for its reply (any candidate) or the timeout. The outcome that closed
  /// it (nullopt: none in time), and the request -> reply time.
  std::optional<nsp::LinkOutcome> exchange(const nsp::Message& m, double timeout_s,
                                           double& latency_s) {
    const auto wire = nsp::encode_message(m);
    closed_ = false;
    last_.reset();
    if (auto w = port_.write_all(wire); !w) return std::nullopt;
    const std::int64_t sent_mono = clock_ns(CLOCK_MONOTONIC);
    CaptureRecord tx;
    tx.t_ns = clock_ns(CLOCK_REALTIME);
    tx.dir = CaptureRecord::Dir::tx;
    tx.type = "tx";
    tx.bytes.assign(wire.begin(), wire.end());
    for (auto& t : trackers_) t->on_tx(UtcNs{tx.t_ns}, wire);
    // A tracker with a wrong base may have closed the previous request just now (a timeout).
    closed_ = false;
    last_.reset();
    record(std::move(tx));
    const std::int64_t deadline = sent_mono + ns_of(timeout_s);
    std::array<std::uint8_t, 4096> buf{};
    while (!closed_) {
      const std::int64_t now = clock_ns(CLOCK_MONOTONIC);
      if (now >= deadline) break;
      pollfd p{port_.fd(), POLLIN, 0};
      const int ms = static_cast<int>(std::max<std::int64_t>(1, (deadline - now) / 1'000'000));
      if (::poll(&p, 1, ms) <= 0) continue;
      const ReadResult r = port_.read_some(buf);
      if (r.status == ReadResult::Status::hangup || r.status == ReadResult::Status::error) break;
      if (r.status != ReadResult::Status::data) continue;
      CaptureRecord rx;
      rx.t_ns = clock_ns(CLOCK_REALTIME);
      rx.dir = CaptureRecord::Dir::rx;
      rx.type = "rx";
      rx.bytes.assign(buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(r.bytes));
      for (auto& t : trackers_) t->on_rx(UtcNs{rx.t_ns}, std::span(buf.data(), r.bytes));
      record(std::move(rx));
    }
    latency_s = static_cast<double>(clock_ns(CLOCK_MONOTONIC) - sent_mono) * 1e-9;
    return last_;
  }

 private:
  SerialPort& port_;
  CaptureWriter* writer_;
  ProbeLinkResult& out_;
  std::vector<std::unique_ptr<nsp::LinkTracker>> trackers_;
  bool closed_ = false;
  std::optional<nsp::LinkOutcome> last_;
};

std::string outcome_text(const std::optional<nsp::LinkOutcome>& o) {
  if (!o) return "timeout";
  if (o->kind == nsp::LinkOutcome::Kind::solution) return "ack";
  if (o->kind == nsp::LinkOutcome::Kind::rejected) {
    if (o->reason == Rejection::nack) return "nack";
    if (o->reason == Rejection::crc) return "crc";
  }
  return "timeout";
}

}  // namespace

ProbeLinkResult run_probe_link(const Config& cfg, const ProbeLinkOptions& opt,
                               const volatile bool* stop) {
  ProbeLinkResult out;
  auto port = SerialPort::open(cfg.acquisition.device, cfg.acquisition.baud);
  if (!port) {
    out.open_error = port.error();
    return out;
  }
  out.device_description = describe(port->info());
  std::optional<CaptureWriter> writer;
  if (!opt.capture_path.empty()) {
    auto w = CaptureWriter::open(opt.capture_path, {{"device", cfg.acquisition.device},
                                                    {"baud", std::to_string(cfg.acquisition.baud)},
                                                    {"generator", "nightsky-probe"}});
    if (!w) {
      out.capture_error = IoError{w.error().errno_value, w.error().to_string()};
      return out;
    }
    writer.emplace(std::move(w.value()));
  }
  const nsp::ProtocolConfig& proto = cfg.tracker.protocol;
  ProbeLink link(*port, proto, opt.image_bases, writer ? &*writer : nullptr, out);
  // The reading the bytes were sent under, so that the capture replays as it was probed.
  link.event(ConfigEvent{NIGHTSKY_VERSION, to_toml(cfg)});
  const auto stopped = [&] { return stop != nullptr && *stop; };
  double latency = 0.0;

  if (cfg.acquisition.send_init) {
    const auto init = link.exchange(nsp::make_init_request(proto), opt.reply_timeout_s, latency);
    out.init_answered = init && init->kind == nsp::LinkOutcome::Kind::init_reply;
    std::this_thread::sleep_for(
        std::chrono::microseconds(static_cast<std::int64_t>(proto.init_to_ping_delay_ms * 1e3)));
  }
  for (int i = 0; i < 3 && !out.ping_answered && !stopped(); ++i) {
    const auto ping = link.exchange(nsp::make_ping_request(proto), opt.reply_timeout_s, latency);
    if (ping && ping->kind == nsp::LinkOutcome::Kind::ping_reply) {
      out.ping_answered = true;
      out.ident = ping->ident;
    }
  }

  const std::uint32_t selection =
      (proto.selection | nsp::kSelHardwareTelemetry) & nsp::kSelectionWireMask;
  std::vector<std::uint8_t> flags{proto.go_flags};
  if (opt.go_fallback != proto.go_flags) flags.push_back(opt.go_fallback);
  for (std::uint8_t f : flags) {
    // A timeout or a CRC error says nothing of the flags: a few tries before the next.
    std::string what;
    for (int i = 0; i < 3 && !stopped(); ++i) {
      const auto o = link.exchange(nsp::make_combination_request(proto, f, selection),
                                   opt.reply_timeout_s, latency);
      what = outcome_text(o);
      if (what == "ack" || what == "nack") break;
    }
    out.go_attempts.push_back({f, what});
    if (what == "ack") {
      out.go_acked = f;
      break;
    }
    if (what != "nack") break;  // no answer at all: a fallback would prove nothing
  }

  if (out.go_acked) {
    const nsp::Message poll = nsp::make_combination_request(proto, *out.go_acked, selection);
    const std::int64_t period = ns_of(opt.poll_interval_s);
    const std::int64_t t0 = clock_ns(CLOCK_MONOTONIC);
    const std::int64_t end = t0 + ns_of(opt.duration_s);
    std::int64_t slot = t0;
    while (!stopped()) {
      const std::int64_t now = clock_ns(CLOCK_MONOTONIC);
      if (now >= end) break;
      if (now < slot) {
        std::this_thread::sleep_for(std::chrono::nanoseconds(slot - now));
        continue;
      }
      slot += period * (1 + (now - slot) / period);  // the next slot not yet passed
      ++out.polls;
      const auto o = link.exchange(poll, opt.reply_timeout_s, latency);
      if (o && (o->kind == nsp::LinkOutcome::Kind::solution ||
                (o->kind == nsp::LinkOutcome::Kind::rejected && o->reason == Rejection::nack))) {
        ++out.answered;
        out.latencies_s.push_back(latency);
      }
    }
  }
  if (writer) {
    writer->sync();
    if (!writer->status().ok)
      out.capture_error = IoError{writer->status().last_errno, "cannot write " + opt.capture_path};
    writer->close();
  }
  return out;
}

}  // namespace nightsky
