// Finished sessions' captures compressed off the event loop: one worker thread, at the lowest CPU
// and I/O priority (nice 19, best-effort I/O level 7), runs archive_capture (capture_archive.hpp:
// verified, fsynced, crash-safe, a full disk leaves the capture untouched) on each queued
// capture in turn. The daemon queues a session's capture only once that session is closed and
// is no longer `current`, so the file being recorded is never archived; it collects the outcomes
// (done()) and logs them.
//
// The worker touches nothing of the daemon's (only the paths it was given) and blocks every
// signal, like the BackgroundWriter (job_queue.hpp). On stop, the archive in progress is finished
// (a few seconds for a night) and the rest of the queue dropped: the next start-up finds those
// sessions again (session_catalog.hpp).
#pragma once

#include "nightsky/daemon/layer.hpp"

#include <memory>
#include <string>
#include <vector>

#include "nightsky/capture/capture_archive.hpp"
#include "nightsky/core/io_error.hpp"
#include "nightsky/daemon/job_queue.hpp"

namespace nightsky {

class SessionArchiver {
 public:
  struct Outcome {
    std::string capture;  ///< the capture queued
    Expected<ArchiveResult, CaptureError> result;
    double wall_s = 0.0;  ///< the whole job, wall time
  };

  static IoResult<std::unique_ptr<SessionArchiver>> start(ArchiveOptions options = {});
  ~SessionArchiver();
  SessionArchiver(const SessionArchiver&) = delete;
  SessionArchiver& operator=(const SessionArchiver&) = delete;

  /// Queues `capture` (a path queued twice is archived once).
  void enqueue(std::string capture);
  /// The outcomes since the last call, in order.
  std::vector<Outcome> done();
  /// Queued or in progress.
  std::size_t pending() const;
  /// Blocks until the queue is empty and the worker idle (tests, stop with a deadline elsewhere).
  void drain();

 private:
  explicit SessionArchiver(ArchiveOptions options) : options_(std::move(options)) {}
  JobQueue<std::string>::Record run(std::string& capture);  ///< on the worker

  ArchiveOptions options_;
  std::vector<Outcome> done_;  ///< under the queue's lock
  /// Last: stopped first. On stop the rest of the queue is dropped.
  JobQueue<std::string> queue_{JobQueue<std::string>::AtStop::drop_queued};
};

}  // namespace nightsky
