// nightsky-report CAPTURE... -o report.html: the morning report (docs/report.md), one
// self-contained HTML page with the night's figures against the specification.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cerrno>
#include <filesystem>
#include <functional>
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

using ApplyFlags = std::function<void(Config&)>;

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

/// The command line.
struct Args {
  std::vector<std::string> captures;
  std::string out_path, config_path, aberration;
  ReportOptions options;
  bool title_given = false;
  bool campaign = false, joint = false, night_pages = false;
  std::optional<double> max_skew_s;
  unsigned jobs = 0;

  bool reads_stdin() const {
    return std::find(captures.begin(), captures.end(), "-") != captures.end();
  }
};

void add_options(CLI::App& app, Args& a, int argc, char** argv) {
  add_capture_inputs(app, a.captures, argc, argv);
  app.add_flag("--campaign", a.campaign,
               "one page over the nights of a campaign (captures and session directories, "
               "grouped by session)");
  app.add_flag("--joint", a.joint,
               "one page over several trackers of one mount (captures or session directories of "
               "the same night, one per tracker): own noise, common part, inter-boresight angles");
  app.add_flag("--night-pages", a.night_pages,
               "--campaign --joint: also write each joint night's page beside the output "
               "(NAME.night-N.html), linked from the campaign page");
  app.add_option("--max-skew-s", a.max_skew_s,
                 "--joint: largest difference of time tags within a paired epoch (default: half "
                 "the longest poll period)")
      ->check(CLI::PositiveNumber);
  app.add_option("--jobs", a.jobs, "campaign: worker threads (default: every core)");
  app.add_option("-o,--output", a.out_path,
                 "HTML file to write (replaced atomically; - for standard output)")
      ->required();
  app.add_option("--config", a.config_path,
                 "TOML configuration replacing the one recorded in the capture (nightsky.toml)")
      ->check(CLI::ExistingFile);
  app.add_option("--aberration", a.aberration, "annual|none (default annual)");
  app.add_option("--title", a.options.title, "page title")->capture_default_str();
  add_version_flag(app, "nightsky-report");
}

ApplyFlags flags_applier(const Args& a) {
  return [&a](Config& cfg) {
    if (a.aberration.empty()) return;
    const auto m = parse_aberration_mode(a.aberration);
    if (!m)
      throw ConfigError({"--aberration: expected annual or none, got '" + a.aberration + "'"});
    cfg.estimator.aberration = *m;
  };
}

int start_error(const ReplayStartError& e) {
  std::cerr << "nightsky-report: " << e.message << "\n";
  return e.exit_code;
}

/// --campaign --joint: the joint campaign page (and with --night-pages each joint night's).
int joint_campaign_mode(const Args& a, const ApplyFlags& apply_flags) {
  if (a.captures.size() < 2 || a.reads_stdin()) {
    std::cerr << "nightsky-report: --campaign --joint takes two or more state directories, one "
                 "per tracker (not -)\n";
    return kExitUsage;
  }
  if (a.night_pages && a.out_path == "-") {
    std::cerr << "nightsky-report: --night-pages writes beside the output: not with -o -\n";
    return kExitUsage;
  }
  if (const auto bad = check_campaign_config(a.config_path, apply_flags)) return start_error(*bad);
  return joint_campaign_page(a.captures, {a.config_path, apply_flags, a.max_skew_s, {}}, a.out_path,
                             a.night_pages, a.title_given ? a.options.title : "");
}

/// --joint: one page over several trackers of one night.
int joint_mode(const Args& a, const ApplyFlags& apply_flags) {
  if (a.captures.size() < 2) {
    std::cerr << "nightsky-report: --joint needs at least two captures (one per tracker)\n";
    return kExitUsage;
  }
  if (a.reads_stdin()) {
    std::cerr << "nightsky-report: --joint reads files and session directories, not -\n";
    return kExitUsage;
  }
  Expected<JointReportData, std::string> data = Unexpected{std::string()};
  try {
    data = collect_joint_report_data(a.captures, {a.config_path, apply_flags, a.max_skew_s, {}});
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
  if (a.title_given) page.title = a.options.title;
  const std::string html = render_joint_report_html(data.value(), page);
  if (const int rc = write_page(a.out_path, html); rc != kExitOk) return rc;
  note_stream(a.out_path) << "nightsky-report: wrote " << output_name(a.out_path) << " ("
                          << html.size() << " bytes, " << data.value().run.trackers.size()
                          << " trackers, " << data.value().t_s.size() << " paired epochs)\n";
  return kExitOk;
}

/// --campaign: one page over the nights of a campaign.
int campaign_mode(const Args& a, const ApplyFlags& apply_flags) {
  if (a.reads_stdin()) {
    std::cerr << "nightsky-report: --campaign reads files and session directories, not -\n";
    return kExitUsage;
  }
  if (const auto bad = check_campaign_config(a.config_path, apply_flags)) return start_error(*bad);
  const auto nights =
      replay_campaign(group_campaign_inputs(a.captures), {a.config_path, apply_flags, a.jobs});
  for (const auto& n : nights)
    if (!n.ok) std::cerr << "nightsky-report: night " << n.input.session << ": " << n.error << "\n";
  CampaignPageOptions page;
  if (a.title_given) page.title = a.options.title;
  const std::string html = render_campaign_html(make_campaign_json(nights), page);
  if (const int rc = write_page(a.out_path, html); rc != kExitOk) return rc;
  note_stream(a.out_path) << "nightsky-report: wrote " << output_name(a.out_path) << " ("
                          << html.size() << " bytes, " << nights.size() << " nights)\n";
  return campaign_exit_status(nights);
}

/// One night's report.
int night_mode(const Args& a, const ApplyFlags& apply_flags) {
  auto started = start_night_replay(a.captures, a.config_path, apply_flags);
  if (!started) return start_error(started.error());
  const ReplayConfig& rc = started.value();
  for (const auto& n : rc.notes) std::cerr << "nightsky-report: " << n << "\n";

  auto data = collect_report_data(a.captures, rc.config, rc.provenance);
  if (!data) {
    std::cerr << "nightsky-report: " << data.error() << "\n";
    return kExitDataErr;
  }
  const std::string html = render_report_html(data.value(), a.options);
  if (const int rc_write = write_page(a.out_path, html); rc_write != kExitOk) return rc_write;
  note_stream(a.out_path) << "nightsky-report: wrote " << output_name(a.out_path) << " ("
                          << html.size() << " bytes, " << data.value().t_s.size()
                          << " samples plotted)\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"nightsky-report: the night's relative-accuracy figures as one HTML page"};
  Args args;
  add_options(app, args, argc, argv);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return nightsky::command_line_exit(app, e, "nightsky-report");
  }
  args.title_given = app.count("--title") > 0;
  // Before any replay (minutes for a long night): a FIFO, device or directory is refused now.
  if (auto t = resolve_output(args.out_path); !t) {
    std::cerr << "nightsky-report: " << t.error().message << "\n";
    return kExitCantCreate;
  }
  if (args.night_pages && !(args.joint && args.campaign)) {
    std::cerr << "nightsky-report: --night-pages goes with --campaign --joint\n";
    return kExitUsage;
  }
  const ApplyFlags apply_flags = flags_applier(args);
  if (args.joint && args.campaign) return joint_campaign_mode(args, apply_flags);
  if (args.joint) return joint_mode(args, apply_flags);
  if (args.campaign) return campaign_mode(args, apply_flags);
  return night_mode(args, apply_flags);
}
