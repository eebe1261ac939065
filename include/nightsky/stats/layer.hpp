// Layer guard: every header of nightsky/stats includes this. The macro is defined (PUBLIC) by the
// CMake target nightsky::stats, so it reaches exactly the targets that link stats; a library
// that includes a stats header without linking it (an upward include) fails here. Layers:
// docs/architecture.md.
#pragma once

#ifndef NIGHTSKY_LAYER_STATS
#error \
    "nightsky/stats headers are included by a target that does not link nightsky::stats (an upward include; see docs/architecture.md)"
#endif
