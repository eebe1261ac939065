// nightsky-replay CAPTURE...: the daemon's decoder and estimator over recorded serial streams.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <functional>
#include <iostream>

#include "nightsky/campaign/campaign_inputs.hpp"
#include "nightsky/campaign/campaign_json.hpp"
#include "nightsky/campaign/campaign_replay.hpp"
#include "nightsky/campaign/capture_inputs_option.hpp"
#include "nightsky/capture/stream_inputs.hpp"
#include "nightsky/config/config.hpp"
#include "nightsky/config/replay_config.hpp"
#include "nightsky/control/stats_text.hpp"
#include "nightsky/core/exit_codes.hpp"
#include "nightsky/core/json_text.hpp"
#include "nightsky/core/safe_output.hpp"
#include "nightsky/joint/joint_campaign.hpp"
#include "nightsky/joint/joint_json.hpp"
#include "nightsky/joint/joint_replay.hpp"
#include "nightsky/pipeline/pipeline.hpp"
#include "nightsky/pipeline/replay.hpp"
#include "nightsky/pipeline/samples_csv.hpp"
#include "nightsky/pipeline/stats_json.hpp"

using namespace nightsky;

namespace {

using ApplyFlags = std::function<void(Config&)>;

/// The command line.
struct Args {
  std::vector<std::string> captures;
  std::string config_path, aberration, order, direction, frame, csv_path;
  std::optional<double> gate;
  std::vector<std::string> assignments;
  bool json = false, no_progress = false, campaign = false, joint = false;
  std::optional<double> max_skew_s;
  unsigned jobs = 0;

