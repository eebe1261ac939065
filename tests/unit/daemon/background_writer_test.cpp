// BackgroundWriter (background_writer.hpp): nightskyd's fdatasync and stats.json writes, done by
// one worker thread so a slow disk cannot hold up the event loop.
#include "nightsky/daemon/background_writer.hpp"

#include <fcntl.h>
#include <pthread.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <set>
#include <sstream>
#include <thread>

#include <gtest/gtest.h>

#include "support/temp_files.hpp"

namespace nightsky {
namespace {

using test::read_file;
using test::TempDir;

namespace fs = std::filesystem;
using namespace std::chrono_literals;

std::unique_ptr<BackgroundWriter> started() {
  auto w = BackgroundWriter::start();
  EXPECT_TRUE(w) << (w ? "" : w.error().message);
  return w ? std::move(w.value()) : nullptr;
}

/// Holds the worker: a sync of a FIFO blocks in open(O_RDONLY) until someone opens it for
/// writing, so jobs queued meanwhile stay queued.
struct Gate {
  std::string path;
  explicit Gate(const std::string& dir) : path(dir + "/gate") { ::mkfifo(path.c_str(), 0600); }
  void open_it() {
    // The worker is (or will be) blocked opening the read end; this open completes both.
    const int fd = ::open(path.c_str(), O_WRONLY | O_CLOEXEC);
    if (fd >= 0) ::close(fd);
  }
};

bool wait_for(const std::function<bool()>& pred, std::chrono::milliseconds timeout = 5s) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < end) {
    if (pred()) return true;
    std::this_thread::sleep_for(1ms);
  }
  return pred();
}

TEST(BackgroundWriter, WritesAFileAtomicallyAndCountsIt) {
  TempDir tmp("nightsky-bgw");
  auto w = started();
  ASSERT_TRUE(w);
  const std::string path = tmp.path + "/stats.json";
  w->write_file(path, "{\"a\": 1}\n");
  w->drain();
  EXPECT_EQ(read_file(path), "{\"a\": 1}\n");
  EXPECT_FALSE(fs::exists(path + ".tmp"));
  const auto s = w->snapshot();
  EXPECT_EQ(s.writes.done, 1u);
  EXPECT_EQ(s.writes.failed, 0u);
  EXPECT_TRUE(s.writes.last_ok);
  EXPECT_EQ(s.syncs.done, 0u);
}

TEST(BackgroundWriter, SyncsAFileByPath) {
  TempDir tmp("nightsky-bgw");
  auto w = started();
  ASSERT_TRUE(w);
  const std::string path = tmp.path + "/capture";
  {
    std::ofstream f(path);
    f << "# nightsky-capture 1\n";
  }
  w->sync_file(path);
  w->sync_file(tmp.path + "/missing");
  w->drain();
  const auto s = w->snapshot();
  EXPECT_EQ(s.syncs.done, 1u);
  EXPECT_EQ(s.syncs.failed, 1u);
  EXPECT_FALSE(s.syncs.last_ok);
  EXPECT_NE(s.syncs.last_error.find(tmp.path + "/missing"), std::string::npos)
      << s.syncs.last_error;
  EXPECT_NE(s.syncs.last_error.find("ENOENT"), std::string::npos) << s.syncs.last_error;
}

TEST(BackgroundWriter, QueuedWritesOfOnePathAreMergedIntoTheLatest) {
  TempDir tmp("nightsky-bgw");
  Gate gate(tmp.path);
  auto w = started();
  ASSERT_TRUE(w);
  w->sync_file(gate.path);                                  // the worker blocks on the FIFO
  ASSERT_TRUE(wait_for([&] { return w->queued() == 0; }));  // ... having taken the job
  const std::string a = tmp.path + "/a.json", b = tmp.path + "/b.json";
  w->write_file(a, "1");
  w->write_file(b, "b");
  w->write_file(a, "2");
  w->write_file(a, "3");
  w->sync_file(a);
  w->sync_file(a);
  EXPECT_EQ(w->queued(), 3u);  // a (content "3"), b, one sync of a
  gate.open_it();
  w->drain();
  EXPECT_EQ(read_file(a), "3");
  EXPECT_EQ(read_file(b), "b");
  const auto s = w->snapshot();
  EXPECT_EQ(s.writes.done, 2u);
  EXPECT_EQ(s.syncs.done, 2u);  // the gate (a FIFO has nothing to sync: not an error) and a
  EXPECT_EQ(s.syncs.failed, 0u);
}

