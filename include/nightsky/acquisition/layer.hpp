// Layer guard: every header of nightsky/acquisition includes this. The macro is defined (PUBLIC)
// by the CMake target nightsky::acquisition, so it reaches exactly the targets that link it; a
// library that includes an acquisition header without linking it (an upward include) fails here.
// Layers: docs/architecture.md.
#pragma once

#ifndef NIGHTSKY_LAYER_ACQUISITION
#error \
    "nightsky/acquisition headers are included by a target that does not link nightsky::acquisition (an upward include; see docs/architecture.md)"
#endif
