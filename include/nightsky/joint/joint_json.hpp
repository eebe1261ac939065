// The joint document `nightsky-joint/1` (docs/joint-json.md) and its text summary, both rendered
// from the typed JointRun (joint_replay.hpp).
#pragma once

#include "nightsky/joint/layer.hpp"

#include <string>

#include <nlohmann/json.hpp>

#include "nightsky/joint/joint_replay.hpp"

namespace nightsky {

/// Boresights further apart than this: the output says that the geometry limits the own figures
/// (docs/method.md section 11: a tracker's roll noise projects onto another's cross-boresight
/// axes).
inline constexpr double kJointGeometryLimitDeg = 10.0;

nlohmann::json make_joint_json(const JointRun& run);
std::string format_joint_text(const JointRun& run);

}  // namespace nightsky
