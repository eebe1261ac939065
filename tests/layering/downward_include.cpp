// The control for Layering.UpwardIncludeFailsToBuild: the same probe target, linked the same way,
// including only what is below the estimator layer, builds.
#include "nightsky/core/rotation.hpp"
#include "nightsky/earth/earth_orientation.hpp"

int nightsky_layering_probe() {
  return 0;
}
