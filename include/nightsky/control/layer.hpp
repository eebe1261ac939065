// Layer guard: every header of nightsky/control includes this. The macro is defined (PUBLIC) by the
// CMake target nightsky::control, so it reaches exactly the targets that link control; a library
// that includes a control header without linking it (an upward include) fails here. Layers:
// docs/architecture.md.
#pragma once

#ifndef NIGHTSKY_LAYER_CONTROL
#error \
    "nightsky/control headers are included by a target that does not link nightsky::control (an upward include; see docs/architecture.md)"
#endif
