#include "nightsky/campaign/campaign_json.hpp"

#include <cmath>
#include <cstdio>
#include <optional>
#include <sstream>

#include "nightsky/core/linalg.hpp"
#include "nightsky/core/rotation.hpp"
#include "nightsky/core/time.hpp"
#include "nightsky/core/units.hpp"

namespace nightsky {

namespace {

using json = nlohmann::json;

constexpr const char* kAxes[3] = {"x", "y", "z"};

std::optional<double> utc_days(const std::optional<std::string>& utc) {
  if (!utc) return std::nullopt;
  const auto t = parse_utc_iso(*utc);
  if (!t) return std::nullopt;
  return static_cast<double>(t->ns) * 1e-9 / 86400.0;
}

/// Least-squares slope of y against x (nullopt: fewer than 2 distinct x).
std::optional<double> slope(const std::vector<double>& x, const std::vector<double>& y) {
  if (x.size() < 2) return std::nullopt;
  double mx = 0, my = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    mx += x[i];
    my += y[i];
  }
  mx /= static_cast<double>(x.size());
  my /= static_cast<double>(x.size());
  double sxx = 0, sxy = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    sxx += (x[i] - mx) * (x[i] - mx);
    sxy += (x[i] - mx) * (y[i] - my);
  }
  if (!(sxx > 0.0)) return std::nullopt;
  return sxy / sxx;
}

json opt(const std::optional<double>& v) {
  return v ? json(*v) : json(nullptr);
}

/// A night's fixed frame as its stats document publishes it (fixed_frame.q_body_itrs, q0 first);
/// nullopt without an accepted sample.
std::optional<Mat3> fixed_frame(const StatsSnapshot& stats) {
  const auto& q = stats.fixed_frame.q_body_itrs;
  if (!q) return std::nullopt;
  return dcm_from_quat(Quat{(*q)[0], (*q)[1], (*q)[2], (*q)[3]});
}

/// The fixed frame's drift from one analysed night to the next (docs/campaign-json.md), between
/// the frames the nights' documents publish.
json frame_drift(const std::vector<CampaignNight>& nights) {
  json drift = json::array();
  const CampaignNight* prev = nullptr;
  std::optional<Mat3> prev_C;
  for (const CampaignNight& n : nights) {
    if (!n.ok) continue;
    const std::optional<Mat3> C = fixed_frame(n.stats);
    if (!C) continue;
    if (prev) {
      // C_next = exp(-[phi x]) C_prev: phi is the body's turn between the nights, in body axes.
      const Vec3 phi = -so3_log(*C * prev_C->transpose());
      json d = {{"from", prev->input.session},
                {"to", n.input.session},
                {"angle_arcsec", rad_to_arcsec(phi.norm())},
                {"rotation_body_arcsec",
                 {rad_to_arcsec(phi.x()), rad_to_arcsec(phi.y()), rad_to_arcsec(phi.z())}}};
      const auto d0 = utc_days(prev->stats.first_utc);
      const auto d1 = utc_days(n.stats.first_utc);
      d["days"] = (d0 && d1) ? json(*d1 - *d0) : json(nullptr);
      drift.push_back(d);
    }
    prev = &n;
    prev_C = C;
  }
  return drift;
}

}  // namespace

json campaign_summary(const std::vector<CampaignNight>& nights) {
  json s;
  std::size_t ok = 0;
  json verdicts = {{"pass", 0}, {"fail", 0}, {"inconclusive", 0}, {"none", 0}};
  for (const CampaignNight& n : nights) {
    if (!n.ok) continue;
    ++ok;
    const std::string v = n.stats.verdict ? n.stats.verdict->result : "none";
    const std::string key = verdicts.contains(v) ? v : "none";
    verdicts[key] = verdicts[key].get<int>() + 1;
  }
  s["nights"] = nights.size();
  s["ok"] = ok;
  s["failed"] = nights.size() - ok;
  s["verdicts"] = verdicts;

  // Per axis: the nights' std (null where a night failed or has none), aligned with "nights".
  json std_block = json::object();
  for (std::size_t k = 0; k < 3; ++k) {
    json per_night = json::array(), ci = json::array();
    std::vector<double> days, values;
    double lo = INFINITY, hi = -INFINITY, sum = 0.0;
    for (const CampaignNight& n : nights) {
      const StatsAxisError* a = n.ok ? &n.stats.error_arcsec[k] : nullptr;
      if (!a || !a->std) {
        per_night.push_back(nullptr);
        ci.push_back(nullptr);
        continue;
      }
      const double v = *a->std;
      per_night.push_back(v);
      ci.push_back(a->std_ci95 ? json(*a->std_ci95) : json(nullptr));
      lo = std::min(lo, v);
      hi = std::max(hi, v);
      sum += v;
      values.push_back(v);
      if (auto d = utc_days(n.stats.first_utc)) days.push_back(*d);
    }
    json a = {{"per_night", per_night}, {"ci95", ci}};
    if (values.empty()) {
      a["min"] = a["max"] = a["mean"] = nullptr;
    } else {
      a["min"] = lo;
      a["max"] = hi;
      a["mean"] = sum / static_cast<double>(values.size());
    }
    a["trend_arcsec_per_day"] =
        days.size() == values.size() ? opt(slope(days, values)) : json(nullptr);
    std_block[kAxes[k]] = a;
  }
  s["std_arcsec"] = std_block;
  s["frame_drift"] = frame_drift(nights);
  std::optional<double> max_angle;
  for (const json& d : s["frame_drift"])
    max_angle = std::max(max_angle.value_or(0.0), d["angle_arcsec"].get<double>());
  s["frame_drift_max_arcsec"] = opt(max_angle);
  return s;
}

