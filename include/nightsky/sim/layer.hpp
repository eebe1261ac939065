// Layer guard: every header of nightsky/sim includes this. The macro is defined (PUBLIC) by the
// CMake target nightsky::sim, so it reaches exactly the targets that link sim; a library that
// includes a sim header without linking it (an upward include) fails here. Layers:
// docs/architecture.md.
#pragma once

#ifndef NIGHTSKY_LAYER_SIM
#error \
    "nightsky/sim headers are included by a target that does not link nightsky::sim (an upward include; see docs/architecture.md)"
#endif
