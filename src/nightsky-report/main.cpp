// nightsky-report CAPTURE... -o report.html: the morning report (docs/report.md), one
// self-contained HTML page with the night's figures against the specification.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cerrno>
#include <iostream>

#include "nightsky/campaign/campaign_inputs.hpp"
#include "nightsky/campaign/campaign_json.hpp"
#include "nightsky/campaign/campaign_replay.hpp"
#include "nightsky/campaign/capture_inputs_option.hpp"
#include "nightsky/capture/stream_inputs.hpp"
#include "nightsky/config/config.hpp"
#include "nightsky/config/replay_config.hpp"
#include "nightsky/core/exit_codes.hpp"
#include "nightsky/core/safe_output.hpp"
#include "nightsky/report/campaign_html.hpp"
#include "nightsky/report/joint_report.hpp"
#include "nightsky/report/report.hpp"

using namespace nightsky;

namespace {

/// Written next to the target and renamed, so that a reader never sees half a page
/// (core/safe_output.hpp: symlinks followed, only regular files replaced; - is standard output).
int write_page(const std::string& out_path, const std::string& html) {
  if (auto w = write_output(out_path, html); !w) {
    std::cerr << "nightsky-report: " << w.error().message << "\n";
    return kExitCantCreate;
  }
  return kExitOk;
}

/// With -o -, standard output carries the page: notes go to standard error.
std::ostream& note_stream(const std::string& out_path) {
  return out_path == "-" ? std::cerr : std::cout;
}

const char* output_name(const std::string& out_path) {
  return out_path == "-" ? "standard output" : out_path.c_str();
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"nightsky-report: the night's relative-accuracy figures as one HTML page"};
  std::vector<std::string> captures;
  std::string out_path, config_path, aberration;
  ReportOptions options;
  bool campaign = false, joint = false;
  std::optional<double> max_skew_s;
  unsigned jobs = 0;
  add_capture_inputs(app, captures, argc, argv);
  app.add_flag("--campaign", campaign,
               "one page over the nights of a campaign (captures and session directories, "
               "grouped by session)");
  app.add_flag("--joint", joint,
               "one page over several trackers of one mount (captures or session directories of "
               "the same night, one per tracker): own noise, common part, inter-boresight angles");
  app.add_option("--max-skew-s", max_skew_s,
                 "--joint: largest difference of time tags within a paired epoch (default: half "
                 "the longest poll period)")
      ->check(CLI::PositiveNumber);
  app.add_option("--jobs", jobs, "campaign: worker threads (default: every core)");
  app.add_option("-o,--output", out_path,
                 "HTML file to write (replaced atomically; - for standard output)")
      ->required();
  app.add_option("--config", config_path,
                 "TOML configuration replacing the one recorded in the capture (nightsky.toml)")
      ->check(CLI::ExistingFile);
  app.add_option("--aberration", aberration, "annual|none (default annual)");
  app.add_option("--title", options.title, "page title")->capture_default_str();
  add_version_flag(app, "nightsky-report");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return nightsky::command_line_exit(app, e, "nightsky-report");
  }
  // Before any replay (minutes for a long night): a FIFO, device or directory is refused now.
  if (auto t = resolve_output(out_path); !t) {
    std::cerr << "nightsky-report: " << t.error().message << "\n";
    return kExitCantCreate;
  }

  const auto apply_flags = [&](Config& cfg) {
    if (aberration.empty()) return;
    const auto m = parse_aberration_mode(aberration);
    if (!m) throw ConfigError({"--aberration: expected annual or none, got '" + aberration + "'"});
    cfg.estimator.aberration = *m;
  };
  if (joint) {
    if (campaign) {
      std::cerr << "nightsky-report: --joint and --campaign are not combined (one night's page)\n";
      return kExitUsage;
    }
    if (captures.size() < 2) {
      std::cerr << "nightsky-report: --joint needs at least two captures (one per tracker)\n";
      return kExitUsage;
    }
    if (std::find(captures.begin(), captures.end(), "-") != captures.end()) {
      std::cerr << "nightsky-report: --joint reads files and session directories, not -\n";
      return kExitUsage;
    }
    Expected<JointReportData, std::string> data = Unexpected{std::string()};
    try {
      data = collect_joint_report_data(captures, {config_path, apply_flags, max_skew_s, {}});
    } catch (const ConfigError& e) {
      std::cerr << "nightsky-report: configuration error:\n" << e.what() << "\n";
      return kExitConfig;
    }
    if (!data) {
      std::cerr << "nightsky-report: " << data.error() << "\n";
      return kExitDataErr;
    }
    for (const auto& t : data.value().run.trackers) {
      for (const auto& n : t.notes) std::cerr << "nightsky-report: " << t.name << ": " << n << "\n";
      for (const auto& w : t.warnings)
        std::cerr << "nightsky-report: " << t.name << ": " << w << "\n";
    }
    JointReportOptions page;
    if (app.count("--title")) page.title = options.title;
    const std::string html = render_joint_report_html(data.value(), page);
    if (const int rc = write_page(out_path, html); rc != kExitOk) return rc;
    note_stream(out_path) << "nightsky-report: wrote " << output_name(out_path) << " ("
                          << html.size() << " bytes, " << data.value().run.trackers.size()
                          << " trackers, " << data.value().t_s.size() << " paired epochs)\n";
    return kExitOk;
  }
  if (campaign) {
    if (std::find(captures.begin(), captures.end(), "-") != captures.end()) {
      std::cerr << "nightsky-report: --campaign reads files and session directories, not -\n";
      return kExitUsage;
    }
    try {
      (void)resolve_replay_config(std::nullopt, config_path, apply_flags);
    } catch (const ConfigError& e) {
      std::cerr << "nightsky-report: configuration error:\n" << e.what() << "\n";
      return kExitConfig;
    }
    const auto nights =
        replay_campaign(group_campaign_inputs(captures), {config_path, apply_flags, jobs});
    for (const auto& n : nights)
      if (!n.ok)
        std::cerr << "nightsky-report: night " << n.input.session << ": " << n.error << "\n";
    CampaignPageOptions page;
    if (app.count("--title")) page.title = options.title;
    const std::string html = render_campaign_html(make_campaign_json(nights), page);
    if (const int rc = write_page(out_path, html); rc != kExitOk) return rc;
    note_stream(out_path) << "nightsky-report: wrote " << output_name(out_path) << " ("
                          << html.size() << " bytes, " << nights.size() << " nights)\n";
    return campaign_exit_status(nights);
  }

  // A stream (-, a FIFO, <(...)) is read once, into a temporary file that every later read
  // starts from (stream_inputs.hpp).
  if (auto spooled = spool_stream_inputs(captures); !spooled) {
    std::cerr << "nightsky-report: " << spooled.error().to_string() << "\n";
    return spooled.error().errno_value == ENOENT ? kExitNoInput : kExitIoErr;
  }
  ReplayConfig rc;
  try {
    // A capture that cannot be read is reported by the replay itself (after the configuration,
    // so that a bad configuration is named first).
    const auto found = find_recorded_config(captures);
    const std::optional<ConfigEvent> recorded = found ? found.value() : std::nullopt;
    rc = resolve_replay_config(recorded, config_path, apply_flags);
  } catch (const ConfigError& e) {
    std::cerr << "nightsky-report: configuration error:\n" << e.what() << "\n";
    return kExitConfig;
  }
  for (const auto& n : rc.notes) std::cerr << "nightsky-report: " << n << "\n";
  const Config& cfg = rc.config;

  auto data = collect_report_data(captures, cfg, rc.provenance);
  if (!data) {
    std::cerr << "nightsky-report: " << data.error() << "\n";
    return kExitDataErr;
  }
  const std::string html = render_report_html(data.value(), options);
  if (const int rc_write = write_page(out_path, html); rc_write != kExitOk) return rc_write;
  note_stream(out_path) << "nightsky-report: wrote " << output_name(out_path) << " (" << html.size()
                        << " bytes, " << data.value().t_s.size() << " samples plotted)\n";
  return 0;
}