TEST(BackgroundWriter, DrainWaitsForTheJobBeingDone) {
  TempDir tmp("nightsky-bgw");
  Gate gate(tmp.path);
  auto w = started();
  ASSERT_TRUE(w);
  w->sync_file(gate.path);
  ASSERT_TRUE(wait_for([&] { return w->queued() == 0; }));  // taken, and blocked on the gate
  std::atomic<bool> drained{false};
  std::thread drainer([&] {
    w->drain();
    drained = true;
  });
  std::this_thread::sleep_for(100ms);
  EXPECT_FALSE(drained);  // the queue is empty, but a job is still running
  gate.open_it();
  drainer.join();
  EXPECT_TRUE(drained);
  EXPECT_EQ(w->snapshot().syncs.done, 1u);
}

TEST(BackgroundWriter, AFailureIsCountedAndTheNextSuccessClearsLastOk) {
  TempDir tmp("nightsky-bgw");
  auto w = started();
  ASSERT_TRUE(w);
  const std::string bad = tmp.path + "/missing/stats.json";
  w->write_file(bad, "x");
  w->drain();
  auto s = w->snapshot();
  EXPECT_EQ(s.writes.failed, 1u);
  EXPECT_FALSE(s.writes.last_ok);
  EXPECT_NE(s.writes.last_error.find(bad + ".tmp"), std::string::npos) << s.writes.last_error;
  w->write_file(tmp.path + "/stats.json", "y");
  w->drain();
  s = w->snapshot();
  EXPECT_EQ(s.writes.done, 1u);
  EXPECT_EQ(s.writes.failed, 1u);
  EXPECT_TRUE(s.writes.last_ok);
  EXPECT_NE(s.writes.last_error.find(bad), std::string::npos);  // kept for the record
}

TEST(BackgroundWriter, TheDestructorFinishesQueuedWork) {
  TempDir tmp("nightsky-bgw");
  Gate gate(tmp.path);
  auto w = started();
  ASSERT_TRUE(w);
  w->sync_file(gate.path);
  ASSERT_TRUE(wait_for([&] { return w->queued() == 0; }));
  w->write_file(tmp.path + "/last.json", "final");
  std::thread opener([&] {
    std::this_thread::sleep_for(50ms);
    gate.open_it();
  });
  w.reset();  // waits for the gate, then writes last.json, then joins
  opener.join();
  EXPECT_EQ(read_file(tmp.path + "/last.json"), "final");
}

TEST(BackgroundWriter, TheWorkerThreadBlocksEverySignal) {
  // SIGTERM delivered to a thread that does not block it would kill the daemon (the loop takes
  // it through a signalfd, with the signal blocked in its own thread only).
  std::set<std::string> before;
  for (const auto& e : fs::directory_iterator("/proc/self/task")) {
    before.insert(e.path().filename().string());
  }
  TempDir tmp("nightsky-bgw");
  auto w = started();
  ASSERT_TRUE(w);
  // Let the worker run a job first: while a new thread starts, glibc keeps every signal blocked
  // in it until it installs the inherited mask, so an early look would always pass.
  w->write_file(tmp.path + "/x", "x");
  w->drain();
  std::string worker;
  for (const auto& e : fs::directory_iterator("/proc/self/task")) {
    if (!before.count(e.path().filename().string())) worker = e.path().filename().string();
  }
  ASSERT_FALSE(worker.empty());
  std::ifstream f("/proc/self/task/" + worker + "/status");
  std::string line, sigblk;
  while (std::getline(f, line)) {
    if (line.rfind("SigBlk:", 0) == 0) sigblk = line.substr(7);
  }
  const unsigned long long mask = std::stoull(sigblk, nullptr, 16);
  for (int sig : {SIGTERM, SIGINT, SIGHUP, SIGPIPE, SIGUSR1, SIGCHLD}) {
    EXPECT_TRUE(mask & (1ULL << (sig - 1))) << "signal " << sig << " not blocked: " << sigblk;
  }
  // The starting thread's own mask is left as it was (checked in a thread of our own, whose
  // mask we set, so that nothing earlier in this process matters).
  bool restored = false;
  std::thread starter([&] {
    sigset_t none, after;
    ::sigemptyset(&none);
    ::pthread_sigmask(SIG_SETMASK, &none, nullptr);
    auto other = BackgroundWriter::start();
    ::pthread_sigmask(SIG_SETMASK, nullptr, &after);
    restored = other && ::sigisemptyset(&after) == 1;
  });
  starter.join();
  EXPECT_TRUE(restored);
}

}  // namespace
}  // namespace nightsky
