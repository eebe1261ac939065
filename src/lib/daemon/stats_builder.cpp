#include "nightsky/daemon/stats_builder.hpp"

#include <sys/eventfd.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <type_traits>
#include <utility>

#include "nightsky/core/errno_text.hpp"
#include "nightsky/core/json_text.hpp"
#include "nightsky/pipeline/stats_json.hpp"
#include "nightsky/stats/stats_snapshot.hpp"

namespace nightsky {

namespace {
constexpr int kNice = 10;

}  // namespace

bool same_counters(const nsp::LinkCounters& a, const nsp::LinkCounters& b) {
  // A struct of integers only: equal bytes, equal values.
  static_assert(std::has_unique_object_representations_v<nsp::LinkCounters>);
  return std::memcmp(&a, &b, sizeof a) == 0;
}

nlohmann::json daemon_stats_document(const PipelineBack& back, const DaemonStatsFacts& f) {
  auto j = back.stats_json();
  j["daemon"] =
      to_json(StatsDaemon{f.reconnects, f.device_losses, f.polls_sent, f.slots_missed, f.session,
                          f.capture_dropped_records, f.capture_write_errors, f.device_open});
  return j;
}

IoResult<std::unique_ptr<StatsBuilder>> StatsBuilder::start() {
  std::unique_ptr<StatsBuilder> b(new StatsBuilder());
  b->notify_.reset(::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC));
  if (!b->notify_) return Unexpected{last_os_error("eventfd for the stats builder")};
  auto started = b->jobs_.start(
      [p = b.get()](Command& c) { return p->work(c); }, "the stats document thread",
      [] {
        // Below the loop's priority: under a burst of `stats` requests
        // this thread can use a whole core, and the loop (one poll per
        // slot) must still get a CPU when it wakes. A failure only
        // costs priority.
        (void)::setpriority(PRIO_PROCESS, static_cast<id_t>(::syscall(SYS_gettid)), kNice);
      });
  if (!started) return Unexpected{started.error()};
  return b;
}

StatsBuilder::~StatsBuilder() {
  jobs_.stop();
}

void StatsBuilder::enqueue(Command c) {
  jobs_.push(std::move(c));
}

void StatsBuilder::hand(Event e) {
  ++generation_;
  if (pending_.empty()) pending_.reserve(kBatch);
  pending_.push_back(std::move(e));
  if (pending_.size() >= kBatch) flush();
}

void StatsBuilder::flush() {
  if (pending_.empty()) return;
  enqueue(std::exchange(pending_, {}));
}

void StatsBuilder::reset(std::unique_ptr<PipelineBack> back) {
  flush();
  ++generation_;
  enqueue(std::move(back));
}

void StatsBuilder::finish() {
  flush();
  ++generation_;
  enqueue(Finish{});
}

void StatsBuilder::request(DaemonStatsFacts facts, const nsp::LinkCounters& link, bool file_text,
                           Done done) {
  flush();
  const std::uint64_t seq = next_seq_++;
  done_.emplace_back(seq, std::move(done));
  enqueue(Build{seq, std::move(facts), link, file_text});
}

void StatsBuilder::query(bool summary, Counted done) {
  flush();
  const std::uint64_t seq = next_seq_++;
  done_.emplace_back(seq, std::move(done));
  enqueue(Query{seq, summary});
}

BackCounts StatsBuilder::query_now(bool summary) {
  BackCounts out;
  query(summary, [&out](const BackCounts& c) { out = c; });
  drain();
  collect();
  return out;
}

void StatsBuilder::wait_below(std::size_t n) {
  jobs_.wait_below(n);
}

void StatsBuilder::collect() {
  std::uint64_t n = 0;
  while (::read(notify_.get(), &n, sizeof n) < 0 && errno == EINTR) {
  }
  std::deque<std::pair<std::uint64_t, Answer>> ready;
  jobs_.locked([&] { ready.swap(ready_); });
  for (auto& [seq, answer] : ready) {
    // The worker answers in queue order, so the oldest callback is this answer's.
    if (done_.empty() || done_.front().first != seq) continue;
    Callback cb = std::move(done_.front().second);
    done_.pop_front();
    if (auto* d = std::get_if<Done>(&cb)) {
      if (*d) (*d)(answer.doc);
    } else if (auto* q = std::get_if<Counted>(&cb)) {
      if (*q) (*q)(answer.counts);
    }
  }
}

