// Layer guard: every header of nightsky/core includes this. The macro is defined (PUBLIC) by the
// CMake target nightsky::core, so it reaches exactly the targets that link core; a library that
// includes a core header without linking it (an upward include) fails here. Layers:
// docs/architecture.md.
#pragma once

#ifndef NIGHTSKY_LAYER_CORE
#error \
    "nightsky/core headers are included by a target that does not link nightsky::core (an upward include; see docs/architecture.md)"
#endif
