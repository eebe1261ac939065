#include "nightsky/pipeline/prometheus_text.hpp"

#include <charconv>
#include <cmath>
#include <cstdint>
#include <map>
#include <optional>
#include <string_view>
#include <vector>

namespace nightsky {

namespace {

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

constexpr const char* kAxes[3] = {"x", "y", "z"};

/// Whole seconds and the fraction apart: a double of the nanosecond count itself is off by up to
/// 128 ns (1.8e18 needs 61 bits), which would show as ...000.2500002.
double unix_seconds(UtcNs t) {
  return static_cast<double>(t.ns / kNsPerSecond) + static_cast<double>(t.ns % kNsPerSecond) * 1e-9;
}

void error_std(const StatsErrorBlock& e, const std::string& window, std::vector<Sample>& out) {
  for (std::size_t k = 0; k < 3; ++k) {
    if (const auto& v = e[k].std)
      out.push_back({{{"axis", kAxes[k]}, {"window", window}}, number(*v)});
  }
}

/// The night's figures: samples by outcome, the std per axis and window, the specification
/// and the verdict per axis.
void add_figure_families(Textfile& t, const StatsSnapshot& stats) {
  std::vector<Sample> samples;
  samples.push_back({{{"result", "accepted"}}, std::to_string(stats.samples.accepted)});
  std::map<std::string_view, std::uint64_t> rejected;  // by name, as the document's keys are
  for (std::size_t i = 0; i < kRejectionCount; ++i)
    rejected[kRejectionNames[i]] = stats.samples.rejected.n[i];
  for (const auto& [reason, n] : rejected)
    samples.push_back({{{"result", std::string(reason)}}, std::to_string(n)});
  t.family("nightsky_samples_total", "counter",
           "Samples (COMBINATION requests) by outcome: accepted, or the rejection reason "
           "(docs/method.md section 7).",
           samples);

  std::vector<Sample> stds;
  error_std(stats.error_arcsec, "night", stds);
  for (const auto& [name, w] : stats.windows) error_std(w.error_arcsec, name, stds);
  t.family("nightsky_error_std_arcsec", "gauge",
           "Standard deviation of the attitude error about each body axis, arcseconds, over the "
           "night or a rolling window.",
           stds);

  std::vector<Sample> specs;
  std::vector<Sample> verdicts;
  if (stats.verdict) {
    for (std::size_t k = 0; k < 3; ++k) {
      specs.push_back({{{"axis", kAxes[k]}}, number(stats.verdict->spec_1sigma_arcsec[k])});
      if (const auto v = prometheus_verdict_value((*stats.verdict)[k].result))
        verdicts.push_back({{{"axis", kAxes[k]}}, std::to_string(*v)});
    }
  }
  t.family("nightsky_spec_std_arcsec", "gauge",
           "The specification the verdict judges each axis against: its 1-sigma error, "
           "arcseconds.",
           specs);
  t.family("nightsky_verdict", "gauge",
           "Verdict per axis against the specification at 95 % confidence: 1 pass, 0 "
           "inconclusive, -1 fail (absent before there is one).",
           verdicts);
}

/// The link's, the clock's, the device's and the capture's health, and the tracker's identity.
void add_health_families(Textfile& t, const StatsSnapshot& stats, UtcNs now) {
  const StatsClock clock = stats.clock.value_or(StatsClock{});
  if (clock.synchronised) {
    t.family("nightsky_clock_synchronised", "gauge",
             "1 when the kernel said the system clock was synchronised at the latest clock "
             "check, else 0.",
             {{{}, *clock.synchronised ? "1" : "0"}});
  }
  if (stats.daemon && stats.daemon->device_open) {
    t.family("nightsky_device_connected", "gauge",
             "1 while nightskyd has the tracker's serial device open, else 0.",
             {{{}, *stats.daemon->device_open ? "1" : "0"}});
  }
  if (stats.last_utc) {
    if (const auto t_last = parse_utc_iso(*stats.last_utc)) {
      t.family("nightsky_last_sample_age_seconds", "gauge",
               "Seconds from the last accepted sample to when this file was written.",
               {{{}, number(static_cast<double>(now.ns - t_last->ns) / 1e9)}});
      t.family("nightsky_last_sample_timestamp_seconds", "gauge",
               "Unix time of the last accepted sample (time() minus it is the age at scrape "
               "time).",
               {{{}, number(unix_seconds(*t_last))}});
    }
  }
  if (clock.esterror_s) {
    t.family("nightsky_clock_estimated_error_seconds", "gauge",
             "The kernel's estimated error of the system clock at the latest clock check "
             "(adjtimex esterror), seconds.",
             {{{}, number(*clock.esterror_s)}});
  }
  // Counters of the live daemon's block (absent from a replay's document).
  const auto counter = [&](std::string_view name, const std::optional<std::uint64_t>& v,
                           std::string_view help) {
    if (v) t.family(name, "counter", help, {{{}, std::to_string(*v)}});
  };
  const auto daemon = [&](std::uint64_t StatsDaemon::*field) -> std::optional<std::uint64_t> {
    if (!stats.daemon) return std::nullopt;
    return (*stats.daemon).*field;
  };
  const auto daemon_opt = [&](std::optional<std::uint64_t> StatsDaemon::*field) {
    return stats.daemon ? (*stats.daemon).*field : std::nullopt;
  };
  counter("nightsky_link_bad_frames_total", stats.link.bad_frames,
          "Frames on the serial link that could not be decoded (CRC, framing, junk, strays).");
  counter("nightsky_link_reconnects_total", daemon(&StatsDaemon::reconnects),
          "Times nightskyd reopened the tracker's serial device after losing it.");
  counter("nightsky_device_losses_total", daemon(&StatsDaemon::device_losses),
          "Times the tracker's serial device was lost (unplugged, I/O error).");
  counter("nightsky_capture_write_errors_total", daemon_opt(&StatsDaemon::capture_write_errors),
          "Failed writes of the session's capture (the records wait in the writer's backlog).");
  counter("nightsky_capture_dropped_records_total",
          daemon_opt(&StatsDaemon::capture_dropped_records),
          "Capture records the writer could not keep (backlog overflow, disk still full at the "
          "stop).");
  if (stats.tracker) {
    t.family("nightsky_tracker_info", "gauge",
             "Always 1; the tracker's identification (PING reply) as a label.",
             {{{{"ident", stats.tracker->ident}}, "1"}});
  }
}

}  // namespace

std::optional<int> prometheus_verdict_value(std::string_view result) {
  if (result == "pass") return 1;
  if (result == "inconclusive") return 0;
  if (result == "fail") return -1;
  return std::nullopt;
}

std::string format_prometheus_textfile(const nlohmann::json& stats, UtcNs now) {
  return format_prometheus_textfile(stats_from_json(stats), now);
}

std::string format_prometheus_textfile(const StatsSnapshot& stats, UtcNs now) {
  Textfile t;
  add_figure_families(t, stats);
  add_health_families(t, stats, now);
  t.family("nightsky_build_info", "gauge", "Always 1; the version of nightsky as a label.",
           {{{{"version", NIGHTSKY_VERSION}}, "1"}});
  return t.take();
}

}  // namespace nightsky