void StatsBuilder::drain() {
  flush();
  jobs_.drain();
}

StatsBuilder::Counters StatsBuilder::counters() const {
  return jobs_.locked([&] { return counts_; });
}

std::shared_ptr<const StatsDocument> StatsBuilder::build(const Build& b) {
  if (!back_) return nullptr;  // a request before any session: nothing to say
  const bool same =
      !changed_ && last_ && last_facts_ == b.facts && same_counters(last_link_, b.link);
  if (same && (!b.file_text || !last_->file_text.empty())) return last_;
  auto doc = std::make_shared<StatsDocument>();
  if (same) {
    doc->json = last_->json;  // the same document, now with its stats.json text
    doc->stats_line = last_->stats_line;
  } else {
    back_->set_link(b.link);
    doc->json = daemon_stats_document(*back_, b.facts);
    auto reply = doc->json;
    reply["class"] = "stats";
    doc->stats_line = std::make_shared<const std::string>(json_text(reply));
    jobs_.locked([&] { ++counts_.builds; });
  }
  if (b.file_text) doc->file_text = json_text(doc->json, 2) + "\n";
  changed_ = false;
  last_ = doc;
  last_facts_ = b.facts;
  last_link_ = b.link;
  return doc;
}

BackCounts StatsBuilder::count(const Query& q) const {
  BackCounts c;
  if (!back_) return c;
  c.has_back = true;
  c.accepted = back_->estimator().accepted();
  c.current_segment_accepted = back_->current_estimator().accepted();
  c.clock_steps = back_->clock_steps();
  c.headline_segment = back_->headline_segment();
  if (q.summary) {
    c.summary = back_->summary(Estimator::Scope::without_windows);
    c.verdict = std::string(to_string(night_verdict(*c.summary, *back_).result));
    c.last_decision = back_->last_decision();
    c.current_last_t = back_->current_estimator().summary(Estimator::Scope::without_windows).last_t;
  }
  return c;
}

void StatsBuilder::apply(Command& c) {
  struct Apply {
    StatsBuilder& s;
    void operator()(std::unique_ptr<PipelineBack>& b) { s.back_ = std::move(b); }
    void operator()(Batch& batch) {
      for (Event& e : batch) std::visit(*this, e);
    }
    void operator()(SampleEvent& ev) {
      if (s.back_) s.back_->on_sample(std::move(ev));
    }
    void operator()(Ident& i) {
      if (s.back_) s.back_->on_ident(i.raw);
    }
    void operator()(ClockState& c) {
      if (s.back_) s.back_->on_clock(c);
    }
    void operator()(ClockStep& st) {
      if (s.back_) s.back_->on_clock_step(st.t, st.step_s);
    }
    void operator()(MarkAt& m) {
      if (s.back_) s.back_->on_mark(m.t, m.text);
    }
    void operator()(LinkReset&) {
      if (s.back_) s.back_->on_link_reset();
    }
    void operator()(Finish&) {
      if (s.back_) s.back_->finish();
    }
    void operator()(Build&) {}  // (not commands that change the back: run())
    void operator()(Query&) {}
  };
  std::visit(Apply{*this}, c);
  changed_ = true;
}

JobQueue<StatsBuilder::Command>::Record StatsBuilder::work(Command& c) {
  std::pair<std::uint64_t, Answer> out;
  const bool is_build = std::holds_alternative<Build>(c);
  if (const auto* b = std::get_if<Build>(&c)) {
    out = {b->seq, Answer{build(*b), {}}};
  } else if (const auto* q = std::get_if<Query>(&c)) {
    out = {q->seq, Answer{nullptr, count(*q)}};
  } else {
    apply(c);
    return {};
  }
  // Recorded with the command's end (under the queue's lock), then the loop is woken.
  return [this, is_build, answer = std::move(out)]() mutable {
    if (is_build) ++counts_.requests;
    ready_.push_back(std::move(answer));
    const std::uint64_t one = 1;
    [[maybe_unused]] const ssize_t w = ::write(notify_.get(), &one, sizeof one);
  };
}

}  // namespace nightsky
