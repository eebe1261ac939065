// The blocking durability calls of nightskyd, off the event loop: fdatasync of
// the capture every daemon.fsync_interval_s and the atomic rewrite of stats.json (write, fsync,
// rename, fsync of the directory) every daemon.stats_interval_s. On a busy or slow disk (an SD
// card, a VM sharing its disk) each of these can block for longer than half a poll period at
// 10-20 Hz (the strace figures are in docs/performance.md): done in the loop, they made poll
// slots be missed at every fsync instant. One worker thread does them instead; the loop hands
// the work over and reads the outcome (counters and the latest error) when it likes.
//
// The capture's write(2) calls stay in the loop (they only reach the page cache, and their order
// is the file's invariant); fdatasync acts on the file, not the descriptor, so syncing another
// descriptor of the same file makes them durable.
//
// The worker touches nothing of the daemon's (only paths and strings it was given) and blocks
// every signal (the loop takes SIGTERM/SIGINT through a signalfd): job_queue.hpp.
#pragma once

#include "nightsky/daemon/layer.hpp"

#include <cstdint>
#include <memory>
#include <string>

#include "nightsky/core/io_error.hpp"
#include "nightsky/daemon/job_queue.hpp"

namespace nightsky {

/// What StatsPublisher needs of the writer: files queued, and the shape of their outcomes. The
/// BackgroundWriter is the one nightskyd uses; a test may keep the files by hand.
class FileJobs {
 public:
  /// Outcomes of one kind of job, cumulative.
  struct Counters {
    std::uint64_t done = 0;    ///< succeeded
    std::uint64_t failed = 0;  ///< failed (last_error says why)
    bool last_ok = true;       ///< the latest job of this kind succeeded (true before any)
    std::string last_error;    ///< message of the latest failure, empty before any
  };
  struct Snapshot {
    Counters syncs;    ///< sync_file
    Counters writes;   ///< write_file
    Counters outputs;  ///< write_output_file
  };
  virtual ~FileJobs() = default;
  /// write_file_atomic(path, content) (session.hpp), off the caller's thread.
  virtual void write_file(std::string path, std::string content) = 0;
  /// write_output(path, content) (core/safe_output.hpp) with permission bits `mode`.
  virtual void write_output_file(std::string path, std::string content, unsigned mode) = 0;
};

class BackgroundWriter final : public FileJobs {
 public:
  /// Starts the worker thread; fails only if the thread cannot be created.
  static IoResult<std::unique_ptr<BackgroundWriter>> start();
  /// Finishes the queued work, then joins the thread.
  ~BackgroundWriter() override;
  BackgroundWriter(const BackgroundWriter&) = delete;
  BackgroundWriter& operator=(const BackgroundWriter&) = delete;

  /// fdatasync of `path` (opened read-only for it). Merged into a queued, not yet started sync of
  /// the same path.
  void sync_file(std::string path);
  /// write_file_atomic(path, content) (session.hpp). Replaces the content of a queued, not yet
  /// started write of the same path: only the latest document matters.
  void write_file(std::string path, std::string content) override;
  /// write_output(path, content) (core/safe_output.hpp: a file outside the state directory, e.g.
  /// the Prometheus textfile) with permission bits `mode`. Merged like write_file.
  void write_output_file(std::string path, std::string content, unsigned mode) override;
  /// Blocks until all work queued before the call is done.
  void drain();
  Snapshot snapshot() const;
  std::size_t queued() const;  ///< jobs waiting (not counting one being done)

 private:
  struct Job {
    enum class Kind { sync, write, output } kind = Kind::sync;
    std::string path;
    std::string content;  ///< write and output only
    unsigned mode = 0;    ///< output only
  };
  BackgroundWriter() = default;
  void enqueue(Job job);
  JobQueue<Job>::Record run(Job& job);  ///< on the worker

  Snapshot counts_;                                            ///< under the queue's lock
  JobQueue<Job> queue_{JobQueue<Job>::AtStop::finish_queued};  ///< last: stopped first
};

}  // namespace nightsky
