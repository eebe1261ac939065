// The stats document `nightsky-stats/1` (stats-json.md). Required keys keep their meaning;
// additions are documented in docs/stats-json-extensions.md.
#include <cmath>

#include "nightsky/pipeline/stats_json.hpp"

#include <cstdio>

#include "nightsky/core/rotation.hpp"
#include "nightsky/core/units.hpp"
#include "nightsky/pipeline/pipeline.hpp"
#include "nightsky/stats/stats_snapshot.hpp"

namespace nightsky {

namespace {

using json = nlohmann::json;

std::optional<double> num(std::optional<double> v) {
  if (!v || !std::isfinite(*v)) return std::nullopt;
  return v;
}

std::optional<std::string> utc(const std::optional<UtcNs>& t) {
  if (!t) return std::nullopt;
  return format_utc_iso(*t);
}

template <class T>
T series(const std::optional<SeriesStats>& s) {
  T out;
  if (s) {
    out.mean = s->mean_arcsec;
    out.rms = s->rms_arcsec;
    out.std = s->std_arcsec;
    out.three_sigma = s->three_sigma_arcsec;
    out.max_abs = s->max_abs_arcsec;
  }
  return out;
}

/// n_eff and std_ci95 of one std (method.md section 9).
template <class T>
void add_interval(T& block, const std::optional<SpreadInterval>& iv) {
  if (!iv) return;
  block.n_eff = iv->n_eff;
  block.std_ci95 = std::array<double, 2>{iv->ci95_arcsec.lower, iv->ci95_arcsec.upper};
}

StatsErrorBlock error_block(const ErrorFigures& f, const FigureIntervals& iv) {
  StatsErrorBlock e;
  for (std::size_t k = 0; k < 3; ++k) {
    e[k] = series<StatsAxisError>(f.error[k]);
    add_interval(e[k], iv.axis[k]);
  }
  if (f.cross_boresight) {
    e.cross_boresight.rms = f.cross_boresight->rms_arcsec;
    e.cross_boresight.three_sigma = f.cross_boresight->three_sigma_arcsec;
    e.cross_boresight.std = f.cross_boresight->three_sigma_arcsec / 3.0;
  }
  add_interval(e.cross_boresight, iv.cross_boresight);
  return e;
}

/// The error budget by time scale (docs/method.md section 10): standard deviations, arcsec.
StatsErrorClasses classes_of(const ErrorClassesResult& r) {
  StatsErrorClasses j;
  j.tau_px_s = r.tau.tau_px_s;
  j.tau_fov_s = r.tau.tau_fov_s;
  j.bias = "not observable in a relative test: it is part of the fixed frame";
  for (std::size_t k = 0; k < 3; ++k) {
    StatsClassesAxis& a = j[k];
    std::optional<double>* cls[kErrorClassCount] = {&a.temporal_noise, &a.pixel_spatial,
                                                    &a.fov_spatial, &a.slow};
    for (std::size_t c = 0; c < kErrorClassCount; ++c) {
      const auto& v = r.axis[k].std_rad[c];
      if (v) *cls[c] = rad_to_arcsec(*v);
    }
    a.total = rad_to_arcsec(r.axis[k].total_std_rad);
    a.unresolved = rad_to_arcsec(r.axis[k].unresolved_std_rad);
  }
  for (std::size_t c = 0; c < kErrorClassCount; ++c)
    if (!r.null_reason[c].empty()) j.reasons[to_key(static_cast<ErrorClass>(c))] = r.null_reason[c];
  return j;
}

/// The classes' 95 % intervals (docs/stats-json-extensions.md), arcsec; null per class where the
/// class itself is null, and the whole block null without classes.
std::optional<StatsErrorClassesCi> classes_ci_of(const std::optional<ErrorClassesResult>& r) {
  if (!r) return std::nullopt;
  StatsErrorClassesCi j;
  for (std::size_t k = 0; k < 3; ++k) {
    StatsClassesCiAxis& a = j[k];
    std::optional<StatsClassInterval>* cls[kErrorClassCount] = {&a.temporal_noise, &a.pixel_spatial,
                                                                &a.fov_spatial, &a.slow};
    for (std::size_t c = 0; c < kErrorClassCount; ++c) {
      const auto& iv = r->axis[k].interval[c];
      if (!iv) continue;
      StatsClassInterval out;
      const double upper = rad_to_arcsec(iv->ci95_std_rad[1]);
      out.ci95 = {rad_to_arcsec(iv->ci95_std_rad[0]), upper};
      out.significant = iv->significant;
      if (!iv->significant) out.upper_bound = upper;
      out.detection_limit = rad_to_arcsec(iv->detection_limit_std_rad);
      *cls[c] = out;
    }
  }
  return j;
}

/// The Allan deviation with its intervals and degrees of freedom (allan.hpp).
StatsAllan allan_of(const AllanResult& a) {
  StatsAllan j;
  j.tau_s = a.tau_s;
  j.differences = a.differences;
  j.terms = a.terms;
  j.estimator = "overlapping";
  for (std::size_t k = 0; k < 3; ++k) {
    j[k] = a.adev_arcsec[k];
    j.ci95[k] = a.ci95_arcsec[k];
    j.edf[k] = a.edf[k];
    j.noise_alpha[k] = a.noise_alpha[k];
  }
  return j;
}

std::optional<StatsErrorClasses> classes_block(const EstimatorSummary& s) {
  if (!s.error_classes) return std::nullopt;
  StatsErrorClasses j = classes_of(*s.error_classes);
  if (s.thermal) {
    StatsThermal t;
    t.samples = s.thermal->count;
    t.temperature_std_degC = s.thermal->temperature_std_degC;
    for (std::size_t k = 0; k < 3; ++k) {
      const ThermalSlopeAxis& a = s.thermal->axis[k];
      t[k].slope_arcsec_per_degC = rad_to_arcsec(a.slope_rad_per_degC);
      t[k].ci95 = {rad_to_arcsec(a.ci95_rad_per_degC[0]), rad_to_arcsec(a.ci95_rad_per_degC[1])};
      t[k].n_eff = a.n_eff;
    }
    j.thermal = t;
  }
  return j;
}

StatsVerdict verdict_block(const Verdict& v) {
  StatsVerdict j;
  j.confidence = v.confidence;
  j.spec_1sigma_arcsec = {v.spec_cross_boresight, v.spec_cross_boresight, v.spec_boresight};
  for (std::size_t k = 0; k < 3; ++k) {
    j[k].result = to_string(v.axis[k].result);
    j[k].hours_to_conclusive = v.axis[k].hours_to_conclusive;
    if (!v.axis[k].reason.empty()) j[k].reason = v.axis[k].reason;
  }
  j.result = to_string(v.result);
  j.reasons = v.reasons;
  return j;
}

std::string window_key(double seconds) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "last_%gs", seconds);
  return buf;
}

}  // namespace

