// Layer guard: every header of nightsky/estimator includes this. The macro is defined (PUBLIC) by
// the CMake target nightsky::estimator, so it reaches exactly the targets that link estimator; a
// library that includes a estimator header without linking it (an upward include) fails here.
// Layers: docs/architecture.md.
#pragma once

#ifndef NIGHTSKY_LAYER_ESTIMATOR
#error \
    "nightsky/estimator headers are included by a target that does not link nightsky::estimator (an upward include; see docs/architecture.md)"
#endif
