#include "nightsky/pipeline/prometheus_text.hpp"

#include <charconv>
#include <cmath>
#include <cstdint>
#include <optional>
#include <vector>

namespace nightsky {

namespace {

using json = nlohmann::json;

/// A label value between double quotes: backslash, quote and newline escaped (exposition
/// format). The text is already UTF-8 (sanitised where it entered the document).
std::string label_value(std::string_view v) {
  std::string s;
  s.reserve(v.size());
  for (char c : v) {
    if (c == '\\') {
      s += "\\\\";
    } else if (c == '"') {
      s += "\\\"";
    } else if (c == '\n') {
      s += "\\n";
    } else {
      s += c;
    }
  }
  return s;
}

/// The shortest decimal that reads back to the same double (Go's ParseFloat reads it), so the
/// textfile and stats.json carry the same value.
std::string number(double v) {
  if (std::isnan(v)) return "NaN";
  if (std::isinf(v)) return v > 0 ? "+Inf" : "-Inf";
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

struct Sample {
  std::vector<std::pair<std::string, std::string>> labels;
  std::string value;
};

class Textfile {
 public:
  void family(std::string_view name, std::string_view type, std::string_view help,
              const std::vector<Sample>& samples) {
    if (samples.empty()) return;
    out_ += "# HELP ";
    out_ += name;
    out_ += ' ';
    out_ += help;  // fixed texts below: no backslash or newline to escape
    out_ += "\n# TYPE ";
    out_ += name;
    out_ += ' ';
    out_ += type;
    out_ += '\n';
    for (const Sample& s : samples) {
      out_ += name;
      if (!s.labels.empty()) {
        out_ += '{';
        for (std::size_t i = 0; i < s.labels.size(); ++i) {
          if (i) out_ += ',';
          out_ += s.labels[i].first + "=\"" + label_value(s.labels[i].second) + "\"";
        }
        out_ += '}';
      }
      out_ += ' ';
      out_ += s.value;
      out_ += '\n';
    }
  }
  std::string take() { return std::move(out_); }

 private:
  std::string out_;
};

const json* find(const json& j, std::initializer_list<std::string_view> path) {
  const json* at = &j;
  for (std::string_view k : path) {
    if (!at->is_object()) return nullptr;
    const auto it = at->find(k);
    if (it == at->end()) return nullptr;
    at = &*it;
  }
  return at;
}

std::optional<double> number_at(const json& j, std::initializer_list<std::string_view> path) {
  const json* v = find(j, path);
  if (v == nullptr || !v->is_number()) return std::nullopt;
  return v->get<double>();
}

std::string integer(const json& v) {
  if (v.is_number_unsigned()) return std::to_string(v.get<std::uint64_t>());
  if (v.is_number_integer()) return std::to_string(v.get<std::int64_t>());
  return number(v.get<double>());
}

constexpr const char* kAxes[3] = {"x", "y", "z"};

/// Whole seconds and the fraction apart: a double of the nanosecond count itself is off by up to
/// 128 ns (1.8e18 needs 61 bits), which would show as ...000.2500002.
double unix_seconds(UtcNs t) {
  return static_cast<double>(t.ns / kNsPerSecond) + static_cast<double>(t.ns % kNsPerSecond) * 1e-9;
}

void error_std(const json& error_block, const std::string& window, std::vector<Sample>& out) {
  for (const char* axis : kAxes) {
    if (const auto v = number_at(error_block, {axis, "std"}))
      out.push_back({{{"axis", axis}, {"window", window}}, number(*v)});
  }
}

/// The night's figures: samples by outcome, the std per axis and window, the specification
/// and the verdict per axis.
void add_figure_families(Textfile& t, const json& stats) {
  std::vector<Sample> samples;
  if (const json* a = find(stats, {"samples", "accepted"}); a && a->is_number())
    samples.push_back({{{"result", "accepted"}}, integer(*a)});
  if (const json* r = find(stats, {"samples", "rejected"}); r && r->is_object()) {
    for (const auto& [reason, n] : r->items())
      if (n.is_number()) samples.push_back({{{"result", reason}}, integer(n)});
  }
  t.family("nightsky_samples_total", "counter",
           "Samples (COMBINATION requests) by outcome: accepted, or the rejection reason "
           "(docs/method.md section 7).",
           samples);

  std::vector<Sample> stds;
  if (const json* e = find(stats, {"error_arcsec"})) error_std(*e, "night", stds);
  if (const json* w = find(stats, {"windows"}); w && w->is_object()) {
    for (const auto& [name, block] : w->items())
      if (const json* e = find(block, {"error_arcsec"})) error_std(*e, name, stds);
  }
  t.family("nightsky_error_std_arcsec", "gauge",
           "Standard deviation of the attitude error about each body axis, arcseconds, over the "
           "night or a rolling window.",
           stds);

  std::vector<Sample> specs;
  for (const char* axis : kAxes) {
    if (const auto v = number_at(stats, {"verdict", "spec_1sigma_arcsec", axis}))
      specs.push_back({{{"axis", axis}}, number(*v)});
  }
  t.family("nightsky_spec_std_arcsec", "gauge",
           "The specification the verdict judges each axis against: its 1-sigma error, "
           "arcseconds.",
           specs);

  std::vector<Sample> verdicts;
  for (const char* axis : kAxes) {
    const json* r = find(stats, {"verdict", axis, "result"});
    if (r == nullptr || !r->is_string()) continue;
    if (const auto v = prometheus_verdict_value(r->get<std::string>()))
      verdicts.push_back({{{"axis", axis}}, std::to_string(*v)});
  }
  t.family("nightsky_verdict", "gauge",
           "Verdict per axis against the specification at 95 % confidence: 1 pass, 0 "
           "inconclusive, -1 fail (absent before there is one).",
           verdicts);
}

/// The link's, the clock's, the device's and the capture's health, and the tracker's identity.
void add_health_families(Textfile& t, const json& stats, UtcNs now) {
  if (const json* s = find(stats, {"clock", "synchronised"}); s && s->is_boolean()) {
    t.family("nightsky_clock_synchronised", "gauge",
             "1 when the kernel said the system clock was synchronised at the latest clock "
             "check, else 0.",
             {{{}, s->get<bool>() ? "1" : "0"}});
  }
  if (const json* d = find(stats, {"daemon", "device_open"}); d && d->is_boolean()) {
    t.family("nightsky_device_connected", "gauge",
             "1 while nightskyd has the tracker's serial device open, else 0.",
             {{{}, d->get<bool>() ? "1" : "0"}});
  }
  const json* last = find(stats, {"last_utc"});
  if (last && last->is_string()) {
    if (const auto t_last = parse_utc_iso(last->get<std::string>())) {
      t.family("nightsky_last_sample_age_seconds", "gauge",
               "Seconds from the last accepted sample to when this file was written.",
               {{{}, number(static_cast<double>(now.ns - t_last->ns) / 1e9)}});
      t.family("nightsky_last_sample_timestamp_seconds", "gauge",
               "Unix time of the last accepted sample (time() minus it is the age at scrape "
               "time).",
               {{{}, number(unix_seconds(*t_last))}});
    }
  }
  if (const auto e = number_at(stats, {"clock", "esterror_s"})) {
    t.family("nightsky_clock_estimated_error_seconds", "gauge",
             "The kernel's estimated error of the system clock at the latest clock check "
             "(adjtimex esterror), seconds.",
             {{{}, number(*e)}});
  }
  // Counters of the live daemon's block (absent from a replay's document).
  const auto counter = [&](std::string_view name, std::initializer_list<std::string_view> path,
                           std::string_view help) {
    if (const json* v = find(stats, path); v && v->is_number())
      t.family(name, "counter", help, {{{}, integer(*v)}});
  };
  counter("nightsky_link_bad_frames_total", {"link", "bad_frames"},
          "Frames on the serial link that could not be decoded (CRC, framing, junk, strays).");
  counter("nightsky_link_reconnects_total", {"daemon", "reconnects"},
          "Times nightskyd reopened the tracker's serial device after losing it.");
  counter("nightsky_device_losses_total", {"daemon", "device_losses"},
          "Times the tracker's serial device was lost (unplugged, I/O error).");
  counter("nightsky_capture_write_errors_total", {"daemon", "capture_write_errors"},
          "Failed writes of the session's capture (the records wait in the writer's backlog).");
  counter("nightsky_capture_dropped_records_total", {"daemon", "capture_dropped_records"},
          "Capture records the writer could not keep (backlog overflow, disk still full at the "
          "stop).");
  if (const json* id = find(stats, {"tracker", "ident"}); id && id->is_string()) {
    t.family("nightsky_tracker_info", "gauge",
             "Always 1; the tracker's identification (PING reply) as a label.",
             {{{{"ident", id->get<std::string>()}}, "1"}});
  }
}

}  // namespace

std::optional<int> prometheus_verdict_value(std::string_view result) {
  if (result == "pass") return 1;
  if (result == "inconclusive") return 0;
  if (result == "fail") return -1;
  return std::nullopt;
}

std::string format_prometheus_textfile(const json& stats, UtcNs now) {
  Textfile t;
  add_figure_families(t, stats);
  add_health_families(t, stats, now);
  t.family("nightsky_build_info", "gauge", "Always 1; the version of nightsky as a label.",
           {{{{"version", NIGHTSKY_VERSION}}, "1"}});
  return t.take();
}

}  // namespace nightsky
