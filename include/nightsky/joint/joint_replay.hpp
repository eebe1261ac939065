// `nightsky-replay --joint A B [C ...]`: several trackers of one mount, each replayed through its
// own pipeline with its own recorded configuration (config/replay_config.hpp), their accepted
// samples paired into epochs (epoch_pairing.hpp) and the joint figures accumulated
// (joint_accumulator.hpp). The captures are read side by side, always advancing the tracker that is
// furthest behind in time, so memory holds a few samples per tracker, never the night.
#pragma once

#include "nightsky/joint/layer.hpp"

#include <functional>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "nightsky/config/config.hpp"
#include "nightsky/core/result.hpp"
#include "nightsky/estimator/estimator.hpp"
#include "nightsky/estimator/verdict.hpp"
#include "nightsky/joint/joint_accumulator.hpp"

namespace nightsky {

struct JointOptions {
  std::string config_path;                   ///< non-empty: replaces every recorded config
  std::function<void(Config&)> apply_flags;  ///< the replay's flags, for every tracker
  std::optional<double> max_skew_s;          ///< nullopt: half the longest poll period
  /// Called with every paired epoch (tracker order), as the accumulator is: the report draws
  /// the epochs' series from it.
  std::function<void(std::span<const Mat3> M_body_itrs, std::span<const UtcNs> t)> on_epoch;
};

struct JointTracker {
  std::string name;   ///< the recorded acquisition device's file name, else the input's
  std::string input;  ///< as given (the first, for a night of several sessions)
  /// Every capture replayed for this tracker, in time order: one, or a night's sessions
  /// (run_joint_nights).
  std::vector<std::string> inputs;
  Config config;
  ConfigProvenance provenance;
  std::vector<std::string> notes;  ///< the configuration used, keys differing from the recording
  /// The sessions after the first recorded under another configuration, with the keys (also in
  /// notes): a campaign prints these.
  std::vector<std::string> session_notes;
  double poll_period_s = 0.0;  ///< recorded acquisition.poll_interval_s, else the capture's rate
  EstimatorSummary summary;    ///< every accepted sample (the single-tracker figures)
  std::uint64_t paired = 0;
  std::vector<std::string> warnings;  ///< the reader's (e.g. a torn last line)
  Verdict single_verdict;             ///< the tracker's own stats document's verdict
  /// The verdict judged on its own noise (the hat's own std per axis) against its [spec];
  /// nullopt without joint figures. Two trackers: under the equal-trackers assumption.
  std::optional<Verdict> own_verdict;
};

struct JointRun {
  std::vector<JointTracker> trackers;
  double max_skew_s = 0.0;
  std::optional<Mat3> C_enu_itrs;        ///< from the first tracker's [site], when set
  std::optional<JointFigures> figures;   ///< nullopt with fewer than 2 paired epochs
  std::optional<UtcNs> first_t, last_t;  ///< of the paired epochs
};

/// The verdict on a tracker's own noise (method.md section 11): per axis as section 9's verdict on
/// the hat's std and its 95 % interval (n_eff from the hat). An upper bound u (the own variance
/// not significant) passes when u <= spec, and is inconclusive otherwise.
Verdict judge_own_noise(const std::array<HatFigure, 3>& own, std::uint64_t epochs,
                        double elapsed_hours, const SpecConfig& spec);

/// East, north, up (rows) in ITRS at a geodetic site (the geodetic normal).
Mat3 enu_from_itrs(double latitude_deg, double longitude_deg);

/// Replays the inputs (at least 2), one capture (or session directory) per tracker. A capture
/// that cannot be read (or a malformed line) is an error naming it; a bad configuration throws
/// ConfigError (as resolve_replay_config).
Expected<JointRun, std::string> run_joint(const std::vector<std::string>& inputs,
                                          const JointOptions& options);

/// The same with several captures per tracker: a night split into sessions (a daemon restart, a
/// reset, `new_session`). A tracker's captures (in time order) are its night: their records go
/// through one pipeline, file after file (end_stream() between them, as replay_captures), so its
/// single-tracker figures and fixed frame are the whole night's, and its samples pair with the
/// other trackers' as if it had been one capture. The night is replayed under the first recorded
/// configuration (as the several captures of one session are); a later session whose recorded
/// configuration differs is named, with the keys, in the tracker's notes.
Expected<JointRun, std::string> run_joint_nights(
    const std::vector<std::vector<std::string>>& inputs, const JointOptions& options);

}  // namespace nightsky
