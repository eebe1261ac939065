// The stats document `nightsky-stats/1` as C++ values (stats-json.md,
// docs/stats-json-extensions.md): every key it holds, named as the key, with one serialisation each
// way. The pipeline fills a StatsSnapshot and writes it with to_json(); every reader (nightskyctl,
// the Prometheus textfile, the report, ...) reads one with from_json(), so a renamed key is a
// compile error in the readers, not a "-" in their output.
//
// Conventions: std::optional<T> is a value the document may hold as `null` (or, for the keys
// nightsky added in docs/stats-json-extensions.md, may not hold at all: a document written before
// the key existed). A plain double read from `null` is NaN: nlohmann writes a non-finite double as
// `null`, so that is the exact inverse of to_json. Blocks are nested structs; per-axis blocks have
// members x, y, z.
#pragma once

#include "nightsky/stats/layer.hpp"

#include <array>
#include <cstdint>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "nightsky/core/rejection.hpp"

namespace nightsky {

/// A document that is not a stats document: what names the key (dotted path) and what was expected.
class StatsDocumentError : public std::runtime_error {
 public:
  StatsDocumentError(std::string key, const std::string& what)
      : std::runtime_error(what), key_(std::move(key)) {}
  const std::string& key() const { return key_; }

 private:
  std::string key_;
};

template <class T>
struct PerAxis {
  T x{}, y{}, z{};
  const T& operator[](std::size_t k) const { return k == 0 ? x : k == 1 ? y : z; }
  T& operator[](std::size_t k) { return k == 0 ? x : k == 1 ? y : z; }
};

/// `samples`: accepted, and rejected by reason (core/rejection.hpp; `clock` 0 when absent).
struct StatsSamples {
  std::uint64_t accepted = 0;
  RejectionCounts rejected;
};

/// `link`: bad_frames (stats-json.md) and its breakdown and counters (extensions).
struct StatsLink {
  std::uint64_t bad_frames = 0;
  std::optional<std::uint64_t> crc_errors, junk_runs, framing_errors, stray_frames, frames_ok,
      requests, bytes_rx, bytes_tx, resets;
};

struct StatsCorrections {
  std::string aberration;
  std::optional<std::string> inertial_frame;
  std::optional<double> dut1_s;
  std::optional<std::array<double, 2>> polar_motion_arcsec;
};

/// `axis_angle_arcsec.<axis>`: the five figures of a series, null with fewer than 2 samples.
struct StatsSeries {
  std::optional<double> mean, rms, std, three_sigma, max_abs;
};

/// `error_arcsec.<axis>`: the series and the interval of its std.
struct StatsAxisError : StatsSeries {
  std::optional<double> n_eff;
  std::optional<std::array<double, 2>> std_ci95;
};

/// `error_arcsec.cross_boresight`.
struct StatsCrossBoresight {
  std::optional<double> rms, three_sigma, std, n_eff;
  std::optional<std::array<double, 2>> std_ci95;
};

/// `error_arcsec` (also of each window and each clock segment).
struct StatsErrorBlock : PerAxis<StatsAxisError> {
  StatsCrossBoresight cross_boresight;
};

struct StatsAxisVerdict {
  std::string result;  ///< pass, fail, inconclusive, none
  std::optional<double> hours_to_conclusive;
  std::optional<std::string> reason;  ///< absent when empty
};

struct StatsVerdict : PerAxis<StatsAxisVerdict> {
  double confidence = 0.0;
  PerAxis<double> spec_1sigma_arcsec;
  std::string result;
  std::vector<std::string> reasons;
};

/// `error_classes_arcsec.<axis>`: each class's std (null when the night cannot hold it).
struct StatsClassesAxis {
  std::optional<double> temporal_noise, pixel_spatial, fov_spatial, slow;
  double total = 0.0;
  std::optional<double> unresolved;
};

struct StatsThermalAxis {
  double slope_arcsec_per_degC = 0.0;
  std::array<double, 2> ci95{};
  std::optional<double> n_eff;
};

struct StatsThermal : PerAxis<StatsThermalAxis> {
  std::uint64_t samples = 0;
  std::optional<double> temperature_std_degC;
};

/// `error_classes_arcsec` (night and windows; windows have no thermal).
struct StatsErrorClasses : PerAxis<StatsClassesAxis> {
  double tau_px_s = 0.0, tau_fov_s = 0.0;
  std::optional<std::string> bias;
  std::map<std::string, std::string> reasons;  ///< class key -> why it is null
  std::optional<StatsThermal> thermal;
};

struct StatsClassInterval {
  std::array<double, 2> ci95{};
  bool significant = false;
  std::optional<double> upper_bound;  ///< null when significant
  std::optional<double> detection_limit;
};

struct StatsClassesCiAxis {
  std::optional<StatsClassInterval> temporal_noise, pixel_spatial, fov_spatial, slow;
};

/// `error_classes_ci95_arcsec` (null when error_classes_arcsec is).
using StatsErrorClassesCi = PerAxis<StatsClassesCiAxis>;

struct StatsEarthRate {
  std::optional<double> measured_rad_s;
  double reference_rad_s = 0.0;
  std::optional<double> relative_error;
  std::optional<double> slope_sigma_rad_s;
  std::optional<std::string> check;  ///< pass, fail, insufficient
  std::optional<std::string> reason;
};

struct StatsAxis {
  std::optional<double> dec_std_arcsec, ra_rate_rad_s;
};

struct StatsMeanOfAxes {
  std::array<double, 4> q_body_itrs{};
  double angle_from_wahba_arcsec = 0.0;
};

struct StatsFixedFrame {
  std::optional<std::array<double, 4>> q_body_itrs;  ///< q0 (scalar) first
  std::optional<StatsMeanOfAxes> mean_of_axes;
};

/// `windows.last_<N>s`.
struct StatsWindow {
  double seconds = 0.0;
  std::uint64_t samples = 0;
  StatsErrorBlock error_arcsec;
  std::optional<StatsErrorClasses> error_classes_arcsec;
  std::optional<StatsErrorClassesCi> error_classes_ci95_arcsec;
  std::optional<std::string> error_classes_reason;  ///< present when the classes are null
};

struct StatsAllan : PerAxis<std::vector<double>> {
  std::vector<double> tau_s;
  std::vector<std::uint64_t> differences, terms;
  std::string estimator;
  PerAxis<std::vector<std::optional<std::array<double, 2>>>> ci95;
  PerAxis<std::vector<double>> edf;
  PerAxis<std::vector<int>> noise_alpha;
};

struct StatsClock {
  std::uint64_t events = 0, unsynchronised_events = 0;
  std::optional<double> worst_esterror_s;
  std::optional<bool> synchronised;
  std::optional<double> esterror_s;
  double max_error_s = 0.0;
};

struct StatsMark {
  std::string utc;
  std::int64_t t_ns = 0;
  std::string text;
};

struct StatsConfig {
  std::string source;
  std::vector<std::string> differs_from_capture;
};

struct StatsTracker {
  std::string ident, quaternion_order, quaternion_direction;
};

/// One entry of `clock_segments.segments`.
struct StatsClockSegment {
  std::uint64_t index = 0;
  std::optional<double> step_before_s;
  std::optional<std::string> began_utc;
  StatsSamples samples;
  std::optional<std::string> first_utc, last_utc;
  std::optional<double> span_s;
  StatsErrorBlock error_arcsec;
  std::string verdict;
};

struct StatsClockSegments {
  std::uint64_t steps = 0, headline = 0;
  std::string headline_rule;
  std::vector<StatsClockSegment> segments;
  std::uint64_t segments_not_listed = 0;
};

/// `daemon`: the live daemon's documents only.
struct StatsDaemon {
  std::uint64_t reconnects = 0, device_losses = 0, polls_sent = 0, slots_missed = 0;
  std::string session;
  std::optional<std::uint64_t> capture_dropped_records, capture_write_errors;
  std::optional<bool> device_open;
};

struct StatsSnapshot {
  std::string schema = "nightsky-stats/1";
  std::string source;  ///< replay or live
  StatsSamples samples;
  StatsLink link;
  std::optional<std::string> first_utc, last_utc;
  std::optional<double> span_s;
  StatsCorrections corrections;
  StatsErrorBlock error_arcsec;
  std::optional<StatsVerdict> verdict;
  std::optional<StatsErrorClasses> error_classes_arcsec;
  std::optional<StatsErrorClassesCi> error_classes_ci95_arcsec;
  PerAxis<StatsSeries> axis_angle_arcsec;
  StatsEarthRate earth_rate;
  PerAxis<StatsAxis> axes;
  StatsFixedFrame fixed_frame;
  std::map<std::string, StatsWindow> windows;  ///< by key, last_<N>s
  std::optional<StatsAllan> allan_deviation_arcsec;
  std::optional<StatsClock> clock;
  std::optional<std::vector<StatsMark>> marks;
  std::optional<std::uint64_t> marks_total, marks_dropped;
  std::optional<std::array<std::string, 2>> marks_dropped_utc;  ///< null: none dropped
  std::optional<StatsConfig> config;
  std::optional<StatsTracker> tracker;
  std::optional<StatsClockSegments> clock_segments;  ///< only after a clock step
  std::optional<StatsDaemon> daemon;                 ///< only the daemon's documents
};

/// The document. Keys whose optional is empty: null where the document always has the key,
/// absent where it may lack it (the extensions' keys, clock_segments, daemon).
nlohmann::json to_json(const StatsSnapshot& s);
/// One `clock_segments.segments` entry (the pipeline freezes each finished segment's).
nlohmann::json to_json(const StatsClockSegment& s);
nlohmann::json to_json(const StatsClockSegments& s);
nlohmann::json to_json(const StatsVerdict& v);
/// The `daemon` block (nightskyd's own counters: the stats builder adds it).
nlohmann::json to_json(const StatsDaemon& d);

/// Reads a document; throws StatsDocumentError naming the key and what was expected.
StatsSnapshot stats_from_json(const nlohmann::json& j);
StatsClockSegments clock_segments_from_json(const nlohmann::json& j);

}  // namespace nightsky
