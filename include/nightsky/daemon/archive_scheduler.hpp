// Finished sessions' captures on their way to the SessionArchiver (session_archiver.hpp): a
// session's capture is queued when the session closes (and, at start-up, every finished session
// not yet archived), and handed to the archiver once the background writer has nothing queued
// (a sync of a capture queued before its session closed should not meet the file gone: it would
// only log a failed fdatasync), or after `wait` at the most. The archiver's outcomes are logged
// here, one line each, and counted for the caller.
//
// No thread and no clock of its own: the daemon's loop calls it once a second with the writer's
// state and the time, so the tests drive it with any instant.
#pragma once

#include "nightsky/daemon/layer.hpp"

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "nightsky/daemon/session_archiver.hpp"

namespace nightsky {

class ArchiveScheduler {
 public:
  using Clock = std::chrono::steady_clock;
  /// The archiver's outcomes of one collect().
  struct Collected {
    std::uint64_t archived = 0;  ///< archives made, or found already made
    std::uint64_t failed = 0;    ///< the capture is kept; tried again at the next start
  };

  explicit ArchiveScheduler(std::unique_ptr<SessionArchiver> archiver,
                            std::chrono::milliseconds wait = std::chrono::seconds(5));

  /// A closed session's capture (`session_dir`/capture), handed over by a later collect().
  void queue(const std::string& session_dir, Clock::time_point now);
  /// Start-up: every finished, not yet archived session of `state_dir` but `current_id` (the
  /// session being recorded), logged; and the `capture.zst.tmp` an archive interrupted after its
  /// rename left in a finished session without a plain capture is removed (archive_capture only
  /// removes it when it runs again on that capture, and with no plain capture it will not).
  void queue_finished(const std::string& state_dir, const std::string& current_id,
                      Clock::time_point now);
  /// Hands over what may go (all when `writer_idle`, else what waited `wait`), logs the
  /// archiver's outcomes since the last call and counts them.
  Collected collect(bool writer_idle, Clock::time_point now);
  /// Queued here or at the archiver (queued or in progress).
  std::size_t pending() const;
  /// Waits for the archiver to finish what it was handed (tests).
  void drain() { archiver_->drain(); }

 private:
  std::unique_ptr<SessionArchiver> archiver_;
  std::chrono::milliseconds wait_;
  std::vector<std::pair<std::string, Clock::time_point>> backlog_;  ///< capture, queued at
};

}  // namespace nightsky
