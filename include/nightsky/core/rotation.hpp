// Quaternion <-> direction-cosine matrix conversion, and the tracker's conventions.
//
// THE convention of nightsky (method.md section 2, the paper's eq. 2 with its row 2/3 typos
// fixed): a quaternion is unit and scalar-first, q = [q0, q1, q2, q3], v = (q1, q2, q3), and
//     C(q) = (q0^2 - v.v) I + 2 v v^T - 2 q0 [v x]
// is the passive matrix it stands for. q and -q are the same rotation.
//
// The tracker's own ordering (scalar first or last) and direction (inertial-to-body or the
// inverse) are configuration, converted here and only at the protocol boundary
// (tracker_to_C_body_gcrs); everything downstream sees C_body_gcrs.
#pragma once

#include "nightsky/core/layer.hpp"

#include <array>
#include <optional>
#include <string>
#include <string_view>

#include "nightsky/core/linalg.hpp"

namespace nightsky {

/// A unit quaternion in nightsky's convention: scalar first, passive, C(q) above.
struct Quat {
  double q0 = 1.0, q1 = 0.0, q2 = 0.0, q3 = 0.0;
  Vec4 as_vec() const { return {q0, q1, q2, q3}; }
};

Mat3 dcm_from_quat(const Quat& q);  ///< C(q); q need not be exactly unit (it is normalised).
Quat quat_from_dcm(const Mat3& C);  ///< inverse of dcm_from_quat, q0 >= 0 (Shepperd).

/// Order of the four numbers the tracker sends.
enum class QuatOrder { scalar_first, scalar_last };
/// What the tracker's quaternion rotates: inertial-to-body (C_body_inertial) or body-to-inertial.
enum class QuatDirection { inertial_to_body, body_to_inertial };

/// The inertial frame the tracker's attitude refers to. J2000 (mean equator and equinox) and
/// GCRS differ by the constant IAU 2006 frame bias (~23 mas, eraBp06). Converting is exact and
/// cheap; ignoring it leaves an 18 mas pole offset that turns with the Earth in Earth-fixed axes
/// (docs/method-notes.md), so it is a convention like the others.
enum class InertialFrame { gcrs, j2000 };

struct TrackerConvention {
  QuatOrder order = QuatOrder::scalar_first;                  ///< S3S manual: scalar first
  QuatDirection direction = QuatDirection::inertial_to_body;  ///< S3S manual: J2000 -> sensor
  InertialFrame frame = InertialFrame::gcrs;  ///< what "inertial" means for the tracker
};

std::optional<InertialFrame> parse_inertial_frame(std::string_view s);  ///< "gcrs"|"j2000"
std::string to_string(InertialFrame f);
/// The IAU 2006 frame bias matrix: v_j2000 = B * v_gcrs (eraBp06).
const Mat3& frame_bias_j2000_gcrs();

std::optional<QuatOrder> parse_quat_order(std::string_view s);  ///< "scalar-first"|"scalar-last"
std::optional<QuatDirection> parse_quat_direction(
    std::string_view s);  ///< "inertial-to-body"|"body-to-inertial"
std::string to_string(QuatOrder o);
std::string to_string(QuatDirection d);

/// Tolerance on | |q| - 1 | for a tracker quaternion to count as unit (method.md section 7).
inline constexpr double kUnitQuatTolerance = 1e-6;

/// The protocol boundary: the four numbers as the tracker sent them -> C_body_gcrs. nullopt when
/// not finite or not unit within kUnitQuatTolerance (the sample is then `invalid`).
std::optional<Mat3> tracker_to_C_body_gcrs(const std::array<double, 4>& raw,
                                           const TrackerConvention& conv);

/// The inverse, for the simulator: C_body_gcrs -> the four numbers the tracker would send.
std::array<double, 4> C_body_gcrs_to_tracker(const Mat3& C_body_gcrs,
                                             const TrackerConvention& conv);

}  // namespace nightsky
