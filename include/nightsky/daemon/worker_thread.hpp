// The daemon's helper threads (the background writer, the session archiver) are started with
// every signal blocked: a thread inherits the signal mask, and a SIGTERM delivered to a thread
// that does not block it would end the process by default instead of reaching the event loop's
// signalfd.
#pragma once

#include "nightsky/daemon/layer.hpp"

#include <functional>
#include <string>
#include <thread>

#include "nightsky/core/io_error.hpp"

namespace nightsky {

/// Starts `body` on a new thread with every signal blocked (the caller's mask is restored).
/// `what` names the thread in the error ("cannot start " + what).
IoResult<std::thread> start_worker_thread(std::function<void()> body, const std::string& what);

}  // namespace nightsky
