// nightsky-probe: the first contact with a tracker (issue 20, docs/protocol.md). Talks to it for a
// few minutes (daemon/probe_link), decides from what it sent which reading of the public sources
// it follows (pipeline/reading_probe), prints the evidence and a TOML fragment for nightsky.toml.
#include <signal.h>
#include <time.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "nightsky/config/config.hpp"
#include "nightsky/core/exit_codes.hpp"
#include "nightsky/core/result.hpp"
#include "nightsky/core/time.hpp"
#include "nightsky/core/units.hpp"
#include "nightsky/daemon/probe_link.hpp"
#include "nightsky/daemon/startup.hpp"
#include "nightsky/pipeline/reading_probe.hpp"
#include "nightsky/protocol/temperature.hpp"

using namespace nightsky;

namespace {

volatile bool g_stop = false;

UtcNs now_utc() {
  timespec ts{};
  ::clock_gettime(CLOCK_REALTIME, &ts);
  return UtcNs{static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec};
}

void on_signal(int) {
  g_stop = true;
}

std::string hex2(unsigned v) {
  char b[8];
  std::snprintf(b, sizeof b, "0x%02X", v);
  return b;
}

std::string fmt(const char* f, double v) {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

std::string convention_text(const TrackerConvention& c) {
  return to_string(c.order) + ", " + to_string(c.direction);
}

/// The q-quantile (nearest rank) of a non-empty sample: q = 0 the minimum, 1 the maximum.
double quantile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  const auto rank = static_cast<std::size_t>(std::ceil(q * static_cast<double>(v.size())));
  return v[std::clamp<std::size_t>(rank, 1, v.size()) - 1];
}

/// The command line.
struct Args {
  std::string device, config_path, capture_path;
  std::vector<std::string> assignments;
  double duration_s = 300.0;
  std::optional<double> poll_s, timeout_s;
};

void add_options(CLI::App& app, Args& a) {
  app.add_option("--device", a.device, "serial device (default: acquisition.device)");
  app.add_option("--config", a.config_path, "TOML configuration: the reading to try first")
      ->check(CLI::ExistingFile);
  app.add_option("--set", a.assignments, "override one configuration key, SECTION.KEY=VALUE");
  app.add_option("--duration", a.duration_s, "seconds of polling after the start-up (default 300)")
      ->check(CLI::PositiveNumber);
  app.add_option("--poll-interval", a.poll_s,
                 "seconds between COMBINATION requests (default: acquisition.poll_interval_s)")
      ->check(CLI::PositiveNumber);
  app.add_option("--reply-timeout", a.timeout_s,
                 "seconds to wait for each reply (default: acquisition.reply_timeout_s)")
      ->check(CLI::PositiveNumber);
  app.add_option("--capture", a.capture_path,
                 "capture of every byte (default nightsky-probe-<UTC time>.cap here)");
  add_version_flag(app, "nightsky-probe");
}

/// The configuration to try first: defaults, --config, --set, --device; or the exit status.
Expected<Config, int> probe_config(const Args& a) {
  Config cfg;
  try {
    if (!a.config_path.empty()) cfg = load_config_file(a.config_path);
    for (const auto& s : a.assignments) apply_assignment(cfg, s);
    if (!a.device.empty()) cfg.acquisition.device = a.device;
    validate_config(cfg);
  } catch (const ConfigError& e) {
    std::cerr << "nightsky-probe: configuration error:\n" << e.what() << "\n";
    return Unexpected{int{kExitConfig}};
  }
  if (cfg.acquisition.device.empty()) {
    std::cerr << "nightsky-probe: no device: give --device or acquisition.device\n";
    return Unexpected{int{kExitUsage}};
  }
  return cfg;
}

ProbeLinkOptions link_options(const Args& a, const Config& cfg) {
  ProbeLinkOptions opt;
  opt.duration_s = a.duration_s;
  opt.poll_interval_s = a.poll_s.value_or(cfg.acquisition.poll_interval_s);
  opt.reply_timeout_s = a.timeout_s.value_or(cfg.acquisition.reply_timeout_s);
  opt.capture_path = a.capture_path;
  opt.image_bases.assign(std::begin(nsp::kImageBaseCandidates),
                         std::end(nsp::kImageBaseCandidates));
  return opt;
}

/// What the start-up exchange gave: INIT, PING and the GO bytes tried.
void print_start_up(std::ostream& o, const ProbeLinkResult& link, const Config& cfg) {
  o << "device     " << link.device_description << "\n";
  o << "INIT       " << (link.init_answered ? "answered" : "no reply") << ", then "
    << cfg.tracker.protocol.init_to_ping_delay_ms << " ms before PING\n";
  o << "PING       "
    << (link.ping_answered ? "\"" + link.ident + "\"" : std::string("no reply (3 tries)")) << "\n";
  o << "GO flags  ";
  for (const auto& g : link.go_attempts) o << " " << hex2(g.flags) << ": " << g.outcome << ";";
  o << "\n";
}

bool anything_answered(const ProbeLinkResult& link) {
  return link.init_answered || link.ping_answered || link.answered > 0 ||
         std::any_of(link.go_attempts.begin(), link.go_attempts.end(),
                     [](const GoAttempt& g) { return g.outcome != "timeout"; });
}

/// Nothing answered at all: what to check (exit 69).
int no_tracker(const std::ostringstream& o, const Config& cfg, const std::string& capture_path) {
  std::cout << o.str();
  std::cout << "\nno tracker answering on " << cfg.acquisition.device
            << ": check the wiring (RS-485 A/B swapped?), the baud rate (acquisition.baud = "
            << cfg.acquisition.baud << "), the tracker's address (protocol.tracker_address = "
            << hex2(cfg.tracker.protocol.tracker_address) << ") and its power. Send "
            << capture_path << " with a report.\n";
  return kExitUnavailable;
}

/// Which readings were decided: a contradiction (no candidate fits) or undecided (several do).
struct Decisions {
  bool contradiction = false;
  bool undecided = false;
};

void print_image_base(std::ostream& o, const ReadingAnalysis& a, Decisions& d) {
  o << "\nresult image base (candidates: configured, 0, -2, +2; needs unit quaternions and "
       "counting sequence numbers)\n";
  for (const auto& e : a.image_base) {
    o << "  " << (e.image_base_offset > 0 ? "+" : "") << e.image_base_offset << ": " << e.decoded
      << "/" << e.requests << " replies decode, " << e.unit << " unit quaternions, "
      << e.counting_pairs << "/" << e.pairs << " sequence steps up  -> "
      << (e.consistent ? "consistent" : "no") << "\n";
  }
  if (a.image_base_decided) {
    o << "  decided: image_base_offset = " << *a.image_base_decided << "\n";
  } else if (std::none_of(a.image_base.begin(), a.image_base.end(),
                          [](const ImageBaseEvidence& e) { return e.consistent; })) {
    o << "  CONTRADICTION: no candidate decodes the replies\n";
    d.contradiction = true;
  } else {
    o << "  undecided: several candidates fit\n";
    d.undecided = true;
  }
}

void print_convention(std::ostream& o, const ReadingAnalysis& a, Decisions& d) {
  o << "\nquaternion order and direction (a fixed sensor's boresight must move at the Earth's "
       "rate, "
    << fmt("%.6e", kEraRateRadPerS) << " rad/s)\n";
  for (const auto& e : a.convention) {
    o << "  " << convention_text(e.convention) << ": ";
    if (e.relative_error) {
      o << "rate " << fmt("%.6e", *e.rate_rad_s) << " rad/s, "
        << "relative error " << fmt("%+.3e", *e.relative_error) << " (allowed "
        << fmt("%.2e", e.band) << ", sigma "
        << fmt("%.1e", e.sigma_rad_s.value_or(0.0) / kEraRateRadPerS) << "), " << e.accepted << "/"
        << e.valid << " samples within the outlier gate";
    } else {
      o << "no rate";
    }
    o << "  -> " << (e.consistent ? "consistent" : "no");
    if (!e.note.empty()) o << " (" << e.note << ")";
    o << "\n";
  }
  if (a.convention_decided) {
    o << "  decided: " << convention_text(*a.convention_decided) << "\n";
  } else if (a.convention_undecidable) {
    o << "  undecided: too little data for the Earth-rate check (poll longer: --duration)\n";
    d.undecided = true;
  } else if (std::none_of(a.convention.begin(), a.convention.end(),
                          [](const ConventionEvidence& e) { return e.consistent; })) {
    o << "  CONTRADICTION: no convention follows the Earth's rotation (is the sensor fixed? the "
         "clock steady?)\n";
    d.contradiction = true;
  } else {
    o << "  undecided: several conventions fit (poll longer: --duration)\n";
    d.undecided = true;
  }
}

void print_go_flags(std::ostream& o, const ProbeLinkResult& link, Decisions& d) {
  o << "\nGO flags\n";
  if (link.go_acked) {
    o << "  decided: go_flags = " << hex2(*link.go_acked) << " (ACKed)\n";
  } else if (!link.go_attempts.empty() && link.go_attempts.back().outcome == "nack") {
    o << "  CONTRADICTION: every GO byte tried was NACKed\n";
    d.contradiction = true;
  } else {
    o << "  undecided: COMBINATION was not answered\n";
    d.undecided = true;
  }
}

/// The link's counters and latencies; returns the poll interval to suggest.
double print_link_health(std::ostream& o, const ProbeLinkResult& link, const ReadingAnalysis& a,
                         const Config& cfg) {
  o << "\nlink health (under the decided reading)\n";
  o << "  requests " << a.link.requests << ", CRC errors " << a.link.crc_errors << ", NACKs "
    << a.link.nacks << ", timeouts " << a.link.timeouts << ", bad frames " << a.link.bad_frames
    << "\n";
  double suggested = cfg.acquisition.poll_interval_s;
  if (!link.latencies_s.empty()) {
    const double p99 = quantile(link.latencies_s, 0.99);
    o << "  reply latency (request written -> reply complete) min "
      << fmt("%.1f", 1e3 * quantile(link.latencies_s, 0.0)) << " ms, median "
      << fmt("%.1f", 1e3 * quantile(link.latencies_s, 0.5)) << " ms, p99 " << fmt("%.1f", 1e3 * p99)
      << " ms over " << link.latencies_s.size() << " replies\n";
    // Twice the p99 latency, on a 10 ms step, at least 20 ms: one request in flight (half
    // duplex) with room for the slow replies.
    suggested = std::max(0.02, std::ceil(2.0 * p99 / 0.01) * 0.01);
    o << "  suggested poll rate " << fmt("%.3g", 1.0 / suggested)
      << " Hz (poll_interval_s = " << fmt("%.2f", suggested)
      << ", reply_timeout_s = " << fmt("%.3f", 0.9 * suggested) << ")\n";
  }
  if (a.std_arcsec[0] && a.std_arcsec[1] && a.std_arcsec[2]) {
    o << "  error std under the decided reading (arcsec, " << link.answered
      << " replies; a first look, not the night's figures): x " << fmt("%.3f", *a.std_arcsec[0])
      << ", y " << fmt("%.3f", *a.std_arcsec[1]) << ", z " << fmt("%.3f", *a.std_arcsec[2]) << "\n";
  }
  return suggested;
}

void print_temperatures(std::ostream& o, const ReadingAnalysis& a) {
  o << "\ntemperatures: NOT decidable from the sky (docs/protocol.md \"Temperatures\")\n";
  const nsp::TempConversion cosmos{nsp::TempFormula::cosmos, 1.0, 0.0};
  const nsp::TempConversion tenth{nsp::TempFormula::linear, nsp::kDetectorTempDegCPerCount, 0.0};
  if (!a.detector_raw) {
    o << "  the tracker sent no hardware telemetry\n";
    return;
  }
  const auto d = [&](const nsp::TempConversion& c, double raw) {
    return fmt("%.1f", nsp::detector_temp_degC(c, static_cast<std::int16_t>(raw)));
  };
  const auto p = [&](const nsp::TempConversion& c, double raw) {
    return fmt("%.1f", nsp::processor_temp_degC(c, static_cast<std::uint16_t>(raw)));
  };
  o << "  detector raw " << a.detector_raw->min << " .. " << a.detector_raw->max
    << ": 0.1 deg C/count -> " << d(tenth, a.detector_raw->min) << " .. "
    << d(tenth, a.detector_raw->max) << " deg C; COSMOS -> " << d(cosmos, a.detector_raw->min)
    << " .. " << d(cosmos, a.detector_raw->max) << " deg C\n";
  o << "  processor raw " << a.processor_raw->min << " .. " << a.processor_raw->max
    << ": COSMOS -> " << p(cosmos, a.processor_raw->min) << " .. "
    << p(cosmos, a.processor_raw->max) << " deg C\n";
  o << "  compare with a thermometer on the tracker's case, then set tracker.detector_temp_* "
       "and tracker.processor_temp_* yourself\n";
}

/// The TOML fragment for nightsky.toml: what was decided, the rest marked NOT DECIDED.
void print_fragment(std::ostream& o, const ProbeLinkResult& link, const ReadingAnalysis& a,
                    const Config& cfg, double suggested) {
  const TrackerConvention conv = a.convention_decided.value_or(cfg.tracker.convention);
  o << "\n# ---- nightsky-probe " << format_utc_iso(now_utc()) << ": put this in "
    << "/etc/nightsky/nightsky.toml ----\n";
  o << "# tracker: " << (link.ident.empty() ? "(no PING reply)" : link.ident) << "\n";
  o << "[tracker]\n";
  o << (a.convention_decided ? "" : "# NOT DECIDED: ") << "quaternion_order = \""
    << to_string(conv.order) << "\"\n";
  o << (a.convention_decided ? "" : "# NOT DECIDED: ") << "quaternion_direction = \""
    << to_string(conv.direction) << "\"\n";
  o << "# temperatures: not decidable from the sky; the configured reading is kept\n";
  o << "detector_temp_formula = \"" << nsp::to_string(cfg.tracker.detector_temp.formula) << "\"\n";
  o << "[protocol]\n";
  o << (link.go_acked ? "" : "# NOT DECIDED: ")
    << "go_flags = " << hex2(link.go_acked.value_or(cfg.tracker.protocol.go_flags)) << "\n";
  o << (a.image_base_decided ? "" : "# NOT DECIDED: ") << "image_base_offset = "
    << a.image_base_decided.value_or(cfg.tracker.protocol.image_base_offset) << "\n";
  o << "[acquisition]\n";
  o << "poll_interval_s = " << fmt("%.2f", suggested) << "\n";
  o << "reply_timeout_s = "
    << fmt("%.3f", std::min(0.9 * suggested, cfg.acquisition.reply_timeout_s)) << "\n";
  o << "align_to_utc = true\n";  // a new configuration polls on the UTC grid (several daemons pair)
  o << "# ---- end ----\n";
}

/// Everything the tracker sent, read under every candidate: the evidence, the fragment and the
/// exit status (65 a contradiction, 75 something undecided).
int report_readings(std::ostringstream& o, const ProbeLinkResult& link, const Config& cfg,
                    const std::string& capture_path) {
  const std::vector<int> bases(std::begin(nsp::kImageBaseCandidates),
                               std::end(nsp::kImageBaseCandidates));
  const ReadingAnalysis a = analyse_readings(link.records, cfg, bases);
  Decisions d;
  print_image_base(o, a, d);
  print_convention(o, a, d);
  print_go_flags(o, link, d);
  const double suggested = print_link_health(o, link, a, cfg);
  print_temperatures(o, a);
  print_fragment(o, link, a, cfg, suggested);
  std::cout << o.str();
  if (d.contradiction) {
    std::cout << "nightsky-probe: the data contradict every candidate reading: send "
              << capture_path << " with a report\n";
    return kExitDataErr;
  }
  if (d.undecided) {
    std::cout << "nightsky-probe: not everything was decided: run again with a longer --duration\n";
    return kExitTempFail;
  }
  std::cout << "nightsky-probe: every decidable reading decided (exit 0)\n";
  return kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "nightsky-probe: talks to a star tracker for a few minutes and decides, from what it sends "
      "and from the sky, how nightsky must read it; prints the evidence and a TOML fragment"};
  Args args;
  add_options(app, args);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return command_line_exit(app, e, "nightsky-probe");
  }
  const auto loaded = probe_config(args);
  if (!loaded) return loaded.error();
  const Config& cfg = loaded.value();
  if (args.capture_path.empty()) {
    std::string t = format_utc_iso(now_utc());
    std::replace(t.begin(), t.end(), ':', '-');
    args.capture_path = "nightsky-probe-" + t + ".cap";
  }
  const ProbeLinkOptions opt = link_options(args, cfg);
  ::signal(SIGINT, on_signal);
  ::signal(SIGTERM, on_signal);

  std::cout << "nightsky-probe: " << cfg.acquisition.device << ", polling for " << args.duration_s
            << " s every " << opt.poll_interval_s << " s; every byte goes to " << args.capture_path
            << std::endl;
  const ProbeLinkResult link = run_probe_link(cfg, opt, &g_stop);
  if (link.open_error) {
    std::cerr << "nightsky-probe: " << link.open_error->message << "\n";
    return device_open_exit(link.open_error->errno_value);
  }
  if (link.capture_error) {
    std::cerr << "nightsky-probe: capture: " << link.capture_error->message << "\n";
    return kExitCantCreate;
  }
  std::ostringstream o;
  print_start_up(o, link, cfg);
  if (!anything_answered(link)) return no_tracker(o, cfg, args.capture_path);
  return report_readings(o, link, cfg, args.capture_path);
}
