// Several simulated trackers on one mount (docs/method.md section 11): the motion common to the
// mount, and a night written as one capture per tracker.
//
// Common motion c(t), a small rotation of the whole plate relative to ITRS, given in the site's
// east/north/up axes: a thermal tilt (a sinusoid about east and, in quadrature, about north; and
// about up) plus a random walk per axis (steps every walk_step_s, linear in between), the same
// path for every tracker for one seed. Each tracker k then reports
//     C_body_gcrs = exp(-[n_k x]) C_body_itrs,k exp(-[c(t) x]) C_itrs_gcrs(t),
// so that its error about its fixed frame is e_k = n_k + C_body_itrs,k c (to second order). A
// clock rate error r of the host (shared by the daemons of one host) tags a sample taken at true
// t with t + r (t - t0): the Earth rotation removed at the tag turns the mount by -w r (t - t0)
// about the Earth's axis (ITRS z), common to every tracker as well.
#pragma once

#include "nightsky/sim/layer.hpp"

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "nightsky/sim/capture_generator.hpp"
#include "nightsky/sim/mount_motion.hpp"
#include "nightsky/sim/sim_options.hpp"
#include "nightsky/sim/sky_model.hpp"

namespace nightsky::sim {

/// One tracker of the mount: its mounting, its own noise and its seed (noise draws, faults).
struct MountTracker {
  Mounting mounting;
  NoiseModel noise;
  std::uint64_t seed = 1;
};

struct MountConfig {
  GeneratorConfig base;  ///< the night, site, faults, protocol; its mounting/noise/seed unused
  std::vector<MountTracker> trackers;
  MountMotionConfig motion;
  double clock_rate_ppm = 0.0;  ///< host clock rate error, shared by every tracker
};

struct MountResult {
  std::vector<GeneratorResult> trackers;
  nlohmann::json truth;  ///< the mount's sidecar: common and own truth (docs/joint-json.md)
};

/// Tracker k's configuration: the base night with k's mounting, noise and seed, moved by the
/// mount's motion and the host clock's rate error from cfg.base.start (the epoch of both). The
/// capture generator and the live simulator (`nightsky-sim pty --trackers N`) use the same.
GeneratorConfig mount_tracker_config(const MountConfig& cfg, std::size_t k);

/// Realised mean-free std's of a 3-vector series, O(1) per sample (about the first value).
struct VecSpread {
  Vec3 first = Vec3::Zero(), s = Vec3::Zero(), ss = Vec3::Zero();
  std::uint64_t n = 0;
  void add(const Vec3& v);
  Vec3 std_dev() const;
};

/// The truth of the common part at the instants the trackers were sampled: the mount's rotation
/// at the true instant and the clock's (a tag late by `late_s` removes the Earth rotation of that
/// instant, i.e. turns the mount by -w late_s about ITRS z), per ITRS and east/north/up axis.
class CommonTruth {
 public:
  explicit CommonTruth(const MountConfig& cfg);
  /// A sample taken at true instant t_true, tagged late_s seconds late (without the constant
  /// clock offset, which no std sees).
  void add(UtcNs t_true, double late_s);
  std::uint64_t samples() const { return itrs_.n; }
  /// {"x", "y", "z", "east", "north", "up", "samples"}: the sidecar's common_std_arcsec.
  nlohmann::json std_json() const;

 private:
  MountMotion motion_;
  Mat3 C_enu_itrs_;
  VecSpread itrs_, enu_;
};

/// The mount's sidecar (schema nightsky-sim-mount/1) around the per-tracker entries `own`.
nlohmann::json mount_truth_json(const MountConfig& cfg, nlohmann::json own,
                                const CommonTruth& common);
/// The per-tracker entry's common keys: mounting, white_arcsec, seed, and own_std_arcsec from
/// the tracker's sky truth (SkyModel::truth_json) when it holds samples.
nlohmann::json mount_tracker_truth_json(const MountTracker& t, const nlohmann::json& sky_truth);

/// Writes tracker k's capture to paths[k] (and returns each sidecar, with "mount" truth added)
/// and the mount's truth: per tracker the realised std of its own error per body axis, the
/// common part's realised std per ITRS and east/north/up axis, on the request grid.
MountResult generate_mount_captures(const MountConfig& cfg, const std::vector<std::string>& paths);

/// PATH with ".K" (K = 1..n) before its extension: night.cap -> night.1.cap, ...
std::string tracker_capture_path(const std::string& path, std::size_t k);

/// `nightsky-sim capture --trackers N` and `nightsky-sim pty --trackers N`: the per-tracker and
/// mount options.
struct MountOptions {
  std::size_t trackers = 1;
  std::vector<double> noise;          ///< 3 N: X Y Z per tracker; empty: --noise-arcsec for all
  std::vector<double> roll_deg;       ///< N; empty: --roll-deg + 40 k
  std::vector<double> elevation_deg;  ///< N; empty: --elevation-deg, then 1.5 deg lower for k > 0
  std::vector<double> azimuth_deg;    ///< N; empty: --azimuth-deg + 120 k
  std::vector<double> tilt{3.0, 2.0, 0.0};
  double tilt_period_s = 6.0 * 3600.0;
  double walk_arcsec_per_sqrt_h = 1.0;
  double clock_rate_ppm = 0.5;
};
/// Adds them to `app`; `live`: the help text of `pty` (N pseudo-terminals) instead of `capture`.
void add_mount_options(CLI::App& app, MountOptions& o, bool live = false);
/// The mount options given on `app`'s command line (a mount option without --trackers N >= 2 is
/// refused by the callers: it would be silently ignored).
std::vector<std::string> given_mount_options(const CLI::App& app);
/// The mount configuration from the model options (finish_model_options already applied) and the
/// mount options; throws CLI::ValidationError for inconsistent lists.
MountConfig make_mount_config(const SimOptions& model, const MountOptions& o);
/// Writes OUT.1.cap ... OUT.N.cap (tracker_capture_path), each with its sidecar, and the mount's
/// truth to truth_path (default OUT.truth.json); returns the exit status (core/exit_codes.hpp).
int run_mount_capture(const SimOptions& model, const MountOptions& o, const std::string& out,
                      std::string truth_path);

}  // namespace nightsky::sim
