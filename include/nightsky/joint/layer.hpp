// Layer guard: every header of nightsky/joint includes this. The macro is defined (PUBLIC) by
// the CMake target nightsky::joint, so it reaches exactly the targets that link joint; a
// library that includes a joint header without linking it (an upward include) fails here.
// Layers: docs/architecture.md.
#pragma once

#ifndef NIGHTSKY_LAYER_JOINT
#error \
    "nightsky/joint headers are included by a target that does not link nightsky::joint (an upward include; see docs/architecture.md)"
#endif
