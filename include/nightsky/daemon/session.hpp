// nightskyd's state directory: one session directory per run,
// DIR/<UTC start>/ (e.g. DIR/2026-12-13T12-34-56Z/), with DIR/current a symlink to it; inside,
// `capture` (format v1) and `stats.json` (replaced atomically). DIR/.lock (flock) keeps a second
// daemon off the same state directory.
#pragma once

#include "nightsky/daemon/layer.hpp"

#include <optional>
#include <string>
#include <string_view>

#include "nightsky/core/io_error.hpp"
#include "nightsky/core/time.hpp"
#include "nightsky/core/unique_fd.hpp"

namespace nightsky {

/// Creates `state_dir` if needed, checks it is writable and takes an exclusive flock on
/// state_dir/.lock. A held lock fails with EBUSY and a message naming the holder's pid
/// (written into the lock file) when known.
IoResult<UniqueFd> lock_state_dir(const std::string& state_dir);

/// The error lock_state_dir would give because another nightskyd holds the lock, found without
/// creating or writing anything (start-up asks before it opens the port); nullopt otherwise
/// (no lock file, not held, or another failure that lock_state_dir reports itself).
std::optional<IoError> state_dir_in_use(const std::string& state_dir);

struct SessionDir {
  std::string path;      ///< the session directory
  bool resumed = false;  ///< an existing session (DIR/current) is continued
  std::string capture_path() const { return path + "/capture"; }
  std::string stats_path() const { return path + "/stats.json"; }
};

/// "2026-12-13T12-34-56Z" (colons are awkward in file names).
std::string session_name(UtcNs t);

/// DIR/current when it names a directory and `new_session` is false; else a new session
/// directory named after `now` (suffixed -2, -3... if taken), and DIR/current pointed at it
/// (replaced atomically: a temporary symlink renamed over it).
IoResult<SessionDir> open_session(const std::string& state_dir, bool new_session, UtcNs now);

/// Undoes a new session whose capture could not be begun (its header cannot be written: a full
/// disk): removes its empty capture and its directory, and DIR/current when it names it, so
/// that no session without a header is left to resume.
void abandon_new_session(const std::string& state_dir, const SessionDir& session);

/// Writes `content` to path.tmp, fsyncs it, renames it over `path` and fsyncs the directory.
IoResult<void> write_file_atomic(const std::string& path, std::string_view content);

}  // namespace nightsky
