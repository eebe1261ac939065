// nightsky-report CAPTURE... -o report.html: the morning report (docs/report.md), one
// self-contained HTML page with the night's figures against the specification.
#include <CLI/CLI.hpp>
#include <iostream>

#include "nightsky/config/config.hpp"
#include "nightsky/config/replay_config.hpp"
#include "nightsky/core/exit_codes.hpp"
#include "nightsky/core/safe_output.hpp"
#include "nightsky/report/report.hpp"

using namespace nightsky;

int main(int argc, char** argv) {
  CLI::App app{"nightsky-report: the night's relative-accuracy figures as one HTML page"};
  std::vector<std::string> captures;
  std::string out_path, config_path, aberration;
  ReportOptions options;
  app.add_option("captures", captures,
                 "capture files (format v1, plain or .zst; - for stdin), replayed in order")
      ->required()
      ->check(CLI::ExistingFile | CLI::IsMember({"-"}));  // "-": standard input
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

  ReplayConfig rc;
  try {
    // A capture that cannot be read is reported by the replay itself (after the configuration,
    // so that a bad configuration is named first).
    const auto found = find_recorded_config(captures);
    const std::optional<ConfigEvent> recorded = found ? found.value() : std::nullopt;
    rc = resolve_replay_config(recorded, config_path, [&](Config& cfg) {
      if (aberration.empty()) return;
      const auto m = parse_aberration_mode(aberration);
      if (!m)
        throw ConfigError({"--aberration: expected annual or none, got '" + aberration + "'"});
      cfg.estimator.aberration = *m;
    });
  } catch (const ConfigError& e) {
    std::cerr << "nightsky-report: configuration error:\n" << e.what() << "\n";
    return kExitConfig;
  }
  for (const auto& n : rc.notes) std::cerr << "nightsky-report: " << n << "\n";
  const Config& cfg = rc.config;
  // Before the replay (minutes for a long night): a FIFO, device or directory is refused now.
  if (auto t = resolve_output(out_path); !t) {
    std::cerr << "nightsky-report: " << t.error().message << "\n";
    return kExitCantCreate;
  }

  auto data = collect_report_data(captures, cfg, rc.provenance);
  if (!data) {
    std::cerr << "nightsky-report: " << data.error() << "\n";
    return kExitDataErr;
  }
  const std::string html = render_report_html(data.value(), options);
  // Written next to the target and renamed, so that a reader never sees half a page
  // (core/safe_output.hpp: symlinks followed, only regular files replaced).
  if (auto w = write_output(out_path, html); !w) {
    std::cerr << "nightsky-report: " << w.error().message << "\n";
    return kExitCantCreate;
  }
  // With -o -, standard output carries the page: the note goes to standard error.
  std::ostream& note = out_path == "-" ? std::cerr : std::cout;
  note << "nightsky-report: wrote " << (out_path == "-" ? "standard output" : out_path) << " ("
       << html.size() << " bytes, " << data.value().t_s.size() << " samples plotted)\n";
  return 0;
}
