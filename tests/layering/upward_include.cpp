// Deliberately wrong: the earth layer includes an estimator header (an upward include). Built by
// the test Layering.UpwardIncludeFailsToBuild, which passes only if this fails with the layer
// guard's message (include/nightsky/estimator/layer.hpp).
#include "nightsky/estimator/estimator.hpp"

int nightsky_layering_probe() {
  return 0;
}
