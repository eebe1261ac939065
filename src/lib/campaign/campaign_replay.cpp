#include "nightsky/campaign/campaign_replay.hpp"

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <exception>
#include <thread>

#include "nightsky/config/replay_config.hpp"
#include "nightsky/core/exit_codes.hpp"
#include "nightsky/pipeline/pipeline.hpp"
#include "nightsky/pipeline/replay.hpp"

namespace nightsky {

namespace {

int exit_code_for(const CaptureError& e) {
  return e.errno_value == 0 ? kExitDataErr : e.errno_value == ENOENT ? kExitNoInput : kExitIoErr;
}

/// The steps of nightsky-replay's main, for one night.
CampaignNight replay_night(const CampaignNightInput& in, const CampaignOptions& options,
                           bool decompress_thread) {
  CampaignNight night;
  night.input = in;
  if (!in.error.empty()) {
    night.error = in.error;
    night.exit_code = in.exit_code;
    return night;
  }
  const auto found = find_recorded_config(in.captures);
  if (!found) {
    night.error = found.error().to_string();
    night.exit_code = exit_code_for(found.error());
    return night;
  }
  ReplayConfig rc;
  try {
    rc = resolve_replay_config(found.value(), options.config_path, options.apply_flags);
  } catch (const ConfigError& e) {
    // --config and the flags were checked before the campaign started: what fails here is the
    // configuration recorded in this night's capture, i.e. its data.
    night.error = std::string("configuration error: ") + e.what();
    night.exit_code = kExitDataErr;
    return night;
  }
  night.notes = rc.notes;

  Pipeline pipeline(rc.config, Pipeline::Source::replay);
  pipeline.set_config_provenance(rc.provenance);
  // No sample hook: the temperature range comes from the estimator's thermal accumulator, which
  // sees the same samples (accepted, with telemetry); a hook cost a measurable share of the
  // replay (docs/performance.md).
  CaptureReaderOptions reader;
  reader.decompress_thread = decompress_thread;
  auto rep = replay_captures(in.captures, pipeline, {}, reader);
  if (!rep) {
    night.error = rep.error().to_string();
    night.exit_code = exit_code_for(rep.error());
    return night;
  }
  pipeline.finish();
  night.warnings = rep.value().warnings;
  if (rep.value().skipped_records)
    night.warnings.push_back(std::to_string(rep.value().skipped_records) +
                             " records of unknown type skipped");
  night.stats = pipeline.stats_snapshot();
  night.temperature_degC = pipeline.estimator().temperature_range_degC();
  night.ok = true;
  return night;
}

}  // namespace

unsigned campaign_workers(const CampaignOptions& options, std::size_t nights) {
  unsigned n = options.workers != 0 ? options.workers : std::thread::hardware_concurrency();
  n = std::max(1u, n);
  return static_cast<unsigned>(std::min<std::size_t>(n, std::max<std::size_t>(nights, 1)));
}

std::vector<CampaignNight> replay_campaign(const std::vector<CampaignNightInput>& nights,
                                           const CampaignOptions& options) {
  std::vector<CampaignNight> out(nights.size());
  std::atomic<std::size_t> next{0};
  // A night's decompression gets a thread of its own only when there are cores to spare (fewer
  // nights than cores); otherwise every core already replays a night.
  const bool spare_cores = nights.size() < std::max(1u, std::thread::hardware_concurrency());
  auto work = [&] {
    for (std::size_t i = next++; i < nights.size(); i = next++) {
      try {
        out[i] = replay_night(nights[i], options, spare_cores);
      } catch (const std::exception& e) {
        // Out of memory and the like: this night fails, the others go on.
        out[i] = CampaignNight{};
        out[i].input = nights[i];
        out[i].error = std::string("replay failed: ") + e.what();
        out[i].exit_code = kExitIoErr;
      }
    }
  };
  const unsigned n = campaign_workers(options, nights.size());
  if (n <= 1) {
    work();
    return out;
  }
  std::vector<std::thread> threads;
  threads.reserve(n);
  for (unsigned k = 0; k < n; ++k) threads.emplace_back(work);
  for (auto& t : threads) t.join();
  return out;
}

int campaign_exit_status(const std::vector<CampaignNight>& nights) {
  auto any = [&](int code) {
    return std::any_of(nights.begin(), nights.end(),
                       [&](const CampaignNight& n) { return !n.ok && n.exit_code == code; });
  };
  for (int code : {kExitDataErr, kExitNoInput, kExitIoErr})
    if (any(code)) return code;
  for (const CampaignNight& n : nights)
    if (n.ok && n.stats.earth_rate.check == "fail") return kExitFailed;
  return kExitOk;
}

}  // namespace nightsky
