// Layer guard: every header of nightsky/config includes this. The macro is defined (PUBLIC) by the
// CMake target nightsky::config, so it reaches exactly the targets that link config; a library that
// includes a config header without linking it (an upward include) fails here. Layers:
// docs/architecture.md.
#pragma once

#ifndef NIGHTSKY_LAYER_CONFIG
#error \
    "nightsky/config headers are included by a target that does not link nightsky::config (an upward include; see docs/architecture.md)"
#endif
