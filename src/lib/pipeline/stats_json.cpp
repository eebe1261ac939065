// The stats document `nightsky-stats/1` (stats-json.md). Required keys keep their meaning;
// additions are documented in docs/stats-json-extensions.md.
#include <cmath>

#include "nightsky/pipeline/stats_json.hpp"

#include <cstdio>
#include <sstream>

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

json error_block(const ErrorFigures& f) {
  json e = {{"x", series(f.error[0])}, {"y", series(f.error[1])}, {"z", series(f.error[2])}};
  if (f.cross_boresight) {
    e["cross_boresight"] = {{"rms", f.cross_boresight->rms_arcsec},
                            {"three_sigma", f.cross_boresight->three_sigma_arcsec}};
  } else {
    e["cross_boresight"] = {{"rms", nullptr}, {"three_sigma", nullptr}};
  }
  return e;
}

std::string window_key(double seconds) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "last_%gs", seconds);
  return buf;
}

}  // namespace

json make_stats_json(const EstimatorSummary& s, const Pipeline& p, const std::string& source) {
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
  j["error_arcsec"] = error_block(s.figures);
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
  } else {
    j["fixed_frame"] = {{"q_body_itrs", nullptr}};
  }
  json windows = json::object();
  for (const WindowFigures& w : s.windows) {
    windows[window_key(w.seconds)] = {{"seconds", w.seconds},
                                      {"samples", w.figures.count},
                                      {"error_arcsec", error_block(w.figures)}};
  }
  j["windows"] = windows;
  j["allan_deviation_arcsec"] = {{"tau_s", s.allan.tau_s},
                                 {"x", s.allan.adev_arcsec[0]},
                                 {"y", s.allan.adev_arcsec[1]},
                                 {"z", s.allan.adev_arcsec[2]},
                                 {"differences", s.allan.differences}};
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
  j["tracker"] = {{"ident", p.ident()},
                  {"quaternion_order", to_string(cfg.tracker.convention.order)},
                  {"quaternion_direction", to_string(cfg.tracker.convention.direction)}};
  return j;
}

namespace {

std::string fmt(const nlohmann::json& v, const char* f = "%.3f") {
  if (!v.is_number()) return "-";
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v.get<double>());
  return buf;
}

}  // namespace

std::string format_stats_text(const nlohmann::json& s) {
  std::ostringstream o;
  const auto& smp = s["samples"];
  o << "nightsky " << s.value("source", "") << " summary\n";
  o << "  span       " << (s["first_utc"].is_string() ? s["first_utc"].get<std::string>() : "-")
    << " .. " << (s["last_utc"].is_string() ? s["last_utc"].get<std::string>() : "-") << "  ("
    << fmt(s["span_s"], "%.1f") << " s)\n";
  o << "  samples    " << smp["accepted"].get<std::uint64_t>() << " accepted; rejected:";
  for (const auto& [k, v] : smp["rejected"].items()) o << ' ' << k << ' ' << v.get<std::uint64_t>();
  o << "\n  link       " << s["link"]["bad_frames"].get<std::uint64_t>() << " bad frames\n";
  o << "  aberration " << s["corrections"]["aberration"].get<std::string>() << "\n\n";
  o << "  error (arcsec)      mean       rms       std   3-sigma   max|e|\n";
  const auto& e = s["error_arcsec"];
  const char* label[3] = {"  x (cross-boresight)", "  y (cross-boresight)",
                          "  z (about boresight)"};
  const char* keys[3] = {"x", "y", "z"};
  for (int k = 0; k < 3; ++k) {
    const auto& a = e[keys[k]];
    char line[160];
    std::snprintf(line, sizeof line, "%s %9s %9s %9s %9s %9s\n", label[k], fmt(a["mean"]).c_str(),
                  fmt(a["rms"]).c_str(), fmt(a["std"]).c_str(), fmt(a["three_sigma"]).c_str(),
                  fmt(a["max_abs"]).c_str());
    o << line;
  }
  o << "  cross-boresight     rms " << fmt(e["cross_boresight"]["rms"]) << "   3-sigma "
    << fmt(e["cross_boresight"]["three_sigma"]) << "\n";
  const auto& aa = s["axis_angle_arcsec"];
  o << "  paper axis angles   alpha " << fmt(aa["x"]["rms"]) << "  beta " << fmt(aa["y"]["rms"])
    << "  epsilon " << fmt(aa["z"]["rms"]) << " (rms)\n\n";
  const auto& er = s["earth_rate"];
  o << "  earth rate  measured " << fmt(er["measured_rad_s"], "%.9e") << " rad/s, reference "
    << fmt(er["reference_rad_s"], "%.9e") << ", relative error "
    << fmt(er["relative_error"], "%.2e") << "  [" << er.value("check", "") << "]\n";
  if (!er.value("reason", "").empty()) o << "  !! " << er["reason"].get<std::string>() << "\n";
  o << "  dec std (arcsec)    x " << fmt(s["axes"]["x"]["dec_std_arcsec"]) << "  y "
    << fmt(s["axes"]["y"]["dec_std_arcsec"]) << "  z " << fmt(s["axes"]["z"]["dec_std_arcsec"])
    << "\n";
  if (s.contains("windows")) {
    for (const auto& [name, w] : s["windows"].items()) {
      o << "  " << name << " (" << w["samples"].get<std::uint64_t>() << " samples): x std "
        << fmt(w["error_arcsec"]["x"]["std"]) << "  y std " << fmt(w["error_arcsec"]["y"]["std"])
        << "  z std " << fmt(w["error_arcsec"]["z"]["std"]) << "\n";
    }
  }
  return o.str();
}

}  // namespace nightsky
