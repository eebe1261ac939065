// Command-line options of nightsky-sim shared by its capture generator and live (pty) modes.
#pragma once

#include "nightsky/sim/layer.hpp"

#include <string>
#include <vector>

#include "nightsky/sim/capture_generator.hpp"

// The option-adding functions of this header, mount_model.hpp and pty_sim.hpp take a CLI11 app
// by reference: <CLI/CLI.hpp> (seconds of compile time, its validators built in every file that
// includes it) is included only where the options are added (sim_options.cpp) and by the programs
// that parse them, not by every file using the simulator.
namespace CLI {
class App;
}  // namespace CLI

namespace nightsky::sim {

struct SimOptions {
  GeneratorConfig gen;
  std::string start_iso = "2026-12-18T19:00:00Z";
  std::vector<double> noise{5.0, 5.0, 55.0};
  std::vector<double> slow{0.0, 0.0, 0.0};
  std::vector<double> drift{0.0, 0.0, 0.0};
  std::vector<double> pixel{0.0, 0.0, 0.0};
  std::vector<double> fov{0.0, 0.0, 0.0};
  std::vector<double> thermal{0.0, 0.0, 0.0};
  std::string temp_profile = "cooling";
  std::string leap_midnight_iso;  ///< empty: the night spans no inserted leap second
  std::string aberration = "annual";
  std::string order = "scalar-first";
  std::string direction = "inertial-to-body";
  std::string frame = "gcrs";
  std::string temperature_formula = "linear";  ///< --temperature-formula: linear|cosmos
  std::vector<int> nack_go_flags;              ///< --nack-go-flags
};

/// Adds the model options (site, mounting, noise, faults, conventions, seed) to `app`.
void add_model_options(CLI::App& app, SimOptions& o);
/// Validates and folds the string options into o.gen; throws CLI::ValidationError.
void finish_model_options(SimOptions& o);

}  // namespace nightsky::sim
