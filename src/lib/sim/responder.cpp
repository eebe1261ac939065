#include "nightsky/sim/responder.hpp"

#include <algorithm>
#include <cmath>

#include "nightsky/protocol/combination.hpp"
#include "nightsky/protocol/little_endian.hpp"
#include "nightsky/protocol/temperature.hpp"

namespace nightsky::sim {

nlohmann::json InjectedCounts::to_json() const {
  return {{"requests", requests}, {"good", good},
          {"outlier", outlier},   {"invalid", invalid},
          {"crc", crc},           {"timeout", timeout},
          {"nack", nack},         {"junk_bursts", junk_bursts}};
}

TrackerResponder::TrackerResponder(const SkyConfig& sky, const FaultModel& faults,
                                   const nsp::ProtocolConfig& protocol, std::string ident,
                                   TrackerVariant variant)
    : sky_(sky),
      faults_(faults),
      protocol_(protocol),
      ident_(std::move(ident)),
      variant_(std::move(variant)),
      rng_(sky.seed ^ 0x9E3779B97F4A7C15ULL) {
  protocol_.image_base_offset = variant_.image_base_offset;
}

std::int16_t TrackerResponder::detector_temp_raw(UtcNs t) {
  // The telemetry's unit (protocol_config.hpp); the simulated detector follows the sky model's
  // temperature profile, which also drives the thermo-elastic error.
  return nsp::detector_temp_raw(variant_.detector_temp, sky_.detector_temp_degC(t));
}

Reply TrackerResponder::respond(UtcNs t, const nsp::Message& request) {
  const std::uint8_t cmd = nsp::mcf_command(request.mcf);
  Reply r;
  if (request.dst != protocol_.tracker_address) return r;  // not for us: silence
  if (booting_until_) {
    if (t < *booting_until_) return r;  // still leaving the boot loader: silence
    booting_until_.reset();
  }
  switch (cmd) {
    case nsp::kCmdPing:
      r.frames.push_back(nsp::make_ping_reply(protocol_, ident_));
      return r;
    case nsp::kCmdInit:
      r.frames.push_back(nsp::make_init_reply(protocol_, true));
      if (variant_.init_boot_ms > 0.0) {
        booting_until_ =
            UtcNs{t.ns + static_cast<std::int64_t>(std::llround(variant_.init_boot_ms * 1e6))};
      }
      return r;
    case nsp::kCmdCombination: {
      std::uint32_t selection = protocol_.selection;
      if (request.data.size() >= 4)
        selection = static_cast<std::uint32_t>(request.data[1]) |
                    (static_cast<std::uint32_t>(request.data[2]) << 8) |
                    (static_cast<std::uint32_t>(request.data[3]) << 16);
      if (!request.data.empty() &&
          std::find(variant_.nack_go_flags.begin(), variant_.nack_go_flags.end(),
                    request.data[0]) != variant_.nack_go_flags.end()) {
        r.frames.push_back(nsp::make_reply(protocol_, cmd, false, true, {}));
        return r;
      }
      return combination(t, selection);
    }
    case nsp::kCmdReadResult:
      return read_result(request);
    default:
      r.frames.push_back(nsp::make_reply(protocol_, cmd, false, true, {}));
      return r;
  }
}

Reply TrackerResponder::combination(UtcNs t, std::uint32_t selection) {
  if (!t0_) t0_ = t;
  ++counts_.requests;
  Reply r;
  if (uniform_(rng_) < faults_.junk) {
    ++counts_.junk_bursts;
    std::uniform_int_distribution<int> byte(0, 255), len(1, 40);
    const int n = len(rng_);
    for (int i = 0; i < n; ++i) {
      auto b = static_cast<std::uint8_t>(byte(rng_));
      if (b == nsp::kFend) b = 0x55;  // junk between frames holds no frame delimiter
      r.junk.push_back(b);
    }
  }
  // One fault at most per sample, drawn in a fixed order from one uniform number.
  const double u = uniform_(rng_);
  double edge = 0.0;
  auto pick = [&](double p) {
    const bool hit = u >= edge && u < edge + p;
    edge += p;
    return hit;
  };
  const bool timeout = pick(faults_.timeout);
  const bool nack = pick(faults_.nack);
  const bool crc = pick(faults_.crc);
  const bool invalid = pick(faults_.invalid);
  const bool outlier = pick(faults_.outlier);

  // The attitude is computed whatever happens, so the noise sequence does not depend on faults.
  nsp::TrackerSolution s;
  s.sequence = ++sequence_;
  s.q_raw = outlier ? sky_.outlier_quaternion(t) : sky_.reported_quaternion(t);
  s.return_code = 0x1F | nsp::kRcConsistentSolution;
  if (invalid) s.return_code &= ~nsp::kRcConsistentSolution;
  s.omega_rad_s = sky_.angular_velocity_body();
  s.epoch_s = seconds_between(*t0_, t) + 1000.0;  // the tracker's own clock, arbitrary origin
  if (selection & nsp::kSelHardwareTelemetry) {
    // Processor: 350 raw counts under nightsky's reading (as before); COSMOS's formula encodes
    // 10 deg C above the detector.
    const std::uint16_t processor =
        variant_.processor_temp.formula == nsp::TempFormula::cosmos
            ? nsp::processor_temp_raw(variant_.processor_temp, sky_.detector_temp_degC(t) + 10.0)
            : std::uint16_t{350};
    s.hw = nsp::HardwareTelemetry{detector_temp_raw(t), processor, 0};
  }
  // The stored result READ_RESULT returns (every known field).
  stored_image_ = nsp::encode_result_image(s, 0x03F);
  if (timeout) {
    ++counts_.timeout;
    return r;
  }
  if (nack) {
    ++counts_.nack;
    r.frames = nsp::make_combination_reply_frames(protocol_, s, selection, 0, false);
    return r;
  }
  const std::size_t chunk = faults_.max_chunk == 0 ? protocol_.max_data_bytes : faults_.max_chunk;
  r.frames = nsp::make_combination_reply_frames(protocol_, s, selection, chunk, true);
  if (crc) {
    ++counts_.crc;
    // Flip bits of one byte inside a frame, never a FEND or escape byte, and never producing
    // one: the frame survives SLIP and fails its CRC.
    auto& f = r.frames[std::uniform_int_distribution<std::size_t>(0, r.frames.size() - 1)(rng_)];
    for (int tries = 0; tries < 100; ++tries) {
      const std::size_t i = std::uniform_int_distribution<std::size_t>(1, f.size() - 2)(rng_);
      const auto flipped = static_cast<std::uint8_t>(f[i] ^ 0x10);
      auto special = [](std::uint8_t b) {
        return b == nsp::kFend || b == nsp::kFesc || b == nsp::kTfend || b == nsp::kTfesc;
      };
      if (special(f[i]) || special(flipped) || special(f[i - 1])) continue;
      f[i] = flipped;
      break;
    }
    return r;
  }
  if (invalid) {
    ++counts_.invalid;
  } else if (outlier) {
    ++counts_.outlier;
  } else {
    ++counts_.good;
  }
  return r;
}

Reply TrackerResponder::read_result(const nsp::Message& request) {
  Reply r;
  if (request.data.size() != nsp::kReadResultRequestBytes || stored_image_.empty()) {
    r.frames.push_back(nsp::make_reply(protocol_, nsp::kCmdReadResult, false, true, {}));
    return r;
  }
  const std::size_t address = request.data[0] | (std::size_t{request.data[1]} << 8);
  const std::size_t length = request.data[2] | (std::size_t{request.data[3]} << 8);
  const std::size_t chunk = faults_.max_chunk == 0 ? protocol_.max_data_bytes : faults_.max_chunk;
  r.frames = nsp::make_read_result_reply_frames(protocol_, stored_image_, address, length, chunk);
  return r;
}

}  // namespace nightsky::sim
