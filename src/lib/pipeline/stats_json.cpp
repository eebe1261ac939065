// The stats document `nightsky-stats/1` (stats-json.md). Required keys keep their meaning;
// additions are documented in docs/stats-json-extensions.md.
#include <cmath>

#include "nightsky/pipeline/stats_json.hpp"

#include <cstdio>

#include "nightsky/core/rotation.hpp"
#include "nightsky/core/units.hpp"
#include "nightsky/pipeline/pipeline.hpp"

namespace nightsky {

namespace {

using json = nlohmann::json;

json num(std::optional<double> v) {
  if (!v || !std::isfinite(*v)) return nullptr;
  return *v;
}

json series(const std::optional<SeriesStats>& s) {
  if (!s) {
    return {{"mean", nullptr},
            {"rms", nullptr},
            {"std", nullptr},
            {"three_sigma", nullptr},
            {"max_abs", nullptr}};
  }
  return {{"mean", s->mean_arcsec},
          {"rms", s->rms_arcsec},
          {"std", s->std_arcsec},
          {"three_sigma", s->three_sigma_arcsec},
          {"max_abs", s->max_abs_arcsec}};
}

/// n_eff and std_ci95 of one std (method.md section 9), added to its block.
void add_interval(json& block, const std::optional<SpreadInterval>& iv) {
  if (iv) {
    block["n_eff"] = iv->n_eff;
    block["std_ci95"] = {iv->ci95_arcsec.lower, iv->ci95_arcsec.upper};
  } else {
    block["n_eff"] = nullptr;
    block["std_ci95"] = nullptr;
  }
}

json error_block(const ErrorFigures& f, const FigureIntervals& iv) {
  json e = {{"x", series(f.error[0])}, {"y", series(f.error[1])}, {"z", series(f.error[2])}};
  for (std::size_t k = 0; k < 3; ++k) add_interval(e[std::string(1, "xyz"[k])], iv.axis[k]);
  if (f.cross_boresight) {
    e["cross_boresight"] = {{"rms", f.cross_boresight->rms_arcsec},
                            {"three_sigma", f.cross_boresight->three_sigma_arcsec},
                            {"std", f.cross_boresight->three_sigma_arcsec / 3.0}};
  } else {
    e["cross_boresight"] = {{"rms", nullptr}, {"three_sigma", nullptr}, {"std", nullptr}};
  }
  add_interval(e["cross_boresight"], iv.cross_boresight);
  return e;
}

/// The error budget by time scale (docs/method.md section 10): standard deviations, arcsec.
json classes_json(const ErrorClassesResult& r) {
  json j = {{"tau_px_s", r.tau.tau_px_s},
            {"tau_fov_s", r.tau.tau_fov_s},
            {"bias", "not observable in a relative test: it is part of the fixed frame"}};
  for (std::size_t k = 0; k < 3; ++k) {
    json a;
    for (std::size_t c = 0; c < kErrorClassCount; ++c) {
      const auto& v = r.axis[k].std_rad[c];
      a[to_key(static_cast<ErrorClass>(c))] = v ? json(rad_to_arcsec(*v)) : json(nullptr);
    }
    a["total"] = rad_to_arcsec(r.axis[k].total_std_rad);
    a["unresolved"] = rad_to_arcsec(r.axis[k].unresolved_std_rad);
    j[std::string(1, "xyz"[k])] = a;
  }
  json reasons = json::object();
  for (std::size_t c = 0; c < kErrorClassCount; ++c)
    if (!r.null_reason[c].empty()) reasons[to_key(static_cast<ErrorClass>(c))] = r.null_reason[c];
  j["reasons"] = reasons;
  return j;
}

/// The classes' 95 % intervals (docs/stats-json-extensions.md), arcsec; null per class where the
/// class itself is null, and the whole block null without classes.
json classes_ci_json(const std::optional<ErrorClassesResult>& r) {
  if (!r) return nullptr;
  json j = json::object();
  for (std::size_t k = 0; k < 3; ++k) {
    json a = json::object();
    for (std::size_t c = 0; c < kErrorClassCount; ++c) {
      const auto& iv = r->axis[k].interval[c];
      const char* key = to_key(static_cast<ErrorClass>(c));
      if (!iv) {
        a[key] = nullptr;
        continue;
      }
      const double upper = rad_to_arcsec(iv->ci95_std_rad[1]);
      a[key] = {{"ci95", {rad_to_arcsec(iv->ci95_std_rad[0]), upper}},
                {"significant", iv->significant},
                {"upper_bound", iv->significant ? json(nullptr) : json(upper)},
                {"detection_limit", rad_to_arcsec(iv->detection_limit_std_rad)}};
    }
    j[std::string(1, "xyz"[k])] = a;
  }
  return j;
}

/// The Allan deviation with its intervals and degrees of freedom (allan.hpp).
json allan_json(const AllanResult& a) {
  json j = {{"tau_s", a.tau_s},          {"x", a.adev_arcsec[0]},        {"y", a.adev_arcsec[1]},
            {"z", a.adev_arcsec[2]},     {"differences", a.differences}, {"terms", a.terms},
            {"estimator", "overlapping"}};
  json ci = json::object(), edf = json::object(), alpha = json::object();
  for (std::size_t k = 0; k < 3; ++k) {
    json points = json::array();
    for (const auto& p : a.ci95_arcsec[k])
      points.push_back(p ? json({(*p)[0], (*p)[1]}) : json(nullptr));
    const std::string axis(1, "xyz"[k]);
    ci[axis] = points;
    edf[axis] = a.edf[k];
    alpha[axis] = a.noise_alpha[k];
  }
  j["ci95"] = ci;
  j["edf"] = edf;
  j["noise_alpha"] = alpha;
  return j;
}

json classes_block(const EstimatorSummary& s) {
  if (!s.error_classes) return nullptr;
  json j = classes_json(*s.error_classes);
  if (s.thermal) {
    json t = {{"samples", s.thermal->count},
              {"temperature_std_degC", s.thermal->temperature_std_degC}};
    for (std::size_t k = 0; k < 3; ++k) {
      const ThermalSlopeAxis& a = s.thermal->axis[k];
      t[std::string(1, "xyz"[k])] = {
          {"slope_arcsec_per_degC", rad_to_arcsec(a.slope_rad_per_degC)},
          {"ci95", {rad_to_arcsec(a.ci95_rad_per_degC[0]), rad_to_arcsec(a.ci95_rad_per_degC[1])}},
          {"n_eff", a.n_eff}};
    }
    j["thermal"] = t;
  }
  return j;
}

json hours(const std::optional<double>& h) {
  return h ? json(*h) : json(nullptr);
}

json verdict_block(const Verdict& v) {
  json j = {
      {"confidence", v.confidence},
      {"spec_1sigma_arcsec",
       {{"x", v.spec_cross_boresight}, {"y", v.spec_cross_boresight}, {"z", v.spec_boresight}}}};
  for (std::size_t k = 0; k < 3; ++k) {
    json a = {{"result", to_string(v.axis[k].result)},
              {"hours_to_conclusive", hours(v.axis[k].hours_to_conclusive)}};
    if (!v.axis[k].reason.empty()) a["reason"] = v.axis[k].reason;
    j[std::string(1, "xyz"[k])] = a;
  }
  j["result"] = to_string(v.result);
  j["reasons"] = v.reasons;
  return j;
}

std::string window_key(double seconds) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "last_%gs", seconds);
  return buf;
}

}  // namespace

