#include "nightsky/daemon/session_archiver.hpp"

#include <pthread.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <system_error>
#include <utility>

#include "nightsky/core/errno_text.hpp"
#include "nightsky/daemon/worker_thread.hpp"

namespace nightsky {

namespace {

// ioprio_set(2) has no glibc wrapper; the values are from linux/ioprio.h.
constexpr int kIoprioWhoProcess = 1;
constexpr int kIoprioClassBestEffort = 2;
constexpr int kIoprioLowest = 7;
constexpr int kIoprioClassShift = 13;

/// The calling thread at the lowest priorities: compression must never compete with the event
/// loop for a core, nor its reads and fsyncs with the capture's writes for the disk. Best effort
/// (a failure only costs priority).
void lower_this_thread() {
  const auto tid = static_cast<id_t>(::syscall(SYS_gettid));
  (void)::setpriority(PRIO_PROCESS, tid, 19);
  // Best effort at its lowest level, not the idle class: on a disk that is never idle (another
  // program writing all the time) the idle class can wait forever.
  (void)::syscall(SYS_ioprio_set, kIoprioWhoProcess, static_cast<int>(tid),
                  (kIoprioClassBestEffort << kIoprioClassShift) | kIoprioLowest);
}

}  // namespace

IoResult<std::unique_ptr<SessionArchiver>> SessionArchiver::start(ArchiveOptions options) {
  std::unique_ptr<SessionArchiver> a(new SessionArchiver(std::move(options)));
  auto thread = start_worker_thread([p = a.get()] { p->run(); }, "the archiver thread");
  if (!thread) return Unexpected{thread.error()};
  a->thread_ = std::move(thread.value());
  return a;
}

SessionArchiver::~SessionArchiver() {
  {
    std::lock_guard lk(mu_);
    stop_ = true;
    queue_.clear();
  }
  work_cv_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void SessionArchiver::enqueue(std::string capture) {
  {
    std::lock_guard lk(mu_);
    if (std::find(queue_.begin(), queue_.end(), capture) != queue_.end()) return;
    queue_.push_back(std::move(capture));
  }
  work_cv_.notify_one();
}

std::vector<SessionArchiver::Outcome> SessionArchiver::done() {
  std::lock_guard lk(mu_);
  return std::exchange(done_, {});
}

std::size_t SessionArchiver::pending() const {
  std::lock_guard lk(mu_);
  return queue_.size() + (busy_ ? 1 : 0);
}

void SessionArchiver::drain() {
  std::unique_lock lk(mu_);
  idle_cv_.wait(lk, [&] { return queue_.empty() && !busy_; });
}

void SessionArchiver::run() {
  lower_this_thread();
  for (;;) {
    std::string path;
    {
      std::unique_lock lk(mu_);
      work_cv_.wait(lk, [&] { return stop_ || !queue_.empty(); });
      if (queue_.empty()) return;
      path = std::move(queue_.front());
      queue_.pop_front();
      busy_ = true;
    }
    const auto t0 = std::chrono::steady_clock::now();
    auto r = archive_capture(path, options_);
    const double wall_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    {
      std::lock_guard lk(mu_);
      done_.push_back(Outcome{std::move(path), std::move(r), wall_s});
      busy_ = false;
      if (queue_.empty()) idle_cv_.notify_all();
    }
  }
}

}  // namespace nightsky
