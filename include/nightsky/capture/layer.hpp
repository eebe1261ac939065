// Layer guard: every header of nightsky/capture includes this. The macro is defined (PUBLIC) by the
// CMake target nightsky::capture, so it reaches exactly the targets that link capture; a library
// that includes a capture header without linking it (an upward include) fails here. Layers:
// docs/architecture.md.
#pragma once

#ifndef NIGHTSKY_LAYER_CAPTURE
#error \
    "nightsky/capture headers are included by a target that does not link nightsky::capture (an upward include; see docs/architecture.md)"
#endif
