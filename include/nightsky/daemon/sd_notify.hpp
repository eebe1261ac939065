// The systemd notification protocol (sd_notify(3)), implemented here rather than linked from
// libsystemd: one datagram to the AF_UNIX socket named by $NOTIFY_SOCKET, "KEY=value" lines.
// A name starting with '@' is in the abstract namespace (the '@' becomes a NUL byte). Without
// $NOTIFY_SOCKET (not started by systemd, or not Type=notify) every call is a successful no-op.
//
// Sends never block (MSG_DONTWAIT): a busy systemd must not stall the daemon's loop; a message
// that cannot be queued is reported as a failure and the caller just logs it.
#pragma once

#include "nightsky/daemon/layer.hpp"

#include <chrono>
#include <optional>
#include <string_view>

#include "nightsky/core/io_error.hpp"

namespace nightsky::systemd {

/// Sends `message` (one or more newline-separated assignments). true if sent, false if
/// $NOTIFY_SOCKET is unset.
IoResult<bool> notify(std::string_view message);

/// READY=1: start-up finished (port open, socket bound).
IoResult<bool> ready();
/// STATUS=text, shown by `systemctl status`. Newlines in `text` become spaces (a newline would
/// start another assignment).
IoResult<bool> status(std::string_view text);
/// WATCHDOG=1: keep-alive; send from the main loop after real progress.
IoResult<bool> watchdog();
/// STOPPING=1: clean shutdown has begun.
IoResult<bool> stopping();

/// The watchdog period systemd expects (WatchdogSec=), from $WATCHDOG_USEC, if it is meant for
/// this process ($WATCHDOG_PID unset or equal to getpid()). sd_watchdog_enabled(3) advises
/// pinging at half this interval.
std::optional<std::chrono::microseconds> watchdog_interval();

}  // namespace nightsky::systemd