json verdict_json(const Verdict& v) {
  return verdict_block(v);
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

json make_stats_json(const EstimatorSummary& s, const PipelineBack& p, const std::string& source) {
  json j;
  j["schema"] = "nightsky-stats/1";
  j["source"] = source;
  json rejected = json::object();
  for (std::size_t i = 0; i < kRejectionCount; ++i)
    rejected[std::string(kRejectionNames[i])] = s.rejected.n[i];
  j["samples"] = {{"accepted", s.accepted}, {"rejected", rejected}};
  const nsp::LinkCounters& l = p.link();
  j["link"] = {{"bad_frames", l.bad_frames},     {"crc_errors", l.crc_errors},
               {"junk_runs", l.junk_runs},       {"framing_errors", l.framing_errors},
               {"stray_frames", l.stray_frames}, {"frames_ok", l.frames_ok},
               {"requests", l.requests},         {"bytes_rx", l.bytes_rx},
               {"bytes_tx", l.bytes_tx},         {"resets", p.link_resets()}};
  j["first_utc"] = s.first_t ? json(format_utc_iso(*s.first_t)) : json(nullptr);
  j["last_utc"] = s.last_t ? json(format_utc_iso(*s.last_t)) : json(nullptr);
  j["span_s"] =
      (s.first_t && s.last_t) ? json(seconds_between(*s.first_t, *s.last_t)) : json(nullptr);
  const PipelineConfig& cfg = p.config();
  j["corrections"] = {{"aberration", to_string(s.aberration)},
                      {"inertial_frame", to_string(cfg.tracker.convention.frame)},
                      {"dut1_s", cfg.earth.dut1_s},
                      {"polar_motion_arcsec", {cfg.earth.xp_arcsec, cfg.earth.yp_arcsec}}};
  j["error_arcsec"] = error_block(s.figures, s.intervals);
  j["verdict"] = verdict_block(night_verdict(s, p));
  j["error_classes_arcsec"] = classes_block(s);
  j["error_classes_ci95_arcsec"] = classes_ci_json(s.error_classes);
  j["axis_angle_arcsec"] = {{"x", series(s.figures.axis_angle[0])},
                            {"y", series(s.figures.axis_angle[1])},
                            {"z", series(s.figures.axis_angle[2])}};
  j["earth_rate"] = {{"measured_rad_s", num(s.earth_rate.measured_rad_s)},
                     {"reference_rad_s", s.earth_rate.reference_rad_s},
                     {"relative_error", num(s.earth_rate.relative_error)},
                     {"slope_sigma_rad_s", num(s.earth_rate.slope_sigma_rad_s)},
                     {"check", to_string(s.earth_rate.verdict)},
                     {"reason", s.earth_rate.reason}};
  const char* names[3] = {"x", "y", "z"};
  json axes = json::object();
  for (std::size_t k = 0; k < 3; ++k)
    axes[names[k]] = {{"dec_std_arcsec", num(s.axes[k].dec_std_arcsec)},
                      {"ra_rate_rad_s", num(s.axes[k].ra_rate_rad_s)}};
  j["axes"] = axes;
  if (s.accepted >= 1) {
    const Quat q = quat_from_dcm(s.figures.C_body_itrs_opt);
    j["fixed_frame"] = {{"q_body_itrs", {q.q0, q.q1, q.q2, q.q3}}};
    const Quat m = quat_from_dcm(*s.C_body_itrs_mean_of_axes);
    j["fixed_frame"]["mean_of_axes"] = {{"q_body_itrs", {m.q0, m.q1, m.q2, m.q3}},
                                        {"angle_from_wahba_arcsec", *s.mean_of_axes_angle_arcsec}};
  } else {
    j["fixed_frame"] = {{"q_body_itrs", nullptr}};
  }
  json windows = json::object();
  for (const WindowFigures& w : s.windows) {
    windows[window_key(w.seconds)] = {{"seconds", w.seconds},
                                      {"samples", w.figures.count},
                                      {"error_arcsec", error_block(w.figures, w.intervals)}};
    // The night's thermal slope is not repeated per window (a window's temperature range is
    // too small for it).
    json& wj = windows[window_key(w.seconds)];
    wj["error_classes_arcsec"] = w.error_classes ? classes_json(*w.error_classes) : json(nullptr);
    wj["error_classes_ci95_arcsec"] = classes_ci_json(w.error_classes);
    if (!w.error_classes) wj["error_classes_reason"] = "fewer than 3 samples in the window";
  }
  j["windows"] = windows;
  j["allan_deviation_arcsec"] = allan_json(s.allan);
  const ClockSummary& c = p.clock();
  j["clock"] = {{"events", c.events},
                {"unsynchronised_events", c.unsynchronised_events},
                {"worst_esterror_s", c.events ? json(c.worst_esterror_s) : json(nullptr)},
                {"synchronised", c.last ? json(c.last->synchronised) : json(nullptr)},
                {"esterror_s", c.last ? json(c.last->esterror_s) : json(nullptr)},
                {"max_error_s", cfg.clock.max_error_s}};
  json marks = json::array();
  for (const Mark& m : p.marks())
    marks.push_back({{"utc", format_utc_iso(m.t)}, {"t_ns", m.t.ns}, {"text", m.text}});
  j["marks"] = marks;
  const MarkLog& ml = p.mark_log();
  j["marks_total"] = ml.total();
  j["marks_dropped"] = ml.dropped();
  j["marks_dropped_utc"] =
      ml.dropped_first()
          ? json::array({format_utc_iso(*ml.dropped_first()), format_utc_iso(*ml.dropped_last())})
          : json(nullptr);
  j["config"] = {{"source", p.config_provenance().source},
                 {"differs_from_capture", p.config_provenance().differs_from_capture}};
  j["tracker"] = {{"ident", p.ident()},
                  {"quaternion_order", to_string(cfg.tracker.convention.order)},
                  {"quaternion_direction", to_string(cfg.tracker.convention.direction)}};
  return j;
}

json make_segment_json(const EstimatorSummary& s, const PipelineBack& p,
                       const ClockSegmentInfo& info) {
  json rejected = json::object();
  for (std::size_t i = 0; i < kRejectionCount; ++i)
    rejected[std::string(kRejectionNames[i])] = s.rejected.n[i];
  return {{"index", info.index},
          {"step_before_s", num(info.step_before_s)},
          {"began_utc", info.began_t ? json(format_utc_iso(*info.began_t)) : json(nullptr)},
          {"samples", {{"accepted", s.accepted}, {"rejected", rejected}}},
          {"first_utc", s.first_t ? json(format_utc_iso(*s.first_t)) : json(nullptr)},
          {"last_utc", s.last_t ? json(format_utc_iso(*s.last_t)) : json(nullptr)},
          {"span_s",
           (s.first_t && s.last_t) ? json(seconds_between(*s.first_t, *s.last_t)) : json(nullptr)},
          {"error_arcsec", error_block(s.figures, s.intervals)},
          {"verdict", std::string(to_string(night_verdict(s, p).result))}};
}

}  // namespace nightsky
