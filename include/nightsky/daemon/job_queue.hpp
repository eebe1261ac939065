// The one queue of nightskyd's worker threads (the background writer, the session archiver, the
// stats builder):
// jobs the loop hands over, done in order by one thread started with every signal blocked
// (worker_thread.hpp), outside the lock; drained, counted and stopped the same way by each.
//
// What a job does and what it reports back is the owner's (its handler); the queue owns the
// thread, the lock, the wake-ups and the stop. The handler does the job outside the lock and
// returns what records its outcome; that runs under the lock in the same step as the job's end,
// so the owner's counters and pending()/drain() change together (once drain() returns, every
// outcome of the jobs queued before it is recorded). The owner reads what it recorded through
// locked().
#pragma once

#include "nightsky/daemon/layer.hpp"

#include <condition_variable>
#include <cstddef>
#include <deque>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <utility>

#include "nightsky/core/io_error.hpp"
#include "nightsky/daemon/worker_thread.hpp"

namespace nightsky {

template <class Job>
class JobQueue {
 public:
  /// What stop() does with the jobs still queued: done first, or dropped (the one being done is
  /// finished either way).
  enum class AtStop { finish_queued, drop_queued };
  /// Records a job's outcome (under the lock).
  using Record = std::function<void()>;
  /// Does a job (outside the lock); returns its Record (may be empty).
  using Handler = std::function<Record(Job&)>;

  explicit JobQueue(AtStop at_stop) : at_stop_(at_stop) {}
  ~JobQueue() { stop(); }
  JobQueue(const JobQueue&) = delete;
  JobQueue& operator=(const JobQueue&) = delete;

  /// Starts the thread: `prologue` once (e.g. lowering its priority), then `handler` on each
  /// job in queue order. `what` names the thread in the error. Once.
  IoResult<void> start(Handler handler, const std::string& what,
                       std::function<void()> prologue = {}) {
    handler_ = std::move(handler);
    auto t = start_worker_thread(
        [this, prologue = std::move(prologue)] {
          if (prologue) prologue();
          run();
        },
        what);
    if (!t) return Unexpected{t.error()};
    thread_ = std::move(t.value());
    return {};
  }

  /// Stops the thread as at_stop says and joins it. Later calls do nothing.
  void stop() {
    {
      std::lock_guard lk(mu_);
      stop_ = true;
      if (at_stop_ == AtStop::drop_queued) queue_.clear();
    }
    work_cv_.notify_all();
    idle_cv_.notify_all();  // a wait_below() of a queue just dropped
    if (thread_.joinable()) thread_.join();
  }

  /// Queues `job`.
  void push(Job job) {
    push(std::move(job), [](Job&, Job&) { return false; });
  }
  /// Queues `job` unless merge(queued, job) takes it into a queued job not yet started (true).
  template <class Merge>
  void push(Job job, Merge merge) {
    {
      std::lock_guard lk(mu_);
      for (Job& q : queue_) {
        if (merge(q, job)) return;
      }
      queue_.push_back(std::move(job));
    }
    work_cv_.notify_one();
  }

  /// Blocks until the queue is empty and no job is being done.
  void drain() {
    std::unique_lock lk(mu_);
    idle_cv_.wait(lk, [&] { return queue_.empty() && !busy_; });
  }

  /// Blocks while `n` jobs or more wait (not counting the one being done): a producer that
  /// must not run ahead of the worker by more than that. One waiter at a time.
  void wait_below(std::size_t n) {
    std::unique_lock lk(mu_);
    if (queue_.size() < n) return;
    room_below_ = n;
    idle_cv_.wait(lk, [&] { return queue_.size() < n; });
    room_below_ = 0;
  }

  std::size_t queued() const {  ///< waiting, not counting the one being done
    std::lock_guard lk(mu_);
    return queue_.size();
  }
  std::size_t pending() const {  ///< waiting or being done
    std::lock_guard lk(mu_);
    return queue_.size() + (busy_ ? 1 : 0);
  }

  /// `f()` with the queue's lock held: reading what the handlers' records wrote.
  template <class F>
  decltype(auto) locked(F&& f) const {
    std::lock_guard lk(mu_);
    return std::forward<F>(f)();
  }

 private:
  void run() {
    for (;;) {
      Job job;
      {
        std::unique_lock lk(mu_);
        work_cv_.wait(lk, [&] { return stop_ || !queue_.empty(); });
        if (queue_.empty()) return;  // stopping, and nothing (more) to do
        job = std::move(queue_.front());
        queue_.pop_front();
        busy_ = true;
      }
      Record record = handler_(job);
      {
        std::lock_guard lk(mu_);
        if (record) record();
        busy_ = false;
        if (queue_.empty() || (room_below_ != 0 && queue_.size() < room_below_))
          idle_cv_.notify_all();
      }
    }
  }

  const AtStop at_stop_;
  Handler handler_;
  mutable std::mutex mu_;
  std::condition_variable work_cv_;  ///< a job was queued, or stop_
  std::condition_variable idle_cv_;  ///< the queue emptied and no job runs, or room_below_
  std::deque<Job> queue_;
  bool busy_ = false;           ///< a job is being done (outside the lock)
  std::size_t room_below_ = 0;  ///< wait_below() waits for the queue to be this short
  bool stop_ = false;
  std::thread thread_;
};

}  // namespace nightsky
