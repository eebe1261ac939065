#include "nightsky/joint/joint_replay.hpp"

#include <cmath>
#include <filesystem>
#include <limits>
#include <memory>

#include "nightsky/capture/capture_reader.hpp"
#include "nightsky/config/replay_config.hpp"
#include "nightsky/core/units.hpp"
#include "nightsky/joint/epoch_pairing.hpp"
#include "nightsky/pipeline/pipeline.hpp"
#include "nightsky/pipeline/stats_json.hpp"

namespace nightsky {

Mat3 enu_from_itrs(double latitude_deg, double longitude_deg) {
  const double phi = latitude_deg * kRadPerDeg;
  const double lam = longitude_deg * kRadPerDeg;
  Mat3 C;
  C << -std::sin(lam), std::cos(lam), 0.0,                                            //
      -std::sin(phi) * std::cos(lam), -std::sin(phi) * std::sin(lam), std::cos(phi),  //
      std::cos(phi) * std::cos(lam), std::cos(phi) * std::sin(lam), std::sin(phi);
  return C;
}

Verdict judge_own_noise(const std::array<HatFigure, 3>& own, std::uint64_t epochs,
                        double elapsed_hours, const SpecConfig& spec) {
  std::array<AxisEvidence, 3> ev;
  for (std::size_t a = 0; a < 3; ++a) {
    const HatFigure& h = own[a];
    ev[a].count = epochs;
    ev[a].elapsed_hours = elapsed_hours;
    if (h.significant && h.std_rad && h.ci95_rad) {
      ev[a].std_dev = *h.std_rad * kArcsecPerRad;
      ev[a].ci = {h.ci95_rad->lower * kArcsecPerRad, h.ci95_rad->upper * kArcsecPerRad};
      ev[a].n_eff = h.n_eff;
    }
  }
  Verdict v = judge(ev, spec.cross_boresight_1sigma_arcsec, spec.boresight_1sigma_arcsec);
  // An upper bound: below the spec it passes (the own noise is at most u); above, nothing is
  // decided (the noise may be anywhere below u).
  v.reasons.clear();
  for (std::size_t a = 0; a < 3; ++a) {
    const HatFigure& h = own[a];
    if (h.significant || !h.upper_bound_rad) continue;
    const double s = a == 2 ? spec.boresight_1sigma_arcsec : spec.cross_boresight_1sigma_arcsec;
    const double u = *h.upper_bound_rad * kArcsecPerRad;
    v.axis[a] = u <= s ? AxisVerdict{VerdictResult::pass, 0.0, {}}
                       : AxisVerdict{VerdictResult::inconclusive, std::nullopt,
                                     "own variance not significant: upper bound above the spec"};
  }
  v.result = combine(v.axis);
  for (std::size_t a = 0; a < 3; ++a)
    if (!v.axis[a].reason.empty())
      v.reasons.push_back(std::string(1, "xyz"[a]) + ": " + v.axis[a].reason);
  return v;
}

namespace {

struct Stream {
  std::unique_ptr<Pipeline> pipeline;
  std::optional<CaptureReader> reader;
  std::size_t file = 0;  ///< the index of the capture being read in the tracker's inputs
  bool done = false;
  std::uint64_t pushed = 0;
  std::int64_t last_t_ns = std::numeric_limits<std::int64_t>::min();
};

std::string file_name(const std::string& path) {
  std::string p = path;
  while (p.size() > 1 && p.back() == '/') p.pop_back();
  return std::filesystem::path(p).filename().string();
}

/// A later session recorded under another configuration: the night keeps the first's (one
/// pipeline, one fixed frame); the differing keys are named in the tracker's notes. An error
/// message if a session's configuration cannot be read.
std::optional<std::string> note_later_configs(JointTracker& tr, const ConfigEvent& recorded,
                                              const std::vector<std::string>& night) {
  const Config first = load_config_string(recorded.toml, "the recorded configuration");
  for (std::size_t i = 1; i < night.size(); ++i) {
    const auto later = find_recorded_config({night[i]});
    if (!later) return later.error().to_string();
    if (!later.value() || later.value()->toml == recorded.toml) continue;
    const auto keys =
        config_differences(first, load_config_string(later.value()->toml, night[i] + ": recorded"));
    if (keys.empty()) continue;
    std::string note = night[i] + " recorded another configuration (keys:";
    for (const auto& key : keys) note += " " + key;
    tr.session_notes.push_back(note + "); the night is replayed under the first session's");
    tr.notes.push_back(tr.session_notes.back());
  }
  return std::nullopt;
}

/// Tracker k's configuration (recorded, or the one given), name and poll period, and the reader
/// of its night's first capture. An error message if any of it fails.
std::optional<std::string> open_tracker(JointTracker& tr, Stream& stream,
                                        const std::vector<std::string>& night,
                                        const JointOptions& options) {
  tr.input = night.front();
  tr.inputs = night;
  const auto found = find_recorded_config(night);
  if (!found) return found.error().to_string();
  const std::optional<ConfigEvent> recorded = found.value();
  ReplayConfig rc = resolve_replay_config(recorded, options.config_path, options.apply_flags);
  tr.config = rc.config;
  tr.provenance = rc.provenance;
  tr.notes = rc.notes;
  if (recorded && options.config_path.empty()) {
    if (auto failed = note_later_configs(tr, *recorded, night)) return failed;
  }
  tr.name = file_name(night.front());
  if (recorded && !tr.config.acquisition.device.empty())
    tr.name = file_name(tr.config.acquisition.device);
  auto opened = CaptureReader::open(night.front());
  if (!opened) return opened.error().to_string();
  stream.reader.emplace(std::move(opened.value()));
  tr.poll_period_s = tr.config.acquisition.poll_interval_s;
  if (!recorded) {
    // A capture without a recorded configuration (another tool, the simulator): its rate.
    if (auto r = stream.reader->metadata_value("rate_hz")) {
      const double hz = std::atof(std::string(*r).c_str());
      if (hz > 0.0) tr.poll_period_s = 1.0 / hz;
    }
  }
  return std::nullopt;
}

/// Reads the trackers' nights in step: the tracker furthest behind advances until it has given
/// one more sample (or ended). An error message if a capture cannot be read.
std::optional<std::string> replay_in_step(std::vector<Stream>& streams,
                                          const std::vector<std::vector<std::string>>& inputs,
                                          JointRun& run) {
  const std::size_t nt = streams.size();
  CaptureRecord rec;
  for (;;) {
    std::size_t k = nt;
    for (std::size_t j = 0; j < nt; ++j)
      if (!streams[j].done && (k == nt || streams[j].last_t_ns < streams[k].last_t_ns)) k = j;
    if (k == nt) break;
    Stream& s = streams[k];
    const std::uint64_t before = s.pushed;
    while (s.pushed == before) {
      auto more = s.reader->next(rec);
      if (!more) return more.error().to_string();
      if (!more.value()) {
        s.pipeline->end_stream();
        if (!s.reader->warning().empty()) run.trackers[k].warnings.push_back(s.reader->warning());
        if (++s.file < inputs[k].size()) {
          // The tracker's next session: the same pipeline reads on.
          auto next = CaptureReader::open(inputs[k][s.file]);
          if (!next) return next.error().to_string();
          s.reader.emplace(std::move(next.value()));
          continue;
        }
        s.pipeline->finish();
        s.done = true;
        break;
      }
      s.pipeline->on_record(rec);
    }
  }
  return std::nullopt;
}

}  // namespace

Expected<JointRun, std::string> run_joint(const std::vector<std::string>& inputs,
                                          const JointOptions& options) {
  std::vector<std::vector<std::string>> nights;
  nights.reserve(inputs.size());
  for (const std::string& in : inputs) nights.push_back({in});
  return run_joint_nights(nights, options);
}

Expected<JointRun, std::string> run_joint_nights(
    const std::vector<std::vector<std::string>>& inputs, const JointOptions& options) {
  if (inputs.size() < 2) return Unexpected{std::string("--joint needs at least two captures")};
  for (const auto& in : inputs)
    if (in.empty()) return Unexpected{std::string("--joint: a tracker without a capture")};
  JointRun run;
  const std::size_t nt = inputs.size();
  run.trackers.resize(nt);
  std::vector<Stream> streams(nt);
  // Configurations first (a bad one is named before any replay), then the readers.
  for (std::size_t k = 0; k < nt; ++k)
    if (auto failed = open_tracker(run.trackers[k], streams[k], inputs[k], options))
      return Unexpected{std::move(*failed)};
  double longest = 0.0;
  for (const auto& tr : run.trackers) longest = std::max(longest, tr.poll_period_s);
  run.max_skew_s = options.max_skew_s ? *options.max_skew_s : 0.5 * longest;
  for (const auto& tr : run.trackers) {
    if (tr.config.site.latitude_deg && tr.config.site.longitude_deg) {
      run.C_enu_itrs = enu_from_itrs(*tr.config.site.latitude_deg, *tr.config.site.longitude_deg);
      break;
    }
  }

  JointAccumulator acc(nt);
  EpochPairer pairer(nt, run.max_skew_s, [&](std::span<const Mat3> M, std::span<const UtcNs> t) {
    acc.add(M, t);
    if (options.on_epoch) options.on_epoch(M, t);
  });
  for (std::size_t k = 0; k < nt; ++k) {
    streams[k].pipeline =
        std::make_unique<Pipeline>(run.trackers[k].config, Pipeline::Source::replay);
    streams[k].pipeline->set_config_provenance(run.trackers[k].provenance);
    streams[k].pipeline->set_sample_hook([&, k](const SampleEvent& ev) {
      if (ev.rejected || !ev.obs) return;
      pairer.add(k, ev.t, ev.obs->C_body_itrs);
      ++streams[k].pushed;
      streams[k].last_t_ns = ev.t.ns;
    });
  }
  if (auto failed = replay_in_step(streams, inputs, run)) return Unexpected{std::move(*failed)};
  pairer.finish();
  acc.flush();
  std::vector<Mat3> R(nt);
  for (std::size_t k = 0; k < nt; ++k) {
    run.trackers[k].summary = streams[k].pipeline->summary();
    run.trackers[k].paired = pairer.epochs();
    R[k] = run.trackers[k].summary.figures.C_body_itrs_opt;
  }
  run.first_t = acc.first_t();
  run.last_t = acc.last_t();
  if (acc.epochs() >= 2) run.figures = acc.result(R, run.C_enu_itrs);
  const double span_h =
      run.first_t && run.last_t ? seconds_between(*run.first_t, *run.last_t) / 3600.0 : 0.0;
  for (std::size_t k = 0; k < nt; ++k) {
    JointTracker& tr = run.trackers[k];
    tr.single_verdict = night_verdict(tr.summary, streams[k].pipeline->back());
    if (run.figures)
      tr.own_verdict =
          judge_own_noise(run.figures->own[k], run.figures->epochs, span_h, tr.config.spec);
  }
  return run;
}

}  // namespace nightsky