  bool reads_stdin() const {
    return std::find(captures.begin(), captures.end(), "-") != captures.end();
  }
};

void add_options(CLI::App& app, Args& a, int argc, char** argv) {
  add_capture_inputs(app, a.captures, argc, argv);
  app.add_option("--config", a.config_path,
                 "TOML configuration replacing the one recorded in the capture (nightsky.toml)")
      ->check(CLI::ExistingFile);
  app.add_option("--aberration", a.aberration, "annual|none (default annual)");
  app.add_option("--quaternion-order", a.order, "scalar-first|scalar-last");
  app.add_option("--quaternion-direction", a.direction, "inertial-to-body|body-to-inertial");
  app.add_option("--inertial-frame", a.frame, "gcrs|j2000");
  app.add_option("--outlier-gate-arcsec", a.gate, "outlier gate (default 300)");
  app.add_option("--set", a.assignments,
                 "override one configuration key, SECTION.KEY=VALUE (repeatable; e.g. "
                 "tracker.quaternion_order=scalar-last): the night re-decoded under another "
                 "reading");
  app.add_option("--samples-csv", a.csv_path,
                 "write every sample with its errors to this CSV (- for standard output: the "
                 "summary then goes to standard error)");
  app.add_flag("--json", a.json,
               "print the stats document (nightsky-stats/1) instead of a summary");
  app.add_flag("--no-progress", a.no_progress, "never draw a progress bar");
  app.add_flag("--campaign", a.campaign,
               "the inputs are the nights of a campaign: group them by session, replay them in "
               "parallel, print the campaign (nightsky-campaign/1 with --json)");
  app.add_option("--jobs", a.jobs, "campaign: worker threads (default: every core)");
  app.add_flag("--joint", a.joint,
               "the inputs are several trackers on one mount, one capture or session each: pair "
               "their samples and print each tracker's own noise, the common part and the pair "
               "figures (nightsky-joint/1 with --json; docs/method.md section 11)");
  app.add_option("--max-skew-s", a.max_skew_s,
                 "joint: largest difference of time tags within a pair (default: half the "
                 "longest poll period)")
      ->check(CLI::NonNegativeNumber);
  add_version_flag(app, "nightsky-replay");
}

/// One reading flag: stored when it parses, else its problem.
template <class T, class Parse>
void apply_choice(const std::string& value, Parse parse, T& into, std::string problem,
                  std::vector<std::string>& problems) {
  if (value.empty()) return;
  if (auto v = parse(value))
    into = *v;
  else
    problems.push_back(std::move(problem));
}

/// The flags over a configuration. No state shared between calls: a campaign applies them in
/// several threads at once.
ApplyFlags flags_applier(const Args& a) {
  return [&a](Config& cfg) {
    std::vector<std::string> problems;
    apply_choice(a.aberration, parse_aberration_mode, cfg.estimator.aberration,
                 "--aberration: expected annual or none, got '" + a.aberration + "'", problems);
    apply_choice(a.order, parse_quat_order, cfg.tracker.convention.order,
                 "--quaternion-order: expected scalar-first or scalar-last", problems);
    apply_choice(a.direction, parse_quat_direction, cfg.tracker.convention.direction,
                 "--quaternion-direction: expected inertial-to-body or body-to-inertial", problems);
    apply_choice(a.frame, parse_inertial_frame, cfg.tracker.convention.frame,
                 "--inertial-frame: expected gcrs or j2000", problems);
    if (a.gate) cfg.estimator.outlier_gate_arcsec = *a.gate;
    for (const auto& s : a.assignments) {
      try {
        apply_assignment(cfg, s);
      } catch (const ConfigError& e) {
        problems.insert(problems.end(), e.problems().begin(), e.problems().end());
      }
    }
    if (!problems.empty()) throw ConfigError(problems);
  };
}

int config_error(const ConfigError& e) {
  std::cerr << "nightsky-replay: configuration error:\n" << e.what() << "\n";
  return kExitConfig;
}

int start_error(const ReplayStartError& e) {
  std::cerr << "nightsky-replay: " << e.message << "\n";
  return e.exit_code;
}

/// --campaign --joint: one state directory (or session directory, or capture) per tracker; the
/// nights that overlap are replayed together (joint/joint_campaign.hpp).
int joint_campaign_mode(const Args& a, const ApplyFlags& apply_flags) {
  if (!a.csv_path.empty() || a.reads_stdin() || a.captures.size() < 2) {
    std::cerr << "nightsky-replay: --campaign --joint takes two or more state directories, "
                 "one per tracker (not - or --samples-csv)\n";
    return kExitUsage;
  }
  try {
    (void)resolve_replay_config(std::nullopt, a.config_path, apply_flags);
    const JointCampaign c =
        run_joint_campaign(a.captures, JointOptions{a.config_path, apply_flags, a.max_skew_s, {}});
    for (const auto& e : c.errors) std::cerr << "nightsky-replay: " << e << "\n";
    for (std::size_t i = 0; i < c.nights.size(); ++i)
      if (c.nights[i].run)
        for (const auto& t : c.nights[i].run->trackers)
          for (const auto& n : t.session_notes)
            std::cerr << "nightsky-replay: joint night " << i + 1 << ": " << n << "\n";
    if (a.json)
      std::cout << json_text(make_joint_campaign_json(c), 2) << "\n";
    else
      std::cout << format_joint_campaign_text(c);
    return c.exit_code;
  } catch (const ConfigError& e) {
    return config_error(e);
  }
}

/// --joint: several trackers of one night, their samples paired.
int joint_mode(const Args& a, const ApplyFlags& apply_flags) {
  if (!a.csv_path.empty() || a.reads_stdin() || a.captures.size() < 2) {
    std::cerr << "nightsky-replay: --joint takes two or more capture files or session "
                 "directories, one per tracker (not - or --samples-csv)\n";
    return kExitUsage;
  }
  try {
    const auto run =
        run_joint(a.captures, JointOptions{a.config_path, apply_flags, a.max_skew_s, {}});
    if (!run) {
      std::cerr << "nightsky-replay: " << run.error() << "\n";
      return kExitDataErr;
    }
    for (const auto& t : run.value().trackers) {
      for (const auto& n : t.notes) std::cerr << "nightsky-replay: " << t.name << ": " << n << "\n";
      for (const auto& w : t.warnings)
        std::cerr << "nightsky-replay: " << t.name << ": warning: " << w << "\n";
    }
    if (a.json)
      std::cout << json_text(make_joint_json(run.value()), 2) << "\n";
    else
      std::cout << format_joint_text(run.value());
    return run.value().figures ? kExitOk : kExitDataErr;
  } catch (const ConfigError& e) {
    return config_error(e);
  }
}

/// --campaign: the nights grouped by session and replayed in parallel.
int campaign_mode(const Args& a, const ApplyFlags& apply_flags) {
  if (!a.csv_path.empty() || a.reads_stdin()) {
    std::cerr << "nightsky-replay: --campaign reads files and session directories (not - or "
                 "--samples-csv)\n";
    return kExitUsage;
  }
  if (const auto bad = check_campaign_config(a.config_path, apply_flags)) return start_error(*bad);
  CampaignOptions co{a.config_path, apply_flags, a.jobs};
  const auto nights = replay_campaign(group_campaign_inputs(a.captures), co);
  const auto doc = make_campaign_json(nights);
  for (const auto& n : nights)
    if (!n.ok) std::cerr << "nightsky-replay: night " << n.input.session << ": " << n.error << "\n";
  if (a.json)
    std::cout << json_text(doc, 2) << "\n";
  else
    std::cout << format_campaign_text(doc);
  return campaign_exit_status(nights);
}

/// The progress bar on a terminal, for inputs of 20 MiB and more.
std::function<void(const ReplayProgress&)> progress_bar(bool enabled) {
  return [enabled](const ReplayProgress& p) {
    if (!enabled || p.bytes_total < (20u << 20)) return;
    const double f = static_cast<double>(p.bytes_done) / static_cast<double>(p.bytes_total);
    const int w = 40, filled = static_cast<int>(f * w);
    std::fprintf(stderr, "\r[%.*s%*s] %3.0f%%", filled,
                 "========================================", w - filled, "", 100.0 * f);
    if (p.bytes_done >= p.bytes_total) std::fputc('\n', stderr);
  };
}

/// The summary (or document) of one night, and its exit status: 1 when the Earth-rate check
/// failed.
int print_night(const Args& a, const nlohmann::json& stats) {
  // Standard output carries the CSV with --samples-csv -: the summary goes to standard error.
  std::ostream& summary = a.csv_path == "-" ? std::cerr : std::cout;
  if (a.json) {
    summary << json_text(stats, 2) << "\n";
  } else {
    summary << format_stats_text(stats);
  }
  if (stats["earth_rate"]["check"] == "fail") {
    std::cerr << "nightsky-replay: EARTH-RATE CHECK FAILED: "
              << stats["earth_rate"]["reason"].get<std::string>() << "\n";
    return kExitFailed;
  }
  return kExitOk;
}

/// One night: the captures replayed in order through one pipeline.
int night_mode(const Args& a, const ApplyFlags& apply_flags) {
  auto started = start_night_replay(a.captures, a.config_path, apply_flags);
  if (!started) return start_error(started.error());
  const ReplayConfig& rc = started.value();
  const Config& cfg = rc.config;
  for (const auto& n : rc.notes) std::cerr << "nightsky-replay: " << n << "\n";
  // Before the replay: a FIFO, device or directory is refused now, not after a night's replay.
  if (!a.csv_path.empty()) {
    if (auto t = resolve_output(a.csv_path); !t) {
      std::cerr << "nightsky-replay: --samples-csv: " << t.error().message << "\n";
      return kExitCantCreate;
    }
  }

  Pipeline pipeline(cfg, Pipeline::Source::replay);
  pipeline.set_config_provenance(rc.provenance);
  // One night: a compressed capture is decompressed on a second core, ahead of the parser.
  CaptureReaderOptions reader;
  reader.decompress_thread = true;
  auto rep = replay_captures(a.captures, pipeline,
                             progress_bar(isatty(STDERR_FILENO) && !a.no_progress), reader);
  if (!rep) {
    std::cerr << "nightsky-replay: " << rep.error().to_string() << "\n";
    // A system error reading a capture, or a malformed one (errno 0).
    const int err = rep.error().errno_value;
    return err == 0 ? kExitDataErr : err == ENOENT ? kExitNoInput : kExitIoErr;
  }
  pipeline.finish();
  for (const auto& w : rep.value().warnings) std::cerr << "nightsky-replay: warning: " << w << "\n";
  if (rep.value().skipped_records)
    std::cerr << "nightsky-replay: note: " << rep.value().skipped_records
              << " records of unknown type skipped\n";

  const auto stats = pipeline.stats_json();
  if (!a.csv_path.empty()) {
    const EstimatorSummary s = pipeline.summary();
    auto rows = write_samples_csv(a.captures, cfg, s.figures.C_body_itrs_opt, a.csv_path);
    if (!rows) {
      std::cerr << "nightsky-replay: --samples-csv: " << rows.error() << "\n";
      return kExitCantCreate;
    }
  }
  return print_night(a, stats);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"nightsky-replay: star-tracker relative accuracy from captured serial streams"};
  Args args;
  add_options(app, args, argc, argv);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return nightsky::command_line_exit(app, e, "nightsky-replay");
  }
  // The samples CSV is a second pass over the captures, and a stream can be read only once.
  if (!args.csv_path.empty() && args.reads_stdin()) {
    std::cerr << "nightsky-replay: --samples-csv reads the captures twice: not with - (stdin)\n";
    return nightsky::kExitUsage;
  }
  const ApplyFlags apply_flags = flags_applier(args);
  if (args.joint && args.campaign) return joint_campaign_mode(args, apply_flags);
  if (args.joint) return joint_mode(args, apply_flags);
  if (args.campaign) return campaign_mode(args, apply_flags);
  return night_mode(args, apply_flags);
}
