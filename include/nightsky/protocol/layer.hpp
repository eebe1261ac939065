// Layer guard: every header of nightsky/protocol includes this. The macro is defined (PUBLIC) by
// the CMake target nightsky::protocol, so it reaches exactly the targets that link protocol; a
// library that includes a protocol header without linking it (an upward include) fails here.
// Layers: docs/architecture.md.
#pragma once

#ifndef NIGHTSKY_LAYER_PROTOCOL
#error \
    "nightsky/protocol headers are included by a target that does not link nightsky::protocol (an upward include; see docs/architecture.md)"
#endif
