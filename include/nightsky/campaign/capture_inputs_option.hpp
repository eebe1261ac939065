// The CAPTURE... argument of nightsky-replay and nightsky-report, one definition for both: files
// (plain or .zst), `-` for standard input, or session directories. A missing path is a usage error
// (66, core/exit_codes.hpp), except with --campaign, which lists a missing night with its reason
// and analyses the others. For the programs only (CLI11).
#pragma once

#include "nightsky/campaign/layer.hpp"

#include <CLI/CLI.hpp>

#include <algorithm>
#include <string>
#include <string_view>
#include <vector>

namespace nightsky {

inline CLI::Option* add_capture_inputs(CLI::App& app, std::vector<std::string>& captures, int argc,
                                       char** argv) {
  const bool campaign = std::any_of(
      argv + 1, argv + argc, [](const char* a) { return std::string_view(a) == "--campaign"; });
  auto* inputs = app.add_option("captures", captures,
                                "capture files (format v1, plain or .zst; - for stdin) or "
                                "session directories, replayed in order")
                     ->required();
  // "-": standard input; a directory: its session capture (capture, else capture.zst)
  if (!campaign) inputs->check(CLI::ExistingPath | CLI::IsMember({"-"}));
  return inputs;
}

}  // namespace nightsky
