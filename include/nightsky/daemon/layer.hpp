// Layer guard: every header of nightsky/daemon includes this. The macro is defined (PUBLIC) by the
// CMake target nightsky::daemon, so it reaches exactly the targets that link daemon; a library that
// includes a daemon header without linking it (an upward include) fails here. Layers:
// docs/architecture.md.
#pragma once

#ifndef NIGHTSKY_LAYER_DAEMON
#error \
    "nightsky/daemon headers are included by a target that does not link nightsky::daemon (an upward include; see docs/architecture.md)"
#endif
