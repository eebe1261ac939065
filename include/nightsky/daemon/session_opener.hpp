// Which session nightskyd records into, and its capture opened: the file-system half of starting
// a session (the daemon's half, the resume read through its front and the first `ev` records, is
// Daemon::start_session's). Two steps, because the resume read must see the capture as the
// previous run left it (CaptureWriter::open cuts a torn last line) and a capture that cannot be
// read is left exactly as it was:
//   1. choose(): the clock can name a session (a date within kSupportedDates), then
//      open_session (session.hpp): DIR/current resumed, or a new session. An archived session
//      (capture.zst, no plain capture) is finished and never appended to: a new one is started.
//      A resumed capture without a complete header (a crash or a full disk before it was on the
//      disk) recorded nothing: it is written again (not resumed, same directory).
//   2. open_capture(): the CaptureWriter, its header (device, baud, writer) durable before a new
//      session exists, never through a symbolic link. A new session whose capture cannot be
//      begun is abandoned (abandon_new_session): no session without a header is left behind.
// Failures are StartupErrors with their exit status (docs/exit-codes.md): 75 for a clock the
// session cannot be named after, 73 for a session or capture that cannot be created.
#pragma once

#include "nightsky/daemon/layer.hpp"

#include <time.h>

#include <optional>
#include <string>

#include "nightsky/capture/capture_writer.hpp"
#include "nightsky/core/result.hpp"
#include "nightsky/daemon/session.hpp"
#include "nightsky/daemon/startup.hpp"

namespace nightsky {

/// The session chosen: its directory (resumed: an existing session goes on) and the capture a
/// resume reads before new records are appended (nullopt: nothing to read; a resumed session
/// whose capture is missing is resumed without a read).
struct SessionChoice {
  SessionDir dir;
  std::optional<std::string> resume_capture;
};

class SessionOpener {
 public:
  /// What a new capture's header names.
  struct Identity {
    std::string device;   ///< [acquisition.device]
    int baud = 0;         ///< [acquisition.baud]
    std::string version;  ///< nightskyd's (the `writer` line: "nightskyd <version>")
  };

  SessionOpener(std::string state_dir, Identity identity)
      : state_dir_(std::move(state_dir)), identity_(std::move(identity)) {}

  /// Step 1 at `clock` (CLOCK_REALTIME as clock_gettime reads it: its seconds are checked
  /// before they are made nanoseconds, which a wrapped clock would overflow): the session,
  /// created when new (named after the clock; DIR/current points at it). Logs an archived
  /// session passed over and a header written again.
  Expected<SessionChoice, StartupError> choose(bool new_session, const timespec& clock) const;
  /// Step 2: the session's capture opened for appending (a new or header-less one: its header
  /// written and synced first). On failure a new session is abandoned.
  Expected<CaptureWriter, StartupError> open_capture(const SessionDir& session) const;

 private:
  std::string state_dir_;
  Identity identity_;
};

}  // namespace nightsky
