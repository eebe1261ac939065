// The stats document's one serialisation each way (stats_snapshot.hpp). Objects are nlohmann's
// (sorted keys), numbers are written with the type they have here, so a document read and
// written again is the same text.
#include "nightsky/stats/stats_snapshot.hpp"

#include <cmath>
#include <limits>

namespace nightsky {

namespace {

using json = nlohmann::json;

// ---- writing ------------------------------------------------------------------------------

json out(double v) {
  return v;
}
json out(std::uint64_t v) {
  return v;
}
json out(int v) {
  return v;
}
json out(bool v) {
  return v;
}
json out(const std::string& v) {
  return v;
}
template <class T, std::size_t N>
json out(const std::array<T, N>& a) {
  json j = json::array();
  for (const T& v : a) j.push_back(out(v));
  return j;
}
template <class T>
json out(const std::optional<T>& v) {
  return v ? out(*v) : json(nullptr);
}
template <class T>
json out(const std::vector<T>& a) {
  json j = json::array();
  for (const T& v : a) j.push_back(out(v));
  return j;
}

/// Writes the key only when the value is there (keys a document may lack).
template <class T>
void put_present(json& j, const char* key, const std::optional<T>& v) {
  if (v) j[key] = out(*v);
}

template <class T, class F>
json xyz(const PerAxis<T>& a, F f) {
  json j = json::object();
  j["x"] = f(a.x);
  j["y"] = f(a.y);
  j["z"] = f(a.z);
  return j;
}

json rejected_json(const RejectionCounts& r) {
  json j = json::object();
  for (std::size_t i = 0; i < kRejectionCount; ++i) j[std::string(kRejectionNames[i])] = r.n[i];
  return j;
}

json samples_json(const StatsSamples& s) {
  return {{"accepted", s.accepted}, {"rejected", rejected_json(s.rejected)}};
}

json series_json(const StatsSeries& s) {
  json j = json::object();
  j["mean"] = out(s.mean);
  j["rms"] = out(s.rms);
  j["std"] = out(s.std);
  j["three_sigma"] = out(s.three_sigma);
  j["max_abs"] = out(s.max_abs);
  return j;
}

json error_block_json(const StatsErrorBlock& e) {
  json j = xyz(static_cast<const PerAxis<StatsAxisError>&>(e), [](const StatsAxisError& a) {
    json b = series_json(a);
    b["n_eff"] = out(a.n_eff);
    b["std_ci95"] = out(a.std_ci95);
    return b;
  });
  const StatsCrossBoresight& c = e.cross_boresight;
  j["cross_boresight"] = {{"rms", out(c.rms)},
                          {"three_sigma", out(c.three_sigma)},
                          {"std", out(c.std)},
                          {"n_eff", out(c.n_eff)},
                          {"std_ci95", out(c.std_ci95)}};
  return j;
}

json verdict_json_of(const StatsVerdict& v) {
  json j = xyz(static_cast<const PerAxis<StatsAxisVerdict>&>(v), [](const StatsAxisVerdict& a) {
    json b = {{"result", a.result}, {"hours_to_conclusive", out(a.hours_to_conclusive)}};
    put_present(b, "reason", a.reason);
    return b;
  });
  j["confidence"] = v.confidence;
  j["spec_1sigma_arcsec"] = xyz(v.spec_1sigma_arcsec, [](double d) { return json(d); });
  j["result"] = v.result;
  j["reasons"] = out(v.reasons);
  return j;
}

json classes_json(const StatsErrorClasses& c) {
  json j = xyz(static_cast<const PerAxis<StatsClassesAxis>&>(c), [](const StatsClassesAxis& a) {
    json b = {{"temporal_noise", out(a.temporal_noise)},
              {"pixel_spatial", out(a.pixel_spatial)},
              {"fov_spatial", out(a.fov_spatial)},
              {"slow", out(a.slow)},
              {"total", a.total}};
    put_present(b, "unresolved", a.unresolved);
    return b;
  });
  j["tau_px_s"] = c.tau_px_s;
  j["tau_fov_s"] = c.tau_fov_s;
  put_present(j, "bias", c.bias);
  json reasons = json::object();
  for (const auto& [k, v] : c.reasons) reasons[k] = v;
  j["reasons"] = reasons;
  if (c.thermal) {
    const StatsThermal& t = *c.thermal;
    json tj = xyz(static_cast<const PerAxis<StatsThermalAxis>&>(t), [](const StatsThermalAxis& a) {
      json b = {{"slope_arcsec_per_degC", a.slope_arcsec_per_degC}, {"ci95", out(a.ci95)}};
      put_present(b, "n_eff", a.n_eff);
      return b;
    });
    tj["samples"] = t.samples;
    put_present(tj, "temperature_std_degC", t.temperature_std_degC);
    j["thermal"] = tj;
  }
  return j;
}

json class_interval_json(const std::optional<StatsClassInterval>& iv) {
  if (!iv) return nullptr;
  json j = {{"ci95", out(iv->ci95)},
            {"significant", iv->significant},
            {"upper_bound", out(iv->upper_bound)}};
  put_present(j, "detection_limit", iv->detection_limit);
  return j;
}

json classes_ci_json(const std::optional<StatsErrorClassesCi>& c) {
  if (!c) return nullptr;
  return xyz(*c, [](const StatsClassesCiAxis& a) {
    json j = json::object();
    j["temporal_noise"] = class_interval_json(a.temporal_noise);
    j["pixel_spatial"] = class_interval_json(a.pixel_spatial);
    j["fov_spatial"] = class_interval_json(a.fov_spatial);
    j["slow"] = class_interval_json(a.slow);
    return j;
  });
}

json allan_json(const StatsAllan& a) {
  json j = xyz(static_cast<const PerAxis<std::vector<double>>&>(a),
               [](const std::vector<double>& v) { return out(v); });
  j["tau_s"] = out(a.tau_s);
  j["differences"] = out(a.differences);
  j["terms"] = out(a.terms);
  j["estimator"] = a.estimator;
  j["ci95"] = xyz(a.ci95, [](const auto& v) { return out(v); });
  j["edf"] = xyz(a.edf, [](const auto& v) { return out(v); });
  j["noise_alpha"] = xyz(a.noise_alpha, [](const auto& v) { return out(v); });
  return j;
}

json window_json(const StatsWindow& w) {
  json j = {{"seconds", w.seconds},
            {"samples", w.samples},
            {"error_arcsec", error_block_json(w.error_arcsec)}};
  j["error_classes_arcsec"] =
      w.error_classes_arcsec ? classes_json(*w.error_classes_arcsec) : json(nullptr);
  j["error_classes_ci95_arcsec"] = classes_ci_json(w.error_classes_ci95_arcsec);
  put_present(j, "error_classes_reason", w.error_classes_reason);
  return j;
}

json clock_json(const StatsClock& c) {
  return {{"events", c.events},
          {"unsynchronised_events", c.unsynchronised_events},
          {"worst_esterror_s", out(c.worst_esterror_s)},
          {"synchronised", out(c.synchronised)},
          {"esterror_s", out(c.esterror_s)},
          {"max_error_s", c.max_error_s}};
}

json daemon_json(const StatsDaemon& d) {
  json j = {{"reconnects", d.reconnects},
            {"device_losses", d.device_losses},
            {"polls_sent", d.polls_sent},
            {"slots_missed", d.slots_missed},
            {"session", d.session}};
  put_present(j, "capture_dropped_records", d.capture_dropped_records);
  put_present(j, "capture_write_errors", d.capture_write_errors);
  put_present(j, "device_open", d.device_open);
  return j;
}

// ---- reading ------------------------------------------------------------------------------

std::string found_text(const json& v) {
  return std::string("found ") + (v.is_null() ? "null" : v.type_name());
}

[[noreturn]] void fail(const std::string& path, const std::string& expected, const json& v) {
  throw StatsDocumentError(
      path, "stats document: `" + path + "`: expected " + expected + ", " + found_text(v));
}

std::string join(const std::string& path, const std::string& key) {
  return path.empty() ? key : path + "." + key;
}

const json& object_at(const json& v, const std::string& path) {
  if (!v.is_object()) fail(path.empty() ? "(document)" : path, "an object", v);
  return v;
}

void read(const json& v, const std::string& p, double& out);
void read(const json& v, const std::string& p, std::uint64_t& out);
void read(const json& v, const std::string& p, std::int64_t& out);
void read(const json& v, const std::string& p, int& out);
void read(const json& v, const std::string& p, bool& out);
void read(const json& v, const std::string& p, std::string& out);
void read(const json& v, const std::string& p, RejectionCounts& out);
void read(const json& v, const std::string& p, StatsSamples& out);
void read(const json& v, const std::string& p, StatsSeries& out);
void read(const json& v, const std::string& p, StatsAxisError& out);
void read(const json& v, const std::string& p, StatsErrorBlock& out);
void read(const json& v, const std::string& p, StatsAxisVerdict& out);
void read(const json& v, const std::string& p, StatsClassesAxis& out);
void read(const json& v, const std::string& p, StatsThermalAxis& out);
void read(const json& v, const std::string& p, StatsErrorClasses& out);
void read(const json& v, const std::string& p, StatsClassInterval& out);
void read(const json& v, const std::string& p, StatsClassesCiAxis& out);
void read(const json& v, const std::string& p, StatsAxis& out);
void read(const json& v, const std::string& p, StatsMeanOfAxes& out);
void read(const json& v, const std::string& p, StatsWindow& out);
void read(const json& v, const std::string& p, StatsMark& out);
void read(const json& v, const std::string& p, StatsClockSegment& out);
template <class T>
void read(const json& v, const std::string& p, std::optional<T>& out);
template <class T>
void read(const json& v, const std::string& p, std::vector<T>& out);
template <class T, std::size_t N>
void read(const json& v, const std::string& p, std::array<T, N>& out);
template <class T>
void read(const json& v, const std::string& p, std::map<std::string, T>& out);

/// A key the document must hold.
const json& member(const json& o, const std::string& p, const char* key) {
  const auto it = o.find(key);
  if (it == o.end()) {
    const std::string path = join(p, key);
    throw StatsDocumentError(path, "stats document: `" + path + "` is missing");
  }
  return *it;
}

/// The object a key must hold.
const json& block(const json& o, const std::string& p, const char* key) {
  return object_at(member(o, p, key), join(p, key));
}

template <class T>
void req(const json& o, const std::string& p, const char* key, T& out) {
  read(member(o, p, key), join(p, key), out);
}

/// A key that may be null or absent (nullopt).
template <class T>
void opt(const json& o, const std::string& p, const char* key, std::optional<T>& out) {
  const auto it = o.find(key);
  if (it == o.end() || it->is_null()) {
    out.reset();
    return;
  }
  T v{};
  read(*it, join(p, key), v);
  out = std::move(v);
}

template <class T>
void read_xyz(const json& v, const std::string& p, PerAxis<T>& out) {
  object_at(v, p);
  req(v, p, "x", out.x);
  req(v, p, "y", out.y);
  req(v, p, "z", out.z);
}

void read(const json& v, const std::string& p, double& out) {
  if (v.is_null()) {
    out = std::numeric_limits<double>::quiet_NaN();  // nlohmann's dump() of a non-finite double
  } else if (v.is_number()) {
    out = v.get<double>();
  } else {
    fail(p, "a number", v);
  }
}
void read(const json& v, const std::string& p, std::uint64_t& out) {
  // A document built in C++ holds a literal 3 as a signed integer; parsed, as an unsigned one.
  if (!v.is_number_unsigned() && !(v.is_number_integer() && v.get<std::int64_t>() >= 0))
    fail(p, "a non-negative integer", v);
  out = v.get<std::uint64_t>();
}
void read(const json& v, const std::string& p, std::int64_t& out) {
  if (!v.is_number_integer()) fail(p, "an integer", v);
  out = v.get<std::int64_t>();
}
void read(const json& v, const std::string& p, int& out) {
  if (!v.is_number_integer() || v.get<std::int64_t>() < std::numeric_limits<int>::min() ||
      v.get<std::int64_t>() > std::numeric_limits<int>::max())
    fail(p, "a small integer", v);
  out = v.get<int>();
}
void read(const json& v, const std::string& p, bool& out) {
  if (!v.is_boolean()) fail(p, "true or false", v);
  out = v.get<bool>();
}
void read(const json& v, const std::string& p, std::string& out) {
  if (!v.is_string()) fail(p, "a string", v);
  out = v.get<std::string>();
}
template <class T>
void read(const json& v, const std::string& p, std::optional<T>& out) {
  if (v.is_null()) {
    out.reset();
    return;
  }
  T t{};
  read(v, p, t);
  out = std::move(t);
}
template <class T>
void read(const json& v, const std::string& p, std::vector<T>& out) {
  if (!v.is_array()) fail(p, "an array", v);
  out.clear();
  out.reserve(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) {
    T t{};
    read(v[i], p + "[" + std::to_string(i) + "]", t);
    out.push_back(std::move(t));
  }
}
template <class T, std::size_t N>
void read(const json& v, const std::string& p, std::array<T, N>& out) {
  if (!v.is_array() || v.size() != N) fail(p, "an array of " + std::to_string(N), v);
  for (std::size_t i = 0; i < N; ++i) read(v[i], p + "[" + std::to_string(i) + "]", out[i]);
}
template <class T>
void read(const json& v, const std::string& p, std::map<std::string, T>& out) {
  object_at(v, p);
  out.clear();
  for (const auto& [k, e] : v.items()) read(e, join(p, k), out[k]);
}

void read(const json& v, const std::string& p, RejectionCounts& out) {
  object_at(v, p);
  for (std::size_t i = 0; i < kRejectionCount; ++i) {
    const std::string key(kRejectionNames[i]);
    if (static_cast<Rejection>(i) == Rejection::clock && !v.contains(key)) {
      out.n[i] = 0;  // a document from before the clock rule
      continue;
    }
    req(v, p, key.c_str(), out.n[i]);
  }
}
void read(const json& v, const std::string& p, StatsSamples& out) {
  object_at(v, p);
  req(v, p, "accepted", out.accepted);
  req(v, p, "rejected", out.rejected);
}
void read(const json& v, const std::string& p, StatsSeries& out) {
  object_at(v, p);
  req(v, p, "mean", out.mean);
  req(v, p, "rms", out.rms);
  req(v, p, "std", out.std);
  req(v, p, "three_sigma", out.three_sigma);
  req(v, p, "max_abs", out.max_abs);
}
void read(const json& v, const std::string& p, StatsAxisError& out) {
  read(v, p, static_cast<StatsSeries&>(out));
  opt(v, p, "n_eff", out.n_eff);
  opt(v, p, "std_ci95", out.std_ci95);
}
void read(const json& v, const std::string& p, StatsErrorBlock& out) {
  read_xyz(v, p, static_cast<PerAxis<StatsAxisError>&>(out));
  const std::string cp = join(p, "cross_boresight");
  const json* it = &block(v, p, "cross_boresight");
  StatsCrossBoresight& c = out.cross_boresight;
  req(*it, cp, "rms", c.rms);
  req(*it, cp, "three_sigma", c.three_sigma);
  opt(*it, cp, "std", c.std);
  opt(*it, cp, "n_eff", c.n_eff);
  opt(*it, cp, "std_ci95", c.std_ci95);
}
void read(const json& v, const std::string& p, StatsAxisVerdict& out) {
  object_at(v, p);
  req(v, p, "result", out.result);
  req(v, p, "hours_to_conclusive", out.hours_to_conclusive);
  opt(v, p, "reason", out.reason);
}
void read(const json& v, const std::string& p, StatsClassesAxis& out) {
  object_at(v, p);
  req(v, p, "temporal_noise", out.temporal_noise);
  req(v, p, "pixel_spatial", out.pixel_spatial);
  req(v, p, "fov_spatial", out.fov_spatial);
  req(v, p, "slow", out.slow);
  req(v, p, "total", out.total);
  opt(v, p, "unresolved", out.unresolved);
}
void read(const json& v, const std::string& p, StatsThermalAxis& out) {
  object_at(v, p);
  req(v, p, "slope_arcsec_per_degC", out.slope_arcsec_per_degC);
  req(v, p, "ci95", out.ci95);
  opt(v, p, "n_eff", out.n_eff);
}
void read(const json& v, const std::string& p, StatsErrorClasses& out) {
  read_xyz(v, p, static_cast<PerAxis<StatsClassesAxis>&>(out));
  req(v, p, "tau_px_s", out.tau_px_s);
  req(v, p, "tau_fov_s", out.tau_fov_s);
  opt(v, p, "bias", out.bias);
  out.reasons.clear();
  if (v.contains("reasons")) req(v, p, "reasons", out.reasons);
  out.thermal.reset();
  if (const auto it = v.find("thermal"); it != v.end()) {
    const std::string tp = join(p, "thermal");
    StatsThermal t;
    read_xyz(*it, tp, static_cast<PerAxis<StatsThermalAxis>&>(t));
    req(*it, tp, "samples", t.samples);
    opt(*it, tp, "temperature_std_degC", t.temperature_std_degC);
    out.thermal = std::move(t);
  }
}
void read(const json& v, const std::string& p, StatsClassInterval& out) {
  object_at(v, p);
  req(v, p, "ci95", out.ci95);
  req(v, p, "significant", out.significant);
  req(v, p, "upper_bound", out.upper_bound);
  opt(v, p, "detection_limit", out.detection_limit);
}
void read(const json& v, const std::string& p, StatsClassesCiAxis& out) {
  object_at(v, p);
  req(v, p, "temporal_noise", out.temporal_noise);
  req(v, p, "pixel_spatial", out.pixel_spatial);
  req(v, p, "fov_spatial", out.fov_spatial);
  req(v, p, "slow", out.slow);
}
void read(const json& v, const std::string& p, StatsAxis& out) {
  object_at(v, p);
  req(v, p, "dec_std_arcsec", out.dec_std_arcsec);
  req(v, p, "ra_rate_rad_s", out.ra_rate_rad_s);
}
void read(const json& v, const std::string& p, StatsMeanOfAxes& out) {
  object_at(v, p);
  req(v, p, "q_body_itrs", out.q_body_itrs);
  req(v, p, "angle_from_wahba_arcsec", out.angle_from_wahba_arcsec);
}
void read(const json& v, const std::string& p, StatsWindow& out) {
  object_at(v, p);
  req(v, p, "seconds", out.seconds);
  req(v, p, "samples", out.samples);
  req(v, p, "error_arcsec", out.error_arcsec);
  opt(v, p, "error_classes_arcsec", out.error_classes_arcsec);
  opt(v, p, "error_classes_reason", out.error_classes_reason);
  if (v.contains("error_classes_ci95_arcsec") && !v["error_classes_ci95_arcsec"].is_null()) {
    StatsErrorClassesCi c;
    read_xyz(v["error_classes_ci95_arcsec"], join(p, "error_classes_ci95_arcsec"), c);
    out.error_classes_ci95_arcsec = c;
  } else {
    out.error_classes_ci95_arcsec.reset();
  }
}
void read(const json& v, const std::string& p, StatsMark& out) {
  object_at(v, p);
  req(v, p, "utc", out.utc);
  req(v, p, "t_ns", out.t_ns);
  req(v, p, "text", out.text);
}
void read(const json& v, const std::string& p, StatsClockSegment& out) {
  object_at(v, p);
  req(v, p, "index", out.index);
  req(v, p, "step_before_s", out.step_before_s);
  req(v, p, "began_utc", out.began_utc);
  req(v, p, "samples", out.samples);
  req(v, p, "first_utc", out.first_utc);
  req(v, p, "last_utc", out.last_utc);
  req(v, p, "span_s", out.span_s);
  req(v, p, "error_arcsec", out.error_arcsec);
  req(v, p, "verdict", out.verdict);
}

/// An optional block with its own reader: absent or null -> nullopt.
template <class T, class F>
void opt_block(const json& o, const std::string& p, const char* key, std::optional<T>& out, F f) {
  const auto it = o.find(key);
  if (it == o.end() || it->is_null()) {
    out.reset();
    return;
  }
  const std::string path = join(p, key);
  object_at(*it, path);
  T t{};
  f(*it, path, t);
  out = std::move(t);
}

}  // namespace

json to_json(const StatsDaemon& d) {
  return daemon_json(d);
}

json to_json(const StatsVerdict& v) {
  return verdict_json_of(v);
}

json to_json(const StatsClockSegment& s) {
  return {{"index", s.index},
          {"step_before_s", out(s.step_before_s)},
          {"began_utc", out(s.began_utc)},
          {"samples", samples_json(s.samples)},
          {"first_utc", out(s.first_utc)},
          {"last_utc", out(s.last_utc)},
          {"span_s", out(s.span_s)},
          {"error_arcsec", error_block_json(s.error_arcsec)},
          {"verdict", s.verdict}};
}

json to_json(const StatsClockSegments& s) {
  json list = json::array();
  for (const StatsClockSegment& seg : s.segments) list.push_back(to_json(seg));
  return {{"steps", s.steps},
          {"headline", s.headline},
          {"headline_rule", s.headline_rule},
          {"segments", list},
          {"segments_not_listed", s.segments_not_listed}};
}

json to_json(const StatsSnapshot& s) {
  json j = json::object();
  j["schema"] = s.schema;
  j["source"] = s.source;
  j["samples"] = samples_json(s.samples);
  const StatsLink& l = s.link;
  json link = {{"bad_frames", l.bad_frames}};
  put_present(link, "crc_errors", l.crc_errors);
  put_present(link, "junk_runs", l.junk_runs);
  put_present(link, "framing_errors", l.framing_errors);
  put_present(link, "stray_frames", l.stray_frames);
  put_present(link, "frames_ok", l.frames_ok);
  put_present(link, "requests", l.requests);
  put_present(link, "bytes_rx", l.bytes_rx);
  put_present(link, "bytes_tx", l.bytes_tx);
  put_present(link, "resets", l.resets);
  j["link"] = link;
  j["first_utc"] = out(s.first_utc);
  j["last_utc"] = out(s.last_utc);
  j["span_s"] = out(s.span_s);
  json corr = {{"aberration", s.corrections.aberration}};
  put_present(corr, "inertial_frame", s.corrections.inertial_frame);
  put_present(corr, "dut1_s", s.corrections.dut1_s);
  put_present(corr, "polar_motion_arcsec", s.corrections.polar_motion_arcsec);
  j["corrections"] = corr;
  j["error_arcsec"] = error_block_json(s.error_arcsec);
  if (s.verdict) j["verdict"] = verdict_json_of(*s.verdict);
  j["error_classes_arcsec"] =
      s.error_classes_arcsec ? classes_json(*s.error_classes_arcsec) : json(nullptr);
  j["error_classes_ci95_arcsec"] = classes_ci_json(s.error_classes_ci95_arcsec);
  j["axis_angle_arcsec"] = xyz(s.axis_angle_arcsec, series_json);
  const StatsEarthRate& e = s.earth_rate;
  json er = {{"measured_rad_s", out(e.measured_rad_s)},
             {"reference_rad_s", e.reference_rad_s},
             {"relative_error", out(e.relative_error)},
             {"slope_sigma_rad_s", out(e.slope_sigma_rad_s)}};
  put_present(er, "check", e.check);
  put_present(er, "reason", e.reason);
  j["earth_rate"] = er;
  j["axes"] = xyz(s.axes, [](const StatsAxis& a) -> json {
    return {{"dec_std_arcsec", out(a.dec_std_arcsec)}, {"ra_rate_rad_s", out(a.ra_rate_rad_s)}};
  });
  json ff = {{"q_body_itrs", out(s.fixed_frame.q_body_itrs)}};
  if (s.fixed_frame.mean_of_axes)
    ff["mean_of_axes"] = {
        {"q_body_itrs", out(s.fixed_frame.mean_of_axes->q_body_itrs)},
        {"angle_from_wahba_arcsec", s.fixed_frame.mean_of_axes->angle_from_wahba_arcsec}};
  j["fixed_frame"] = ff;
  json windows = json::object();
  for (const auto& [key, w] : s.windows) windows[key] = window_json(w);
  j["windows"] = windows;
  if (s.allan_deviation_arcsec) j["allan_deviation_arcsec"] = allan_json(*s.allan_deviation_arcsec);
  if (s.clock) j["clock"] = clock_json(*s.clock);
  if (s.marks) {
    json marks = json::array();
    for (const StatsMark& m : *s.marks)
      marks.push_back({{"utc", m.utc}, {"t_ns", m.t_ns}, {"text", m.text}});
    j["marks"] = marks;
  }
  put_present(j, "marks_total", s.marks_total);
  put_present(j, "marks_dropped", s.marks_dropped);
  if (s.marks) j["marks_dropped_utc"] = out(s.marks_dropped_utc);
  if (s.config)
    j["config"] = {{"source", s.config->source},
                   {"differs_from_capture", out(s.config->differs_from_capture)}};
  if (s.tracker)
    j["tracker"] = {{"ident", s.tracker->ident},
                    {"quaternion_order", s.tracker->quaternion_order},
                    {"quaternion_direction", s.tracker->quaternion_direction}};
  if (s.clock_segments) j["clock_segments"] = to_json(*s.clock_segments);
  if (s.daemon) j["daemon"] = daemon_json(*s.daemon);
  return j;
}

StatsClockSegments clock_segments_from_json(const json& v) {
  const std::string p = "clock_segments";
  object_at(v, p);
  StatsClockSegments s;
  req(v, p, "steps", s.steps);
  req(v, p, "headline", s.headline);
  req(v, p, "headline_rule", s.headline_rule);
  req(v, p, "segments", s.segments);
  req(v, p, "segments_not_listed", s.segments_not_listed);
  return s;
}

namespace {

void read_link(const json& it, StatsLink& l) {
  const std::string lp = "link";
  req(it, lp, "bad_frames", l.bad_frames);
  opt(it, lp, "crc_errors", l.crc_errors);
  opt(it, lp, "junk_runs", l.junk_runs);
  opt(it, lp, "framing_errors", l.framing_errors);
  opt(it, lp, "stray_frames", l.stray_frames);
  opt(it, lp, "frames_ok", l.frames_ok);
  opt(it, lp, "requests", l.requests);
  opt(it, lp, "bytes_rx", l.bytes_rx);
  opt(it, lp, "bytes_tx", l.bytes_tx);
  opt(it, lp, "resets", l.resets);
}

void read_corrections(const json& c, StatsCorrections& o) {
  req(c, "corrections", "aberration", o.aberration);
  opt(c, "corrections", "inertial_frame", o.inertial_frame);
  opt(c, "corrections", "dut1_s", o.dut1_s);
  opt(c, "corrections", "polar_motion_arcsec", o.polar_motion_arcsec);
}

/// earth_rate, axes and fixed_frame.
void read_frame_blocks(const json& j, StatsSnapshot& s) {
  const std::string p;
  {
    const json& e = block(j, p, "earth_rate");
    const std::string ep = "earth_rate";
    req(e, ep, "measured_rad_s", s.earth_rate.measured_rad_s);
    req(e, ep, "reference_rad_s", s.earth_rate.reference_rad_s);
    req(e, ep, "relative_error", s.earth_rate.relative_error);
    opt(e, ep, "slope_sigma_rad_s", s.earth_rate.slope_sigma_rad_s);
    opt(e, ep, "check", s.earth_rate.check);
    opt(e, ep, "reason", s.earth_rate.reason);
  }
  { read_xyz(member(j, p, "axes"), "axes", s.axes); }
  {
    const json& f = block(j, p, "fixed_frame");
    req(f, "fixed_frame", "q_body_itrs", s.fixed_frame.q_body_itrs);
    opt(f, "fixed_frame", "mean_of_axes", s.fixed_frame.mean_of_axes);
  }
}

void read_allan(const json& v, const std::string& ap, StatsAllan& a) {
  req(v, ap, "x", a.x);
  req(v, ap, "y", a.y);
  req(v, ap, "z", a.z);
  req(v, ap, "tau_s", a.tau_s);
  req(v, ap, "differences", a.differences);
  req(v, ap, "terms", a.terms);
  req(v, ap, "estimator", a.estimator);
  const auto sub = [&](const char* key, auto& per_axis) {
    const std::string kp = join(ap, key);
    if (!v.contains(key)) {
      per_axis = {};  // written before the intervals were
      return;
    }
    read_xyz(v[key], kp, per_axis);
  };
  sub("ci95", a.ci95);
  sub("edf", a.edf);
  sub("noise_alpha", a.noise_alpha);
}

/// What the daemon's and the newer documents add: clock, marks, config, tracker, clock
/// segments, daemon.
void read_session_blocks(const json& j, StatsSnapshot& s) {
  const std::string p;
  opt_block(j, p, "clock", s.clock, [](const json& v, const std::string& cp, StatsClock& c) {
    req(v, cp, "events", c.events);
    req(v, cp, "unsynchronised_events", c.unsynchronised_events);
    req(v, cp, "worst_esterror_s", c.worst_esterror_s);
    req(v, cp, "synchronised", c.synchronised);
    req(v, cp, "esterror_s", c.esterror_s);
    req(v, cp, "max_error_s", c.max_error_s);
  });
  opt(j, p, "marks", s.marks);
  opt(j, p, "marks_total", s.marks_total);
  opt(j, p, "marks_dropped", s.marks_dropped);
  opt(j, p, "marks_dropped_utc", s.marks_dropped_utc);
  opt_block(j, p, "config", s.config, [](const json& v, const std::string& cp, StatsConfig& c) {
    req(v, cp, "source", c.source);
    req(v, cp, "differs_from_capture", c.differs_from_capture);
  });
  opt_block(j, p, "tracker", s.tracker, [](const json& v, const std::string& tp, StatsTracker& t) {
    req(v, tp, "ident", t.ident);
    req(v, tp, "quaternion_order", t.quaternion_order);
    req(v, tp, "quaternion_direction", t.quaternion_direction);
  });
  if (j.contains("clock_segments") && !j["clock_segments"].is_null())
    s.clock_segments = clock_segments_from_json(j["clock_segments"]);
  opt_block(j, p, "daemon", s.daemon, [](const json& v, const std::string& dp, StatsDaemon& d) {
    req(v, dp, "reconnects", d.reconnects);
    req(v, dp, "device_losses", d.device_losses);
    req(v, dp, "polls_sent", d.polls_sent);
    req(v, dp, "slots_missed", d.slots_missed);
    req(v, dp, "session", d.session);
    opt(v, dp, "capture_dropped_records", d.capture_dropped_records);
    opt(v, dp, "capture_write_errors", d.capture_write_errors);
    opt(v, dp, "device_open", d.device_open);
  });
}

}  // namespace

StatsSnapshot stats_from_json(const json& j) {
  const std::string p;
  object_at(j, p);
  StatsSnapshot s;
  req(j, p, "schema", s.schema);
  if (s.schema != "nightsky-stats/1")
    throw StatsDocumentError("schema",
                             "stats document: `schema`: expected \"nightsky-stats/1\", "
                             "found \"" +
                                 s.schema + "\"");
  req(j, p, "source", s.source);
  req(j, p, "samples", s.samples);
  read_link(block(j, p, "link"), s.link);
  req(j, p, "first_utc", s.first_utc);
  req(j, p, "last_utc", s.last_utc);
  req(j, p, "span_s", s.span_s);
  read_corrections(block(j, p, "corrections"), s.corrections);
  req(j, p, "error_arcsec", s.error_arcsec);
  opt_block(j, p, "verdict", s.verdict, [](const json& v, const std::string& vp, StatsVerdict& o) {
    read_xyz(v, vp, static_cast<PerAxis<StatsAxisVerdict>&>(o));
    req(v, vp, "confidence", o.confidence);
    {
      read_xyz(member(v, vp, "spec_1sigma_arcsec"), join(vp, "spec_1sigma_arcsec"),
               o.spec_1sigma_arcsec);
    }
    req(v, vp, "result", o.result);
    req(v, vp, "reasons", o.reasons);
  });
  opt(j, p, "error_classes_arcsec", s.error_classes_arcsec);
  opt_block(
      j, p, "error_classes_ci95_arcsec", s.error_classes_ci95_arcsec,
      [](const json& v, const std::string& cp, StatsErrorClassesCi& o) { read_xyz(v, cp, o); });
  { read_xyz(member(j, p, "axis_angle_arcsec"), "axis_angle_arcsec", s.axis_angle_arcsec); }
  read_frame_blocks(j, s);
  req(j, p, "windows", s.windows);
  opt_block(j, p, "allan_deviation_arcsec", s.allan_deviation_arcsec, read_allan);
  read_session_blocks(j, s);
  return s;
}

}  // namespace nightsky
