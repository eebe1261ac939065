// JobQueue (job_queue.hpp): the one queue and thread of nightskyd's background writer and
// session archiver.
#include "nightsky/daemon/job_queue.hpp"

#include <pthread.h>
#include <signal.h>

#include <condition_variable>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

namespace nightsky {
namespace {

using Queue = JobQueue<std::string>;

/// Holds the worker inside the job named "hold" until release(): what is queued meanwhile
/// stays queued.
class Gate {
 public:
  void entered() {
    std::unique_lock lk(mu_);
    in_ = true;
    cv_.notify_all();
    cv_.wait(lk, [&] { return open_; });
  }
  void wait_entered() {
    std::unique_lock lk(mu_);
    cv_.wait(lk, [&] { return in_; });
  }
  void release() {
    std::lock_guard lk(mu_);
    open_ = true;
    cv_.notify_all();
  }

 private:
  std::mutex mu_;
  std::condition_variable cv_;
  bool in_ = false, open_ = false;
};

/// A queue whose handler records each job's name (under the queue's lock) and holds at "hold".
struct Recorder {
  explicit Recorder(Queue::AtStop at_stop) : q(at_stop) {
    auto started = q.start(
        [this](std::string& job) -> Queue::Record {
          if (job == "hold") gate.entered();
          return [this, job] { done.push_back(job); };
        },
        "the test worker");
    EXPECT_TRUE(started) << (started ? "" : started.error().message);
  }
  std::vector<std::string> done_now() {
    return q.locked([&] { return done; });
  }
  Gate gate;
  std::vector<std::string> done;  ///< under q's lock
  Queue q;
};

TEST(JobQueue, DoesTheJobsInQueueOrderAndDrainSeesEveryOutcome) {
  Recorder r(Queue::AtStop::finish_queued);
  r.q.push("hold");
  r.gate.wait_entered();
  for (const char* j : {"a", "b", "c"}) r.q.push(j);
  EXPECT_EQ(r.q.queued(), 3U);
  EXPECT_EQ(r.q.pending(), 4U);  // and the one being done
  EXPECT_TRUE(r.done_now().empty());
  r.gate.release();
  r.q.drain();
  EXPECT_EQ(r.done_now(), (std::vector<std::string>{"hold", "a", "b", "c"}));
  EXPECT_EQ(r.q.pending(), 0U);
}

TEST(JobQueue, AMergeTakesAJobIntoAQueuedOneButNeverIntoTheOneRunning) {
  Recorder r(Queue::AtStop::finish_queued);
  r.q.push("hold");
  r.gate.wait_entered();
  const auto same = [](std::string& queued, std::string& j) { return queued == j; };
  r.q.push("hold", same);  // the running "hold" is not queued: this one is
  r.q.push("x", same);
  r.q.push("x", same);
  r.q.push("hold", same);
  EXPECT_EQ(r.q.queued(), 2U);
  r.gate.release();
  r.q.drain();
  EXPECT_EQ(r.done_now(), (std::vector<std::string>{"hold", "hold", "x"}));
}

TEST(JobQueue, WaitBelowBlocksWhileThatManyWaitAndAStopThatDropsThemReleasesIt) {
  Recorder r(Queue::AtStop::drop_queued);
  r.q.wait_below(1);  // nothing waits: at once
  r.q.push("hold");
  r.gate.wait_entered();
  for (const char* j : {"a", "b", "c"}) r.q.push(j);
  {
    std::thread waiter([&] { r.q.wait_below(2); });  // until "b" is taken
    r.gate.release();
    waiter.join();
    const auto done = r.done_now();
    ASSERT_GE(done.size(), 2u);
    EXPECT_EQ(done[0], "hold");
    EXPECT_EQ(done[1], "a");
    r.q.drain();
  }
  Recorder s(Queue::AtStop::drop_queued);
  s.q.push("hold");
  s.gate.wait_entered();
  s.q.push("a");
  s.q.push("b");
  std::thread waiter([&] { s.q.wait_below(1); });
  std::thread stopper([&] { s.q.stop(); });
  waiter.join();  // released by the stop's drop while "hold" is still being done
  EXPECT_EQ(s.q.queued(), 0u);
  s.gate.release();
  stopper.join();
  EXPECT_EQ(s.done_now(), std::vector<std::string>{"hold"});
}

TEST(JobQueue, StopFinishesTheQueuedJobsOrDropsThem) {
  for (const auto at_stop : {Queue::AtStop::finish_queued, Queue::AtStop::drop_queued}) {
    Recorder r(at_stop);
    r.q.push("hold");
    r.gate.wait_entered();
    r.q.push("a");
    r.q.push("b");
    std::thread stopper([&] { r.q.stop(); });
    if (at_stop == Queue::AtStop::drop_queued) {
      // The stop has dropped the queue before it waits for the job being done.
      while (r.q.queued() != 0) std::this_thread::yield();
    }
    r.gate.release();
    stopper.join();
    const std::vector<std::string> want = at_stop == Queue::AtStop::finish_queued
                                              ? std::vector<std::string>{"hold", "a", "b"}
                                              : std::vector<std::string>{"hold"};
    EXPECT_EQ(r.done_now(), want);
    r.q.push("after");  // queued after the stop: never done
    r.q.stop();
    EXPECT_EQ(r.done_now(), want);
  }
}

TEST(JobQueue, TheWorkerBlocksEverySignalAndRunsItsPrologueFirst) {
  Queue q(Queue::AtStop::finish_queued);
  std::vector<std::string> seen;
  bool all_blocked = false;
  auto started = q.start(
      [&](std::string& job) -> Queue::Record {
        seen.push_back(job);
        return {};
      },
      "the test worker",
      [&] {
        seen.push_back("prologue");
        sigset_t mask;
        ::pthread_sigmask(SIG_SETMASK, nullptr, &mask);
        all_blocked = ::sigismember(&mask, SIGTERM) == 1 && ::sigismember(&mask, SIGINT) == 1 &&
                      ::sigismember(&mask, SIGHUP) == 1;
      });
  ASSERT_TRUE(started);
  q.push("a");
  q.drain();
  q.stop();  // joined: what the worker wrote is visible
  EXPECT_EQ(seen, (std::vector<std::string>{"prologue", "a"}));
  EXPECT_TRUE(all_blocked);
  // The caller's own mask is as it was.
  sigset_t mine;
  ::pthread_sigmask(SIG_SETMASK, nullptr, &mine);
  EXPECT_EQ(::sigismember(&mine, SIGTERM), 0);
}

}  // namespace
}  // namespace nightsky
