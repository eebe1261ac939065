// Layer guard: every header of nightsky/campaign includes this. The macro is defined (PUBLIC) by
// the CMake target nightsky::campaign, so it reaches exactly the targets that link campaign; a
// library that includes a campaign header without linking it (an upward include) fails here.
// Layers: docs/architecture.md.
#pragma once

#ifndef NIGHTSKY_LAYER_CAMPAIGN
#error \
    "nightsky/campaign headers are included by a target that does not link nightsky::campaign (an upward include; see docs/architecture.md)"
#endif