json verdict_json(const Verdict& v) {
  return to_json(verdict_block(v));
}

Verdict night_verdict(const EstimatorSummary& s, const PipelineBack& p) {
  const double span_h =
      (s.first_t && s.last_t) ? seconds_between(*s.first_t, *s.last_t) / 3600.0 : 0.0;
  std::array<AxisEvidence, 3> ev;
  for (std::size_t k = 0; k < 3; ++k) {
    AxisEvidence& e = ev[k];
    e.count = s.accepted;
    e.elapsed_hours = span_h;
    if (s.intervals.axis[k]) {
      e.std_dev = s.intervals.axis[k]->std_arcsec;
      e.ci = s.intervals.axis[k]->ci95_arcsec;
      e.n_eff = s.intervals.axis[k]->n_eff;
    }
  }
  const SpecConfig& spec = p.config().spec;
  Verdict v = judge(ev, spec.cross_boresight_1sigma_arcsec, spec.boresight_1sigma_arcsec);
  if (s.accepted < 2) {
    // Say what stopped the measurement, not only that there is nothing to judge.
    const std::uint64_t clock = s.rejected[Rejection::clock];
    const std::uint64_t total = s.rejected.total();
    v.reasons.clear();
    if (clock > 0 && 2 * clock >= total) {
      v.reasons.push_back(
          "clock: " + std::to_string(clock) +
          " samples rejected, the system clock is not synchronised or its estimated error is above "
          "clock.max_error_s: discipline it (docs/clock.md), or set clock.require_sync = false "
          "for a test without GPS");
    } else if (total == 0) {
      v.reasons.push_back("no samples yet");
    } else {
      v.reasons.push_back("fewer than 2 accepted samples (" + std::to_string(total) +
                          " rejected: see samples.rejected)");
    }
  }
  // A wrong reading is never a verdict on the tracker (issue 20): when the Earth-rate check
  // fails, or most samples are outliers about one Earth-fixed frame (the estimator folds that
  // into the check), the figures describe how the bytes were read, not the tracker.
  if (s.earth_rate.verdict == EarthRateVerdict::fail) {
    const TrackerConvention& c = p.config().tracker.convention;
    const std::string why =
        "reading: no verdict on the tracker while its attitude does not follow the Earth's "
        "rotation as read (tracker.quaternion_order = " +
        to_string(c.order) + ", tracker.quaternion_direction = " + to_string(c.direction) +
        "): " + s.earth_rate.reason +
        ". Run nightsky-probe on the port to find the reading (docs/protocol.md), or replay "
        "with --set tracker.quaternion_order=... / tracker.quaternion_direction=...";
    for (AxisVerdict& a : v.axis) a = AxisVerdict{VerdictResult::none, std::nullopt, why};
    v.result = VerdictResult::none;
    v.reasons = {why};
  }
  return v;
}

