// Annual aberration (method.md section 5). A clock-free tracker matches *apparent* star
// directions (displaced by up to 20.5" toward the Earth's apex) to catalogue places, so the
// boresight it reports is the catalogue place whose apparent direction is where it points. In
// Earth-fixed axes that displacement turns with the Earth (~25" peak to peak over 10 h at the
// zenith), so it must be removed:
//     Delta  = the small rotation taking the reported boresight b to its aberrated direction
//              eraAb(b) (axis b x eraAb(b); the roll part is negligible for fields < 20 deg)
//     C_body_gcrs(corrected) = C_body_gcrs(reported) * Delta^T
// The Earth's barycentric velocity (eraEpv00) and Sun distance change slowly; they are
// interpolated linearly between hourly nodes (error < 1e-11 rad = 2 uas, tests/unit/earth).
#pragma once

#include "nightsky/earth/layer.hpp"

#include <cstdint>
#include <optional>
#include <string>

#include "nightsky/core/linalg.hpp"
#include "nightsky/core/time.hpp"
#include "nightsky/earth/time_scales.hpp"

namespace nightsky {

/// Whether the estimator removes annual aberration from the reported attitudes
/// ([estimator.aberration]): `annual` (default), or `none` for a tracker that does it itself.
enum class AberrationMode { annual, none };
std::optional<AberrationMode> parse_aberration_mode(const std::string& s);
std::string to_string(AberrationMode m);

struct AberrationState {
  Vec3 v_over_c;       ///< Earth barycentric velocity / c, GCRS (BCRS axes)
  double sun_dist_au;  ///< Sun-Earth distance, AU
  double bm1;          ///< sqrt(1 - |v|^2)
};

class AnnualAberration {
 public:
  explicit AnnualAberration(double dut1_s = 0.0) : ts_(dut1_s) {}

  /// Full ERFA computation (eraEpv00) at t.
  AberrationState state_full(UtcNs t) const;
  /// Interpolated between hourly nodes (grid fixed on the POSIX epoch).
  AberrationState state(UtcNs t);

  /// Aberrated (apparent) direction of natural direction p (unit, GCRS): eraAb.
  static Vec3 apply(const Vec3& p, const AberrationState& s);
  /// The natural direction whose aberrated direction is p_apparent (inverse of apply, iterated
  /// to < 1e-15 rad).
  static Vec3 unapply(const Vec3& p_apparent, const AberrationState& s);

  /// Delta (active rotation, GCRS) taking the reported boresight to its apparent direction.
  static Mat3 boresight_rotation(const Vec3& boresight_gcrs, const AberrationState& s);

  /// Reported C_body_gcrs -> corrected C_body_gcrs (header comment), at the cached state of t.
  Mat3 correct(const Mat3& C_body_gcrs_reported, UtcNs t);
  /// The same for a given state (e.g. state_full(t) for the uncached path).
  static Mat3 correct(const Mat3& C_body_gcrs_reported, const AberrationState& s);
  /// The simulator's inverse: true C_body_gcrs -> what a clock-free tracker reports.
  Mat3 inject(const Mat3& C_body_gcrs_true, UtcNs t);
  /// The same for a given state.
  static Mat3 inject(const Mat3& C_body_gcrs_true, const AberrationState& s);

 private:
  AberrationState node(std::int64_t k) const;

  TimeScales ts_;
  std::int64_t node_k_ = INT64_MIN;
  AberrationState a_{}, b_{};
};

}  // namespace nightsky
