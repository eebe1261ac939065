// nightskyd's back, off the event loop: the stats builder's worker owns the session's
// PipelineBack (pipeline_back.hpp: the estimators, the counters, the stats document). The loop
// owns the only front (pipeline_front.hpp: the only LinkTracker, the only decode): it hands the
// worker the front's typed events (events(): a FrontSink that queues them, O(1) each, in
// batches of up to kBatch, flushed before any other command), the session resets (a new back)
// and finish(), in record order. A request carries what the loop
// knows at that instant (DaemonStatsFacts, and the front's link counters) and is queued behind
// the events handed over before it, so its answer is the back's state after exactly those
// events: the document the loop would have built then, to the bit (the back never reads a
// clock). Documents (request) and the back's counts (query: status, watch, the log lines) come
// back through an eventfd the loop watches, in request order; a document request at the same
// state as the previous one (no event since, the same facts) reuses its document.
//
// The document is the estimator's full summary (both rolling windows: exact two-pass figures
// over every sample they hold, so its cost grows with the window's samples, i.e. with the
// rate); built in the loop, one build at 20 Hz would take most of the half period a poll slot
// may be late before it is missed (request_engine.hpp). Figures: docs/performance.md.
//
// The worker touches nothing of the daemon's (only what it was handed), blocks every signal
// (worker_thread.hpp) and runs at nice 10, below the loop.
#pragma once

#include "nightsky/daemon/layer.hpp"

#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <string>
#include <variant>
#include <vector>

#include <nlohmann/json.hpp>

#include "nightsky/core/io_error.hpp"
#include "nightsky/core/unique_fd.hpp"
#include "nightsky/daemon/job_queue.hpp"
#include "nightsky/pipeline/pipeline_back.hpp"
#include "nightsky/pipeline/pipeline_front.hpp"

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

/// The daemon's stats document: back.stats_json() and the "daemon" block.
nlohmann::json daemon_stats_document(const PipelineBack& back, const DaemonStatsFacts& facts);

/// The same link counters (the front's, as a request carries them).
bool same_counters(const nsp::LinkCounters& a, const nsp::LinkCounters& b);

/// What the loop's replies read from the back (status, watch, the log lines), taken on the
/// worker in queue order (StatsBuilder::query).
struct BackCounts {
  bool has_back = false;       ///< false: no session yet (the rest is empty)
  std::uint64_t accepted = 0;  ///< the headline segment's
  std::uint64_t current_segment_accepted = 0;
  std::uint64_t clock_steps = 0;
  std::size_t headline_segment = 0;
  /// With `summary` asked: the headline summary without windows (watch), its verdict, the last
  /// decision, and the current segment's last sample (a resume's night boundary).
  std::optional<EstimatorSummary> summary;
  std::string verdict;
  std::optional<LastDecision> last_decision;
  std::optional<UtcNs> current_last_t;
};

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
  using Counted = std::function<void(const BackCounts&)>;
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

  /// The back of a new session (nothing fed yet). It is the worker's from now on.
  void reset(std::unique_ptr<PipelineBack> back);
  /// The front's events for the back, queued in the order they come (the loop's front sink).
  FrontSink& events() { return events_; }
  void finish();  ///< PipelineBack::finish on the back
  /// The document of the state after everything handed over so far, with `facts` and the
  /// front's `link` counters of now. `done` runs in collect(), after the Done of every earlier
  /// request. file_text: also serialise it as stats.json.
  void request(DaemonStatsFacts facts, const nsp::LinkCounters& link, bool file_text, Done done);
  /// The back's counts after everything handed over so far (`summary`: with the summary
  /// without windows, for watch); `done` runs in collect(), in request order.
  void query(bool summary, Counted done);
  /// query() answered now: drain() and collect() (start-up and stop only: it blocks the loop).
  BackCounts query_now(bool summary);
  /// Runs the Done of the documents built so far, in request order. Loop thread only.
  void collect();
  /// Blocks until every request made so far is built (then collect() runs all their Done).
  void drain();
  /// Blocks while more than `n` commands wait (a resume's bulk feed: the queue stays bounded).
  void wait_below(std::size_t n);

  /// Commands handed over (reset, events, finish): with the facts, the state a request is of.
  std::uint64_t generation() const { return generation_; }
  std::size_t outstanding() const { return done_.size(); }  ///< requests not yet collected
  Counters counters() const;

 private:
  struct Build {
    std::uint64_t seq = 0;
    DaemonStatsFacts facts;
    nsp::LinkCounters link;
    bool file_text = false;
  };
  struct Query {
    std::uint64_t seq = 0;
    bool summary = false;
  };
  struct Finish {};
  struct Ident {
    std::string raw;
  };
  struct ClockStep {
    UtcNs t;
    double step_s = 0.0;
  };
  struct MarkAt {
    UtcNs t;
    std::string text;
  };
  struct LinkReset {};
  using Event = std::variant<SampleEvent, Ident, ClockState, ClockStep, MarkAt, LinkReset>;
  /// Events handed over together (one lock and one wake-up for up to kBatch of them).
  using Batch = std::vector<Event>;
  static constexpr std::size_t kBatch = 256;
  using Command = std::variant<std::unique_ptr<PipelineBack>, Batch, Finish, Build, Query>;
  /// The loop's FrontSink: each event becomes a command.
  struct Events final : FrontSink {
    StatsBuilder* b = nullptr;
    void on_sample(SampleEvent&& ev) override { b->hand(std::move(ev)); }
    void on_ident(const std::string& raw) override { b->hand(Ident{raw}); }
    void on_clock(const ClockState& c) override { b->hand(c); }
    void on_clock_step(UtcNs t, double step_s) override { b->hand(ClockStep{t, step_s}); }
    void on_mark(UtcNs t, const std::string& text) override { b->hand(MarkAt{t, text}); }
    void on_link_reset() override { b->hand(LinkReset{}); }
  };
  /// A document or the counts, for the request of that number.
  struct Answer {
    std::shared_ptr<const StatsDocument> doc;
    BackCounts counts;
  };
  using Callback = std::variant<Done, Counted>;

  StatsBuilder() { events_.b = this; }
  void hand(Event e);  ///< an event for the back (generation_ + 1), batched
  void flush();        ///< the batched events, queued (before any other command)
  void enqueue(Command c);
  /// Worker: one command; a Build's or a Query's answer is recorded (ready_, the eventfd).
  JobQueue<Command>::Record work(Command& c);
  void apply(Command& c);  ///< worker: events, reset or finish on the back
  std::shared_ptr<const StatsDocument> build(const Build& b);
  BackCounts count(const Query& q) const;

  // Loop side.
  Events events_;
  Batch pending_;  ///< events not yet queued
  std::uint64_t generation_ = 0;
  std::uint64_t next_seq_ = 0;
  std::deque<std::pair<std::uint64_t, Callback>> done_;  ///< waiting for their answer

  UniqueFd notify_;  ///< eventfd
  // Under jobs_'s lock (its records write them, the loop reads them through locked()).
  std::deque<std::pair<std::uint64_t, Answer>> ready_;
  Counters counts_;

  // Worker side (only the worker touches these once started).
  std::unique_ptr<PipelineBack> back_;
  bool changed_ = true;  ///< a command changed the back since the last build
  std::shared_ptr<const StatsDocument> last_;
  DaemonStatsFacts last_facts_;
  nsp::LinkCounters last_link_;

  /// The commands and the worker thread; last, so it stops before the members it uses go.
  /// At stop, what is queued is abandoned: the daemon is going.
  JobQueue<Command> jobs_{JobQueue<Command>::AtStop::drop_queued};
};

}  // namespace nightsky
