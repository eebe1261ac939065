#include "nightsky/joint/joint_json.hpp"

#include <cmath>
#include <cstdio>
#include <sstream>

#include "nightsky/core/units.hpp"
#include "nightsky/estimator/variance_interval.hpp"
#include "nightsky/pipeline/stats_json.hpp"

namespace nightsky {

namespace {

using json = nlohmann::json;
constexpr const char* kAxes[] = {"x", "y", "z"};
constexpr const char* kEnu[] = {"east", "north", "up"};

json hat_block(const HatFigure& h, const char* limited) {
  json j;
  j["std"] = h.std_rad ? json(*h.std_rad * kArcsecPerRad) : json(nullptr);
  j["std_ci95"] =
      h.ci95_rad
          ? json::array({h.ci95_rad->lower * kArcsecPerRad, h.ci95_rad->upper * kArcsecPerRad})
          : json(nullptr);
  j["upper_bound"] = h.upper_bound_rad ? json(*h.upper_bound_rad * kArcsecPerRad) : json(nullptr);
  j["variance_arcsec2"] = h.variance * kArcsecPerRad * kArcsecPerRad;
  j["variance_se_arcsec2"] = h.variance_se * kArcsecPerRad * kArcsecPerRad;
  j["n_eff"] = h.significant ? json(h.n_eff) : json(nullptr);
  j["limited_by"] = limited ? json(limited) : json(nullptr);
  return j;
}

/// Why a hat figure is not a tight measurement: null, "geometry" (boresights far apart) or
/// "samples" (an upper bound, or an interval wider than +-25 % of the std, co-aligned).
const char* limitation(const HatFigure& h, bool wide_geometry) {
  const bool loose = !h.significant || (h.ci95_rad && h.std_rad &&
                                        (h.ci95_rad->upper - h.ci95_rad->lower) > 0.5 * *h.std_rad);
  if (!loose) return nullptr;
  return wide_geometry ? "geometry" : "samples";
}

json single_block(const EstimatorSummary& s, std::size_t a) {
  json j;
  const auto& e = s.figures.error[a];
  const auto& iv = s.intervals.axis[a];
  j["std"] = e ? json(e->std_arcsec) : json(nullptr);
  j["std_ci95"] = iv ? json::array({iv->ci95_arcsec.lower, iv->ci95_arcsec.upper}) : json(nullptr);
  j["n_eff"] = iv ? json(iv->n_eff) : json(nullptr);
  return j;
}

/// Tracker k's entry: its samples, single and own figures per axis, verdicts and boresight.
json tracker_json(const JointRun& run, std::size_t k, const JointFigures* f, bool wide) {
  const std::size_t nt = run.trackers.size();
  const JointTracker& tr = run.trackers[k];
  json t;
  t["name"] = tr.name;
  t["input"] = tr.input;
  t["inputs"] = tr.inputs;
  t["config_source"] = tr.provenance.source;
  t["samples"] = {{"accepted", tr.summary.accepted}, {"paired", tr.paired}};
  json single, own;
  for (std::size_t a = 0; a < 3; ++a) {
    single[kAxes[a]] = single_block(tr.summary, a);
    own[kAxes[a]] = f ? hat_block(f->own[k][a], limitation(f->own[k][a], wide)) : json(nullptr);
    if (f)
      single[kAxes[a]]["std_paired"] =
          f->single_paired_std_rad[k][static_cast<int>(a)] * kArcsecPerRad;
  }
  t["single"] = single;
  t["own"] = own;
  // The verdict on the tracker's own noise beside its single-tracker verdict (the same [spec]).
  json own_verdict = tr.own_verdict ? verdict_json(*tr.own_verdict) : json(nullptr);
  if (tr.own_verdict)
    own_verdict["basis"] = nt >= 3 ? "own noise: N-cornered hat, common part removed"
                                   : "own noise: equal trackers assumed, common part removed";
  t["verdict"] = {{"single", verdict_json(tr.single_verdict)}, {"own", own_verdict}};
  if (f)
    t["boresight_itrs"] = {f->boresight_itrs[k].x(), f->boresight_itrs[k].y(),
                           f->boresight_itrs[k].z()};
  else
    t["boresight_itrs"] = nullptr;
  return t;
}

/// Each pair's relative std, inter-boresight angle and frame drift.
json pairs_json(const JointFigures* f) {
  json pairs = json::array();
  if (f) {
    for (const PairFigures& p : f->pairs) {
      pairs.push_back(
          {{"a", p.a},
           {"b", p.b},
           {"samples", f->epochs},
           {"relative_std_arcsec",
            {{"x", p.relative_std_rad.x() * kArcsecPerRad},
             {"y", p.relative_std_rad.y() * kArcsecPerRad},
             {"z", p.relative_std_rad.z() * kArcsecPerRad}}},
           {"inter_boresight_angle_arcsec",
            {{"mean", p.angle_mean_rad * kArcsecPerRad},
             {"std", p.angle_std_rad * kArcsecPerRad},
             {"max_abs_dev", p.angle_max_abs_dev_rad * kArcsecPerRad}}},
           {"relative_frame_drift_arcsec_per_h", p.drift_rad_per_s * kArcsecPerRad * 3600.0}});
    }
  }
  return pairs;
}

/// The common part per ITRS axis (and east, north, up where the site is known), or null.
json common_json(const JointFigures* f, bool wide) {
  if (!f) return nullptr;
  json common;
  for (std::size_t a = 0; a < 3; ++a)
    common[kAxes[a]] = hat_block(f->common_itrs[a], limitation(f->common_itrs[a], wide));
  if (f->common_enu)
    for (std::size_t a = 0; a < 3; ++a)
      common[kEnu[a]] = hat_block((*f->common_enu)[a], limitation((*f->common_enu)[a], wide));
  return common;
}

/// Checks: single = own + common per tracker and body axis, at a family-wise 95 % over the 3 N
/// figures (Bonferroni), so that a sound night passes 95 % of the time.
json checks_json(const JointRun& run, const JointFigures* f, bool wide) {
  const std::size_t nt = run.trackers.size();
  json reasons = json::array();
  bool ok = f != nullptr;
  if (!f) reasons.push_back("fewer than 2 paired epochs: no joint figures");
  if (f) {
    const double z = normal_quantile(1.0 - 0.025 / (3.0 * static_cast<double>(nt)));
    for (std::size_t k = 0; k < nt; ++k) {
      for (std::size_t a = 0; a < 3; ++a) {
        const auto [r, se] = f->check_residual[k][a];
        if (std::abs(r) > z * se) {
          ok = false;
          char buf[200];
          std::snprintf(buf, sizeof buf,
                        "%s %s: single^2 - own^2 - common^2 = %.3g arcsec^2 (%.1f standard errors)",
                        run.trackers[k].name.c_str(), kAxes[a], r * kArcsecPerRad * kArcsecPerRad,
                        se > 0.0 ? std::abs(r) / se : 0.0);
          reasons.push_back(buf);
        }
      }
    }
    if (wide) {
      char buf[240];
      std::snprintf(buf, sizeof buf,
                    "boresights up to %.1f deg apart: each tracker's roll noise projects onto the "
                    "others' cross-boresight axes; the own figures' intervals are wider (geometry)",
                    f->max_boresight_separation_rad * (180.0 / kPi));
      reasons.push_back(buf);
    }
  }
  return {{"single_equals_own_plus_common", ok}, {"reasons", reasons}};
}

}  // namespace

json make_joint_json(const JointRun& run) {
  json doc;
  doc["schema"] = "nightsky-joint/1";
  doc["span"] = {{"first_utc", run.first_t ? json(format_utc_iso(*run.first_t)) : json(nullptr)},
                 {"last_utc", run.last_t ? json(format_utc_iso(*run.last_t)) : json(nullptr)}};
  doc["max_skew_s"] = run.max_skew_s;
  const std::size_t nt = run.trackers.size();
  doc["assumption"] =
      nt >= 3 ? "three or more trackers: N-cornered hat" : "two trackers: equal trackers assumed";
  const JointFigures* f = run.figures ? &*run.figures : nullptr;
  const bool wide = f && f->max_boresight_separation_rad * (180.0 / kPi) > kJointGeometryLimitDeg;
  doc["epochs"] = f ? f->epochs : 0;
  json trackers = json::array();
  for (std::size_t k = 0; k < nt; ++k) trackers.push_back(tracker_json(run, k, f, wide));
  doc["trackers"] = trackers;
  doc["pairs"] = pairs_json(f);
  doc["common"] = common_json(f, wide);
  doc["checks"] = checks_json(run, f, wide);
  doc["geometry"] = {{"max_boresight_separation_deg",
                      f ? json(f->max_boresight_separation_rad * (180.0 / kPi)) : json(nullptr)},
                     {"limited", wide}};
  return doc;
}

std::string format_joint_text(const JointRun& run) {
  const json doc = make_joint_json(run);
  std::ostringstream o;
  char buf[256];
  const auto num = [](const json& v, const char* fmt) {
    if (!v.is_number()) return std::string("-");
    char b[64];
    std::snprintf(b, sizeof b, fmt, v.get<double>());
    return std::string(b);
  };
  const auto hat = [&](const json& h) {
    if (!h.is_object()) return std::string("-");
    if (h["std"].is_number())
      return num(h["std"], "%.3f") + " [" + num(h["std_ci95"][0], "%.3f") + ", " +
             num(h["std_ci95"][1], "%.3f") + "]" +
             (h["limited_by"].is_string() ? " (" + h["limited_by"].get<std::string>() + ")" : "");
    return "< " + num(h["upper_bound"], "%.3f") +
           (h["limited_by"].is_string() ? " (" + h["limited_by"].get<std::string>() + ")" : "");
  };
  o << "joint      " << doc["trackers"].size() << " trackers, "
    << doc["epochs"].get<std::uint64_t>() << " paired epochs (max skew "
    << num(doc["max_skew_s"], "%.3g") << " s), " << doc["span"]["first_utc"].dump() << " .. "
    << doc["span"]["last_utc"].dump() << "\n";
  o << "assumption " << doc["assumption"].get<std::string>() << "\n";
  o << "per tracker, arcsec (1-sigma; own: 95 % interval or upper bound)\n";
  for (const auto& t : doc["trackers"]) {
    o << "  " << t["name"].get<std::string>() << "  (" << t["samples"]["accepted"] << " accepted, "
      << t["samples"]["paired"] << " paired)\n";
    for (const char* a : {"x", "y", "z"}) {
      std::snprintf(buf, sizeof buf, "    %s  single %s   own %s\n", a,
                    num(t["single"][a]["std"], "%.3f").c_str(),
                    t["own"].is_object() ? hat(t["own"][a]).c_str() : "-");
      o << buf;
    }
    const json& v = t["verdict"];
    o << "    verdict  single " << v["single"]["result"].get<std::string>()
      << "   on its own noise "
      << (v["own"].is_object() ? v["own"]["result"].get<std::string>() : std::string("-")) << "\n";
  }
  if (doc["common"].is_object()) {
    o << "common part (mount and environment), arcsec\n";
    for (const char* a : {"x", "y", "z", "east", "north", "up"})
      if (doc["common"].contains(a)) o << "  " << a << "  " << hat(doc["common"][a]) << "\n";
  }
  for (const auto& p : doc["pairs"]) {
    const auto& r = p["relative_std_arcsec"];
    const auto& g = p["inter_boresight_angle_arcsec"];
    std::snprintf(
        buf, sizeof buf,
        "pair %s-%s  relative std x %s y %s z %s; inter-boresight angle %s deg, std %s, "
        "max dev %s; drift %s \"/h\n",
        doc["trackers"][p["a"].get<std::size_t>()]["name"].get<std::string>().c_str(),
        doc["trackers"][p["b"].get<std::size_t>()]["name"].get<std::string>().c_str(),
        num(r["x"], "%.3f").c_str(), num(r["y"], "%.3f").c_str(), num(r["z"], "%.3f").c_str(),
        g["mean"].is_number() ? num(json(g["mean"].get<double>() / 3600.0), "%.4f").c_str() : "-",
        num(g["std"], "%.3f").c_str(), num(g["max_abs_dev"], "%.3f").c_str(),
        num(p["relative_frame_drift_arcsec_per_h"], "%.3f").c_str());
    o << buf;
  }
  o << "check      single = own + common: "
    << (doc["checks"]["single_equals_own_plus_common"].get<bool>() ? "ok" : "NOT MET") << "\n";
  for (const auto& r : doc["checks"]["reasons"]) o << "  " << r.get<std::string>() << "\n";
  return o.str();
}

}  // namespace nightsky
