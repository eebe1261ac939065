#include "nightsky/sim/capture_generator.hpp"

#include <cmath>
#include <cstdio>
#include <random>
#include <stdexcept>

#include "nightsky/capture/capture_event.hpp"
#include "nightsky/core/safe_output.hpp"
#include "nightsky/protocol/nsp.hpp"

namespace nightsky::sim {

namespace {

struct Emitter {
  CaptureWriter& w;
  std::uint64_t records = 0;
  void bytes(std::int64_t t_ns, CaptureRecord::Dir dir, const std::vector<std::uint8_t>& b) {
    w.append_bytes(t_ns, dir, b);
    ++records;
  }
};

constexpr std::int64_t ns_of(double s) {
  return static_cast<std::int64_t>(s * 1e9);
}

/// The capture's metadata: the simulated device, its rate and the seed.
CaptureMetadata capture_metadata(const GeneratorConfig& cfg) {
  char rate[32];
  std::snprintf(rate, sizeof rate, "%g", cfg.rate_hz);
  return {{"device", "nightsky-sim"},
          {"baud", "115200"},
          {"generator", "nightsky-sim capture generator"},
          {"rate_hz", rate},
          {"seed", std::to_string(cfg.sky.seed)}};
}

/// Closes the capture and renames it over its path; throws if any record was not written.
void close_and_commit(CaptureWriter& writer, AtomicOutput& out, const std::string& path) {
  writer.close();
  if (writer.status().last_errno != 0 && writer.status().backlog_bytes > 0)
    throw std::runtime_error("could not write " + path);
  if (writer.status().dropped_records > 0)
    throw std::runtime_error("could not write " + path + ": " +
                             std::to_string(writer.status().dropped_records) + " records lost");
  if (auto c = out.commit(); !c) throw std::runtime_error(c.error().message);
}

/// The sky's truth with the night's parameters and the faults asked and injected.
nlohmann::json truth_json(const GeneratorConfig& cfg, nlohmann::json truth,
                          const InjectedCounts& injected) {
  truth["start_utc"] = format_utc_iso(cfg.start);
  truth["duration_s"] = cfg.duration_s;
  truth["rate_hz"] = cfg.rate_hz;
  if (cfg.leap_midnight) truth["leap_midnight_utc"] = format_utc_iso(*cfg.leap_midnight);
  if (cfg.gap_s > 0.0) truth["gap"] = {{"start_s", cfg.gap_start_s}, {"duration_s", cfg.gap_s}};
  truth["injected"] = injected.to_json();
  truth["faults"] = {{"outlier", cfg.faults.outlier},
                     {"invalid", cfg.faults.invalid},
                     {"crc", cfg.faults.crc},
                     {"timeout", cfg.faults.timeout},
                     {"nack", cfg.faults.nack},
                     {"junk", cfg.faults.junk},
                     {"max_chunk", cfg.faults.max_chunk}};
  return truth;
}

}  // namespace

GeneratorResult generate_capture(const GeneratorConfig& cfg, const std::string& path) {
  // Into a temporary file renamed over `path` at the end (core/safe_output.hpp): a FIFO or a
  // device is refused before anything is written, and a failure leaves the old file as it was.
  auto out = AtomicOutput::open(path);
  if (!out) throw std::runtime_error(out.error().message);
  const std::string write_path =
      out->target().to_stdout ? "/proc/self/fd/" + std::to_string(out->fd()) : out->temp_path();
  auto opened = CaptureWriter::open(write_path, capture_metadata(cfg));
  if (!opened) throw std::runtime_error(opened.error().to_string());
  CaptureWriter& writer = opened.value();
  Emitter emit{writer};

  nsp::ProtocolConfig proto = cfg.protocol;
  if (cfg.telemetry) proto.selection |= nsp::kSelHardwareTelemetry;
  TrackerResponder tracker(cfg.sky, cfg.faults, proto, cfg.ident, cfg.variant);
  std::mt19937_64 rng(cfg.sky.seed * 7919 + 17);
  std::uniform_int_distribution<std::int64_t> jitter_ns(0, 2'000'000);  // host write jitter
  std::uniform_int_distribution<std::size_t> piece(1, 64);              // read sizes

  // A reply must arrive before the next request (half duplex): at high rates the latency shrinks.
  const double latency = std::min(cfg.reply_latency_s, 0.4 / cfg.rate_hz);
  // A reply trickles in at 115200 baud (~87 us per byte); reads return what has arrived.
  auto deliver = [&](std::int64_t t_first, const std::vector<std::uint8_t>& wire) {
    if (!cfg.split_reads) {
      emit.bytes(t_first + ns_of(8.7e-5 * static_cast<double>(wire.size())), CaptureRecord::Dir::rx,
                 wire);
      return;
    }
    std::size_t pos = 0;
    while (pos < wire.size()) {
      const std::size_t n = std::min(piece(rng), wire.size() - pos);
      pos += n;
      emit.bytes(t_first + ns_of(8.7e-5 * static_cast<double>(pos)), CaptureRecord::Dir::rx,
                 std::vector<std::uint8_t>(wire.begin() + static_cast<std::ptrdiff_t>(pos - n),
                                           wire.begin() + static_cast<std::ptrdiff_t>(pos)));
    }
  };
  auto transact = [&](std::int64_t t_ns, const nsp::Message& req) {
    emit.bytes(t_ns, CaptureRecord::Dir::tx, nsp::encode_message(req));
    const Reply reply = tracker.respond(UtcNs{t_ns}, req);
    std::vector<std::uint8_t> wire = reply.junk;
    for (const auto& f : reply.frames) wire.insert(wire.end(), f.begin(), f.end());
    if (!wire.empty()) deliver(t_ns + ns_of(latency), wire);
  };

  std::int64_t t = cfg.start.ns - ns_of(1.0);
  if (!cfg.session_id.empty()) {
    SessionEvent session;
    session.version = NIGHTSKY_VERSION;
    session.device = "nightsky-sim";
    session.id = cfg.session_id;
    writer.append_event(t - ns_of(0.1), format_event(session));
  }
  transact(t, nsp::make_init_request(proto));
  transact(t + ns_of(0.3), nsp::make_ping_request(proto));

  const auto n = static_cast<std::uint64_t>(std::floor(cfg.duration_s * cfg.rate_hz));
  const nsp::Message combination = nsp::make_combination_request(proto);
  for (std::uint64_t i = 0; i < n; ++i) {
    const double t_rel_s = static_cast<double>(i) / cfg.rate_hz;
    if (cfg.gap_s > 0.0 && t_rel_s >= cfg.gap_start_s && t_rel_s < cfg.gap_start_s + cfg.gap_s)
      continue;
    std::int64_t t_req =
        cfg.start.ns + ns_of(static_cast<double>(i) / cfg.rate_hz) + jitter_ns(rng);
    if (cfg.leap_midnight && t_req >= cfg.leap_midnight->ns) t_req -= kNsPerSecond;
    transact(t_req, combination);
  }
  close_and_commit(writer, *out, path);

  GeneratorResult res;
  res.records = emit.records;
  res.injected = tracker.counts();
  res.truth = truth_json(cfg, tracker.sky().truth_json(), res.injected);
  return res;
}

}  // namespace nightsky::sim