StatsSnapshot make_stats_snapshot(const EstimatorSummary& s, const PipelineBack& p,
                                  const std::string& source) {
  StatsSnapshot j;
  j.source = source;
  j.samples = {s.accepted, s.rejected};
  const nsp::LinkCounters& l = p.link();
  j.link = {l.bad_frames, l.crc_errors, l.junk_runs, l.framing_errors, l.stray_frames,
            l.frames_ok,  l.requests,   l.bytes_rx,  l.bytes_tx,       p.link_resets()};
  j.first_utc = utc(s.first_t);
  j.last_utc = utc(s.last_t);
  if (s.first_t && s.last_t) j.span_s = seconds_between(*s.first_t, *s.last_t);
  const PipelineConfig& cfg = p.config();
  j.corrections = {to_string(s.aberration), std::string(to_string(cfg.tracker.convention.frame)),
                   cfg.earth.dut1_s,
                   std::array<double, 2>{cfg.earth.xp_arcsec, cfg.earth.yp_arcsec}};
  j.error_arcsec = error_block(s.figures, s.intervals);
  j.verdict = verdict_block(night_verdict(s, p));
  j.error_classes_arcsec = classes_block(s);
  j.error_classes_ci95_arcsec = classes_ci_of(s.error_classes);
  for (std::size_t k = 0; k < 3; ++k)
    j.axis_angle_arcsec[k] = series<StatsSeries>(s.figures.axis_angle[k]);
  j.earth_rate = {num(s.earth_rate.measured_rad_s),
                  s.earth_rate.reference_rad_s,
                  num(s.earth_rate.relative_error),
                  num(s.earth_rate.slope_sigma_rad_s),
                  std::string(to_string(s.earth_rate.verdict)),
                  s.earth_rate.reason};
  for (std::size_t k = 0; k < 3; ++k)
    j.axes[k] = {num(s.axes[k].dec_std_arcsec), num(s.axes[k].ra_rate_rad_s)};
  if (s.accepted >= 1) {
    const Quat q = quat_from_dcm(s.figures.C_body_itrs_opt);
    j.fixed_frame.q_body_itrs = std::array<double, 4>{q.q0, q.q1, q.q2, q.q3};
    const Quat m = quat_from_dcm(*s.C_body_itrs_mean_of_axes);
    j.fixed_frame.mean_of_axes =
        StatsMeanOfAxes{{m.q0, m.q1, m.q2, m.q3}, *s.mean_of_axes_angle_arcsec};
  }
  for (const WindowFigures& w : s.windows) {
    StatsWindow& wj = j.windows[window_key(w.seconds)];
    wj.seconds = w.seconds;
    wj.samples = w.figures.count;
    wj.error_arcsec = error_block(w.figures, w.intervals);
    // The night's thermal slope is not repeated per window (a window's temperature range is
    // too small for it).
    if (w.error_classes) wj.error_classes_arcsec = classes_of(*w.error_classes);
    wj.error_classes_ci95_arcsec = classes_ci_of(w.error_classes);
    if (!w.error_classes) wj.error_classes_reason = "fewer than 3 samples in the window";
  }
  j.allan_deviation_arcsec = allan_of(s.allan);
  const ClockSummary& c = p.clock();
  StatsClock& cj = j.clock.emplace();
  cj.events = c.events;
  cj.unsynchronised_events = c.unsynchronised_events;
  if (c.events) cj.worst_esterror_s = c.worst_esterror_s;
  if (c.last) {
    cj.synchronised = c.last->synchronised;
    cj.esterror_s = c.last->esterror_s;
  }
  cj.max_error_s = cfg.clock.max_error_s;
  auto& marks = j.marks.emplace();
  for (const Mark& m : p.marks()) marks.push_back({format_utc_iso(m.t), m.t.ns, m.text});
  const MarkLog& ml = p.mark_log();
  j.marks_total = ml.total();
  j.marks_dropped = ml.dropped();
  if (ml.dropped_first())
    j.marks_dropped_utc = std::array<std::string, 2>{format_utc_iso(*ml.dropped_first()),
                                                     format_utc_iso(*ml.dropped_last())};
  j.config = StatsConfig{p.config_provenance().source, p.config_provenance().differs_from_capture};
  j.tracker = StatsTracker{p.ident(), std::string(to_string(cfg.tracker.convention.order)),
                           std::string(to_string(cfg.tracker.convention.direction))};
  return j;
}

json make_stats_json(const EstimatorSummary& s, const PipelineBack& p, const std::string& source) {
  return to_json(make_stats_snapshot(s, p, source));
}

StatsClockSegment make_segment(const EstimatorSummary& s, const PipelineBack& p,
                               const ClockSegmentInfo& info) {
  StatsClockSegment j;
  j.index = info.index;
  j.step_before_s = num(info.step_before_s);
  j.began_utc = utc(info.began_t);
  j.samples = {s.accepted, s.rejected};
  j.first_utc = utc(s.first_t);
  j.last_utc = utc(s.last_t);
  if (s.first_t && s.last_t) j.span_s = seconds_between(*s.first_t, *s.last_t);
  j.error_arcsec = error_block(s.figures, s.intervals);
  j.verdict = to_string(night_verdict(s, p).result);
  return j;
}

}  // namespace nightsky
