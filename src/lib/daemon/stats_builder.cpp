#include "nightsky/daemon/stats_builder.hpp"

#include <sys/eventfd.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <cerrno>

#include "nightsky/core/errno_text.hpp"
#include "nightsky/core/json_text.hpp"
#include "nightsky/daemon/worker_thread.hpp"

namespace nightsky {

namespace {
constexpr int kNice = 10;
}  // namespace

nlohmann::json daemon_stats_document(const Pipeline& p, const DaemonStatsFacts& f) {
  auto j = p.stats_json();
  j["daemon"] = {
      {"reconnects", f.reconnects}, {"device_losses", f.device_losses},
      {"polls_sent", f.polls_sent}, {"slots_missed", f.slots_missed},
      {"session", f.session},       {"capture_dropped_records", f.capture_dropped_records}};
  j["daemon"]["capture_write_errors"] = f.capture_write_errors;
  j["daemon"]["device_open"] = f.device_open;
  return j;
}

IoResult<std::unique_ptr<StatsBuilder>> StatsBuilder::start() {
  std::unique_ptr<StatsBuilder> b(new StatsBuilder());
  b->notify_.reset(::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC));
  if (!b->notify_) return Unexpected{last_os_error("eventfd for the stats builder")};
  auto thread = start_worker_thread([p = b.get()] { p->run(); }, "the stats document thread");
  if (!thread) return Unexpected{thread.error()};
  b->thread_ = std::move(thread.value());
  return b;
}

StatsBuilder::~StatsBuilder() {
  {
    std::lock_guard lk(mu_);
    stop_ = true;
  }
  work_cv_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void StatsBuilder::enqueue(Command c) {
  {
    std::lock_guard lk(mu_);
    queue_.push_back(std::move(c));
  }
  work_cv_.notify_one();
}

void StatsBuilder::reset(std::unique_ptr<Pipeline> replica) {
  ++generation_;
  enqueue(std::move(replica));
}

void StatsBuilder::feed(CaptureRecord rec) {
  ++generation_;
  enqueue(std::move(rec));
}

void StatsBuilder::finish() {
  ++generation_;
  enqueue(Finish{});
}

void StatsBuilder::request(DaemonStatsFacts facts, bool file_text, Done done) {
  const std::uint64_t seq = next_seq_++;
  done_.emplace_back(seq, std::move(done));
  enqueue(Build{seq, std::move(facts), file_text});
}

void StatsBuilder::collect() {
  std::uint64_t n = 0;
  while (::read(notify_.get(), &n, sizeof n) < 0 && errno == EINTR) {
  }
  std::deque<std::pair<std::uint64_t, std::shared_ptr<const StatsDocument>>> ready;
  {
    std::lock_guard lk(mu_);
    ready.swap(ready_);
  }
  for (auto& [seq, doc] : ready) {
    // The worker answers in queue order, so the oldest callback is this document's.
    if (done_.empty() || done_.front().first != seq) continue;
    Done done = std::move(done_.front().second);
    done_.pop_front();
    if (done) done(doc);
  }
}

void StatsBuilder::drain() {
  std::unique_lock lk(mu_);
  idle_cv_.wait(lk, [&] { return queue_.empty() && !busy_; });
}

StatsBuilder::Counters StatsBuilder::counters() const {
  std::lock_guard lk(mu_);
  return counts_;
}

std::shared_ptr<const StatsDocument> StatsBuilder::build(const Build& b) {
  if (!replica_) return nullptr;  // a request before any session: nothing to say
  if (!changed_ && last_ && last_facts_ == b.facts && (!b.file_text || !last_->file_text.empty()))
    return last_;
  auto doc = std::make_shared<StatsDocument>();
  if (!changed_ && last_ && last_facts_ == b.facts) {
    doc->json = last_->json;  // the same document, now with its stats.json text
    doc->stats_line = last_->stats_line;
  } else {
    doc->json = daemon_stats_document(*replica_, b.facts);
    auto reply = doc->json;
    reply["class"] = "stats";
    doc->stats_line = std::make_shared<const std::string>(json_text(reply));
    std::lock_guard lk(mu_);
    ++counts_.builds;
  }
  if (b.file_text) doc->file_text = json_text(doc->json, 2) + "\n";
  changed_ = false;
  last_ = doc;
  last_facts_ = b.facts;
  return doc;
}

void StatsBuilder::run() {
  // Below the loop's priority: under a burst of `stats` requests this thread can use a whole
  // core, and the loop (one poll per slot) must still get a CPU when it wakes. A failure only
  // costs priority.
  (void)::setpriority(PRIO_PROCESS, static_cast<id_t>(::syscall(SYS_gettid)), kNice);
  for (;;) {
    Command c;
    {
      std::unique_lock lk(mu_);
      work_cv_.wait(lk, [&] { return stop_ || !queue_.empty(); });
      if (stop_) return;  // what is queued is abandoned: the daemon is going
      c = std::move(queue_.front());
      queue_.pop_front();
      busy_ = true;
    }
    std::optional<std::pair<std::uint64_t, std::shared_ptr<const StatsDocument>>> out;
    if (auto* p = std::get_if<std::unique_ptr<Pipeline>>(&c)) {
      replica_ = std::move(*p);
      changed_ = true;
    } else if (auto* r = std::get_if<CaptureRecord>(&c)) {
      if (replica_) replica_->on_record(*r);
      changed_ = true;
    } else if (std::holds_alternative<Finish>(c)) {
      if (replica_) replica_->finish();
      changed_ = true;
    } else {
      const Build& b = std::get<Build>(c);
      out.emplace(b.seq, build(b));
    }
    {
      std::lock_guard lk(mu_);
      if (out) {
        ++counts_.requests;
        ready_.push_back(std::move(*out));
      }
      busy_ = false;
      if (queue_.empty()) idle_cv_.notify_all();
    }
    if (out) {
      const std::uint64_t one = 1;
      [[maybe_unused]] const ssize_t w = ::write(notify_.get(), &one, sizeof one);
    }
  }
}

}  // namespace nightsky
