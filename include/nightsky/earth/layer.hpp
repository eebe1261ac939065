// Layer guard: every header of nightsky/earth includes this. The macro is defined (PUBLIC) by the
// CMake target nightsky::earth, so it reaches exactly the targets that link earth; a library that
// includes a earth header without linking it (an upward include) fails here. Layers:
// docs/architecture.md.
#pragma once

#ifndef NIGHTSKY_LAYER_EARTH
#error \
    "nightsky/earth headers are included by a target that does not link nightsky::earth (an upward include; see docs/architecture.md)"
#endif
