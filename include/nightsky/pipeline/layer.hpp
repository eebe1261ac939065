// Layer guard: every header of nightsky/pipeline includes this. The macro is defined (PUBLIC) by
// the CMake target nightsky::pipeline, so it reaches exactly the targets that link pipeline; a
// library that includes a pipeline header without linking it (an upward include) fails here.
// Layers: docs/architecture.md.
#pragma once

#ifndef NIGHTSKY_LAYER_PIPELINE
#error \
    "nightsky/pipeline headers are included by a target that does not link nightsky::pipeline (an upward include; see docs/architecture.md)"
#endif
