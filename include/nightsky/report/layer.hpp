// Layer guard: every header of nightsky/report includes this. The macro is defined (PUBLIC) by the
// CMake target nightsky::report, so it reaches exactly the targets that link report; a library that
// includes a report header without linking it (an upward include) fails here. Layers:
// docs/architecture.md.
#pragma once

#ifndef NIGHTSKY_LAYER_REPORT
#error \
    "nightsky/report headers are included by a target that does not link nightsky::report (an upward include; see docs/architecture.md)"
#endif
