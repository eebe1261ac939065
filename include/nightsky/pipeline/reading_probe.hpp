// nightsky-probe's judgement (issue 20, docs/protocol.md): which reading of the public sources a
// tracker follows, decided from what it sent. The link's records (a capture) are decoded again
// under each candidate reading by the same Pipeline as live and replay, and each candidate is
// judged by evidence the sky gives for free:
//   - the image base: the candidate under which replies decode to unit quaternions
//     (| |q| - 1 | < 1e-9) and sequence numbers that count up;
//   - the quaternion order and direction: the candidate under which a fixed sensor's boresight
//     moves at the Earth's rotation rate (method.md section 6), within the slope's own 5-sigma
//     band or the configured tolerance, whichever is larger.
// The temperature scales cannot be told from the sky: the raw ranges are reported with what each
// public reading makes of them. No I/O, no clock: tests feed it records.
#pragma once

#include "nightsky/pipeline/layer.hpp"

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "nightsky/capture/capture_record.hpp"
#include "nightsky/pipeline/pipeline_config.hpp"
#include "nightsky/protocol/link_tracker.hpp"

namespace nightsky {

struct ImageBaseEvidence {
  int image_base_offset = 0;
  std::uint64_t requests = 0;        ///< result requests seen
  std::uint64_t decoded = 0;         ///< complete replies under this base
  std::uint64_t unit = 0;            ///< of those, with | |q| - 1 | < kUnitTolerance
  std::uint64_t pairs = 0;           ///< consecutive decoded replies
  std::uint64_t counting_pairs = 0;  ///< of those, whose sequence number went up
  bool consistent = false;
};

struct ConventionEvidence {
  TrackerConvention convention;
  std::uint64_t valid = 0;     ///< samples that reached the estimator
  std::uint64_t accepted = 0;  ///< of those, not outliers about the fixed frame
  std::optional<double> rate_rad_s;
  std::optional<double> sigma_rad_s;  ///< standard error of the slope
  std::optional<double> relative_error;
  double band = 0.0;  ///< the relative error allowed (max of tolerance and 5 sigma / rate)
  bool consistent = false;
  std::string note;  ///< why not, or why undecidable
};

struct RawRange {
  double min = 0.0, max = 0.0;
  std::uint64_t count = 0;
};

struct ReadingAnalysis {
  std::vector<ImageBaseEvidence> image_base;  ///< candidates, in the order tried
  std::optional<int> image_base_decided;
  std::vector<ConventionEvidence> convention;  ///< with the decided (else configured) base
  std::optional<TrackerConvention> convention_decided;
  bool convention_undecidable = false;  ///< too little data: no candidate could be judged
  nsp::LinkCounters link;               ///< under the decided (else configured) reading
  std::optional<RawRange> detector_raw, processor_raw;
  /// Cross-check under the decided reading: x/y/z std (arcsec) of the accepted samples.
  std::array<std::optional<double>, 3> std_arcsec;
};

inline constexpr double kUnitTolerance = 1e-9;
/// A candidate image base must decode at least this fraction of the requests, with unit
/// quaternions and counting sequence numbers in at least kConsistentFraction of them.
inline constexpr double kConsistentFraction = 0.9;
inline constexpr double kMinDecodedFraction = 0.5;
inline constexpr std::uint64_t kMinEvidenceSamples = 10;
/// The slope's sigma must be below this fraction of the Earth rate for a convention to be judged.
inline constexpr double kMaxRelativeSigma = 0.05;
/// A reading whose rate's sigma is this many times that of the one reading that fits is
/// excluded: its "boresight" wanders (does not move like a fixed sensor's).
inline constexpr double kScatterRatio = 3.0;

/// `base` supplies everything but the candidates (its image base and convention are the
/// configured ones, tried first). `image_bases`: the other candidates (0, -2, +2).
ReadingAnalysis analyse_readings(std::span<const CaptureRecord> records, const PipelineConfig& base,
                                 std::span<const int> image_bases);

}  // namespace nightsky