json make_campaign_json(const std::vector<CampaignNight>& nights) {
  json arr = json::array();
  for (const CampaignNight& n : nights) {
    json e = {{"session", n.input.session}, {"inputs", n.input.captures}, {"ok", n.ok}};
    if (n.ok) {
      e["stats"] = to_json(n.stats);
      e["temperature_degC"] = n.temperature_degC ? json{{"min", (*n.temperature_degC)[0]},
                                                        {"max", (*n.temperature_degC)[1]}}
                                                 : json(nullptr);
      e["warnings"] = n.warnings;
      e["config_notes"] = n.notes;
    } else {
      e["error"] = n.error;
      e["exit_status"] = n.exit_code;
    }
    arr.push_back(std::move(e));
  }
  json doc;
  doc["schema"] = "nightsky-campaign/1";
  doc["nights"] = arr;
  doc["summary"] = campaign_summary(nights);
  return doc;
}

namespace {

std::string fmt(const std::optional<double>& v, const char* f = "%.3f") {
  if (!v) return "-";
  char buf[64];
  std::snprintf(buf, sizeof buf, f, *v);
  return buf;
}

std::string fmt(const json& v, const char* f = "%.3f") {
  return fmt(v.is_number() ? std::optional<double>(v.get<double>()) : std::nullopt, f);
}

}  // namespace

StatsSnapshot campaign_night_stats(const json& night, std::size_t index) {
  const std::string at = "nights[" + std::to_string(index) + "].stats";
  const auto session = night.find("session");
  const std::string who =
      "campaign document: night " +
      (session != night.end() && session->is_string() ? session->get<std::string>()
                                                      : std::to_string(index + 1)) +
      ": ";
  const auto stats = night.find("stats");
  if (stats == night.end()) throw StatsDocumentError(at, who + "`stats` is missing");
  try {
    return stats_from_json(*stats);
  } catch (const StatsDocumentError& e) {
    throw StatsDocumentError(at + "." + e.key(), who + e.what());
  }
}

std::string format_campaign_text(const json& c) {
  std::ostringstream o;
  const json& s = c["summary"];
  o << "nightsky campaign: " << s["nights"].get<std::size_t>() << " nights, "
    << s["ok"].get<std::size_t>() << " analysed, " << s["failed"].get<std::size_t>()
    << " failed\n\n";
  o << "  night                          start (UTC)                span h  accepted  rejected"
       "   std x / y / z (arcsec)       verdict       temp degC\n";
  const json& nights = c["nights"];
  for (std::size_t i = 0; i < nights.size(); ++i) {
    const json& n = nights[i];
    char line[400];
    if (!n.value("ok", false)) {
      std::snprintf(line, sizeof line, "  %-30s FAILED: %s\n",
                    n["session"].get<std::string>().c_str(), n["error"].get<std::string>().c_str());
      o << line;
      continue;
    }
    const StatsSnapshot st = campaign_night_stats(n, i);
    const StatsErrorBlock& e = st.error_arcsec;
    const std::string stds = fmt(e.x.std) + " / " + fmt(e.y.std) + " / " + fmt(e.z.std);
    const json& t = n["temperature_degC"];
    const std::string temp =
        t.is_object() ? fmt(t["min"], "%.1f") + " .. " + fmt(t["max"], "%.1f") : std::string("-");
    const std::optional<double> span_h =
        st.span_s ? std::optional<double>(*st.span_s / 3600.0) : std::nullopt;
    std::snprintf(line, sizeof line, "  %-30s %-24s %8s %9llu %9llu   %-28s %-13s %s\n",
                  n["session"].get<std::string>().c_str(), st.first_utc.value_or("-").c_str(),
                  fmt(span_h, "%.2f").c_str(), static_cast<unsigned long long>(st.samples.accepted),
                  static_cast<unsigned long long>(st.samples.rejected.total()), stds.c_str(),
                  (st.verdict ? st.verdict->result : std::string("none")).c_str(), temp.c_str());
    o << line;
  }
  const json& v = s["verdicts"];
  o << "\n  verdicts   pass " << v["pass"].get<int>() << "  fail " << v["fail"].get<int>()
    << "  inconclusive " << v["inconclusive"].get<int>() << "  none " << v["none"].get<int>()
    << "\n";
  o << "  std trend (arcsec/day)";
  for (const char* k : kAxes)
    o << "   " << k << " " << fmt(s["std_arcsec"][k]["trend_arcsec_per_day"], "%+.4f");
  o << "\n";
  for (const json& d : s["frame_drift"]) {
    const json& r = d["rotation_body_arcsec"];
    o << "  frame drift  " << d["from"].get<std::string>() << " -> " << d["to"].get<std::string>()
      << "  " << fmt(d["angle_arcsec"], "%.2f") << "\"  (body x " << fmt(r[0], "%+.2f") << " y "
      << fmt(r[1], "%+.2f") << " z " << fmt(r[2], "%+.2f") << ")\n";
  }
  return o.str();
}

}  // namespace nightsky
