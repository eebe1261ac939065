// nightsky-report CAPTURE... -o report.html: the morning report (docs/report.md), one
// self-contained HTML page with the night's figures against the specification.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cerrno>
#include <filesystem>
#include <iostream>
#include <span>

#include "nightsky/campaign/campaign_inputs.hpp"
#include "nightsky/campaign/campaign_json.hpp"
#include "nightsky/campaign/campaign_replay.hpp"
#include "nightsky/campaign/capture_inputs_option.hpp"
#include "nightsky/capture/stream_inputs.hpp"
#include "nightsky/config/config.hpp"
#include "nightsky/config/replay_config.hpp"
#include "nightsky/core/exit_codes.hpp"
#include "nightsky/core/safe_output.hpp"
#include "nightsky/joint/joint_campaign.hpp"
#include "nightsky/report/campaign_html.hpp"
#include "nightsky/report/joint_campaign_html.hpp"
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

/// `--campaign --joint`: the nights grouped, each replayed once (its series collected for its
/// own page with --night-pages), then the campaign page from the nightsky-joint-campaign/1
/// document. Exit status as nightsky-replay --campaign --joint's, or 73 (a page not written).
int joint_campaign_page(const std::vector<std::string>& dirs, const JointOptions& options,
                        const std::string& out_path, bool night_pages, const std::string& title) {
  JointCampaign c = group_joint_campaign(dirs);
  JointCampaignPageOptions page;
  if (!title.empty()) page.title = title;
  page.night_pages.resize(c.nights.size());
  const std::filesystem::path out(out_path);
  for (std::size_t i = 0; i < c.nights.size(); ++i) {
    JointCampaignNight& night = c.nights[i];
    JointOptions o = options;
    JointSeriesCollector series(night.members.size());
    if (night_pages)
      o.on_epoch = [&](std::span<const Mat3> M, std::span<const UtcNs> t) {
        series.on_epoch(M, t);
      };
    replay_joint_night(c, night, o);
    if (!night_pages || !night.run || !night.run->figures) continue;
    auto data = series.finish(*night.run);
    if (!data) continue;
    JointReportOptions jp;
    jp.title = page.title + ": night " + std::to_string(i + 1);
    const std::string name = out.stem().string() + ".night-" + std::to_string(i + 1) + ".html";
    if (const int rc = write_page((out.parent_path() / name).string(),
                                  render_joint_report_html(data.value(), jp));
        rc != kExitOk)
      return rc;
    page.night_pages[i] = name;
  }
  for (const auto& e : c.errors) std::cerr << "nightsky-report: " << e << "\n";
  for (std::size_t i = 0; i < c.nights.size(); ++i) {
    if (!c.nights[i].error.empty())
      std::cerr << "nightsky-report: joint night " << i + 1 << ": " << c.nights[i].error << "\n";
    if (c.nights[i].run)
      for (const auto& t : c.nights[i].run->trackers)
        for (const auto& n : t.session_notes)
          std::cerr << "nightsky-report: joint night " << i + 1 << ": " << n << "\n";
  }
  const std::string html = render_joint_campaign_html(make_joint_campaign_json(c), page);
  if (const int rc = write_page(out_path, html); rc != kExitOk) return rc;
  note_stream(out_path) << "nightsky-report: wrote " << output_name(out_path) << " (" << html.size()
                        << " bytes, " << c.nights.size() << " joint nights, " << c.unpaired.size()
                        << " without a joint night)\n";
  return c.exit_code;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"nightsky-report: the night's relative-accuracy figures as one HTML page"};
  std::vector<std::string> captures;
  std::string out_path, config_path, aberration;
  ReportOptions options;
  bool campaign = false, joint = false, night_pages = false;
  std::optional<double> max_skew_s;
  unsigned jobs = 0;
  add_capture_inputs(app, captures, argc, argv);
  app.add_flag("--campaign", campaign,
               "one page over the nights of a campaign (captures and session directories, "
               "grouped by session)");
  app.add_flag("--joint", joint,
               "one page over several trackers of one mount (captures or session directories of "
               "the same night, one per tracker): own noise, common part, inter-boresight angles");
  app.add_flag("--night-pages", night_pages,
               "--campaign --joint: also write each joint night's page beside the output "
               "(NAME.night-N.html), linked from the campaign page");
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
  if (night_pages && !(joint && campaign)) {
    std::cerr << "nightsky-report: --night-pages goes with --campaign --joint\n";
    return kExitUsage;
  }
  // --config and the flags, the same for every night: checked once, before any night is read.
  const auto config_is_valid = [&] {
    try {
      (void)resolve_replay_config(std::nullopt, config_path, apply_flags);
      return true;
    } catch (const ConfigError& e) {
      std::cerr << "nightsky-report: configuration error:\n" << e.what() << "\n";
      return false;
    }
  };
  if (joint && campaign) {
    if (captures.size() < 2 || std::find(captures.begin(), captures.end(), "-") != captures.end()) {
      std::cerr << "nightsky-report: --campaign --joint takes two or more state directories, one "
                   "per tracker (not -)\n";
      return kExitUsage;
    }
    if (night_pages && out_path == "-") {
      std::cerr << "nightsky-report: --night-pages writes beside the output: not with -o -\n";
      return kExitUsage;
    }
    if (!config_is_valid()) return kExitConfig;
    return joint_campaign_page(captures, {config_path, apply_flags, max_skew_s, {}}, out_path,
                               night_pages, app.count("--title") ? options.title : "");
  }
  if (joint) {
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
    if (!config_is_valid()) return kExitConfig;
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
