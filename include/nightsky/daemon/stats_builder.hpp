// nightskyd's stats document, built off the event loop. The document is the estimator's full
// summary (both rolling windows: exact two-pass figures over every sample they hold, so its cost
// grows with the window's samples, i.e. with the rate; docs/performance.md) plus the pipeline's
// counters and the daemon's own block. Built in the loop, one build at 20 Hz takes most of the
// half period a poll slot may be late before it is missed (request_engine.hpp).
//
// A worker thread keeps a replica of the daemon's Pipeline: the loop hands it every record it
// feeds its own pipeline (a copy of the record: O(1) per record, whatever the night's length),
// the same session resets and finish() calls, in the same order. Replay is deterministic (the
// pipeline never reads a clock), so after the same records the replica's document is the
// loop's, to the bit. A request carries the daemon's counters taken in the loop at the request
// (DaemonStatsFacts) and is queued behind the records fed before it: its document is the one
// the loop would have built at that instant. Documents come back through an eventfd the loop
// watches, in request order; a request at the same state as the previous one (no record fed
// since, the same facts) reuses its document.
//
// Copying the estimator instead would cost the loop a copy of its frame grids and the window's
// samples per document (nightsky-bench-stats; docs/performance.md), and the copy grows with the
// window.
//
// The worker touches nothing of the daemon's (only what it was handed), blocks every signal
// (worker_thread.hpp) and runs at nice 10, below the loop.
#pragma once

#include "nightsky/daemon/layer.hpp"

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <variant>

#include <nlohmann/json.hpp>

#include "nightsky/capture/capture_record.hpp"
#include "nightsky/core/io_error.hpp"
#include "nightsky/core/unique_fd.hpp"
#include "nightsky/pipeline/pipeline.hpp"

namespace nightsky {

/// The stats document's "daemon" block (stats-json-extensions.md), taken in the loop.
struct DaemonStatsFacts {
  std::uint64_t reconnects = 0;
  std::uint64_t device_losses = 0;
  std::uint64_t polls_sent = 0;
  std::uint64_t slots_missed = 0;
  std::string session;
  std::uint64_t capture_dropped_records = 0;
  std::uint64_t capture_write_errors = 0;
  bool device_open = false;
  bool operator==(const DaemonStatsFacts&) const = default;
};

/// The daemon's stats document: p.stats_json() and the "daemon" block. The one definition, for
/// the loop's synchronous build and the worker's.
nlohmann::json daemon_stats_document(const Pipeline& p, const DaemonStatsFacts& facts);

/// One built document and its serialisations, shared by every request answered with it.
struct StatsDocument {
  nlohmann::json json;  ///< the document, without "class"
  /// The `stats` reply: the document with "class": "stats", compact, as ControlServer writes a
  /// reply (invalid UTF-8 replaced), without the newline.
  std::shared_ptr<const std::string> stats_line;
  std::string file_text;  ///< json_text(json, 2) + "\n" (stats.json), when asked for
};

class StatsBuilder {
 public:
  using Done = std::function<void(const std::shared_ptr<const StatsDocument>&)>;
  struct Counters {
    std::uint64_t requests = 0;
    std::uint64_t builds = 0;  ///< documents built (requests - builds reused one)
  };

  /// Starts the worker thread (with every signal blocked); fails only if it cannot be created.
  static IoResult<std::unique_ptr<StatsBuilder>> start();
  /// Stops the worker after the command it is doing (a build in flight is finished and thrown
  /// away) and joins it; the Done of requests not yet collected are never called.
  ~StatsBuilder();
  StatsBuilder(const StatsBuilder&) = delete;
  StatsBuilder& operator=(const StatsBuilder&) = delete;

  /// Readable when documents are ready: the loop then calls collect().
  int notify_fd() const { return notify_.get(); }

  /// The replica for a new session: a fresh pipeline, or one already fed (a resumed capture
  /// replayed into it by the loop). It is the worker's from now on.
  void reset(std::unique_ptr<Pipeline> replica);
  void feed(CaptureRecord rec);  ///< Pipeline::on_record on the replica
  void finish();                 ///< Pipeline::finish on the replica
  /// The document of the state after everything handed over so far, with `facts`. `done` runs
  /// in collect(), after the Done of every earlier request. file_text: also serialise it as
  /// stats.json.
  void request(DaemonStatsFacts facts, bool file_text, Done done);
  /// Runs the Done of the documents built so far, in request order. Loop thread only.
  void collect();
  /// Blocks until every request made so far is built (then collect() runs all their Done).
  void drain();

  /// Commands handed over (reset, feed, finish): with the facts, the state a request is of.
  std::uint64_t generation() const { return generation_; }
  std::size_t outstanding() const { return done_.size(); }  ///< requests not yet collected
  Counters counters() const;

 private:
  struct Build {
    std::uint64_t seq = 0;
    DaemonStatsFacts facts;
    bool file_text = false;
  };
  struct Finish {};
  using Command = std::variant<std::unique_ptr<Pipeline>, CaptureRecord, Finish, Build>;

  StatsBuilder() = default;
  void enqueue(Command c);
  void run();
  std::shared_ptr<const StatsDocument> build(const Build& b);

  // Loop side.
  std::uint64_t generation_ = 0;
  std::uint64_t next_seq_ = 0;
  std::deque<std::pair<std::uint64_t, Done>> done_;  ///< waiting for their document

  UniqueFd notify_;  ///< eventfd
  mutable std::mutex mu_;
  std::condition_variable work_cv_;  ///< a command was queued, or stop_
  std::condition_variable idle_cv_;  ///< the queue emptied and no command runs
  std::deque<Command> queue_;
  std::deque<std::pair<std::uint64_t, std::shared_ptr<const StatsDocument>>> ready_;
  bool busy_ = false;
  bool stop_ = false;
  Counters counts_;

  // Worker side (only the worker touches these once started).
  std::unique_ptr<Pipeline> replica_;
  bool changed_ = true;  ///< a command changed the replica since the last build
  std::shared_ptr<const StatsDocument> last_;
  DaemonStatsFacts last_facts_;

  std::thread thread_;
};

}  // namespace nightsky
