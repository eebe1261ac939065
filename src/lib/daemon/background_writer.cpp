#include "nightsky/daemon/background_writer.hpp"

#include <fcntl.h>
#include <pthread.h>
#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <system_error>

#include "nightsky/core/errno_text.hpp"
#include "nightsky/core/safe_output.hpp"
#include "nightsky/core/unique_fd.hpp"
#include "nightsky/daemon/session.hpp"
#include "nightsky/daemon/worker_thread.hpp"

namespace nightsky {

namespace {

IoResult<void> sync_path(const std::string& path) {
  UniqueFd fd(::open(path.c_str(), O_RDONLY | O_CLOEXEC));
  if (!fd) return Unexpected{last_os_error("cannot open ", path, " to sync it")};
  if (::fdatasync(fd.get()) != 0 && errno != EINVAL && errno != EROFS) {
    // EINVAL/EROFS: the target (a pipe, a character device) has nothing to sync, as in
    // CaptureWriter::sync.
    return Unexpected{last_os_error("cannot fdatasync ", path)};
  }
  return {};
}

}  // namespace

IoResult<std::unique_ptr<BackgroundWriter>> BackgroundWriter::start() {
  std::unique_ptr<BackgroundWriter> w(new BackgroundWriter());
  auto thread = start_worker_thread([p = w.get()] { p->run(); }, "the background writer thread");
  if (!thread) return Unexpected{thread.error()};
  w->thread_ = std::move(thread.value());
  return w;
}

BackgroundWriter::~BackgroundWriter() {
  {
    std::lock_guard lk(mu_);
    stop_ = true;
  }
  work_cv_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void BackgroundWriter::sync_file(std::string path) {
  enqueue(Job{Job::Kind::sync, std::move(path), {}});
}

void BackgroundWriter::write_file(std::string path, std::string content) {
  enqueue(Job{Job::Kind::write, std::move(path), std::move(content)});
}

void BackgroundWriter::write_output_file(std::string path, std::string content, unsigned mode) {
  enqueue(Job{Job::Kind::output, std::move(path), std::move(content), mode});
}

void BackgroundWriter::enqueue(Job job) {
  {
    std::lock_guard lk(mu_);
    for (auto& q : queue_) {
      if (q.kind == job.kind && q.path == job.path) {
        q.content = std::move(job.content);  // merged: the queue holds one job per path and kind
        return;
      }
    }
    queue_.push_back(std::move(job));
  }
  work_cv_.notify_one();
}

void BackgroundWriter::drain() {
  std::unique_lock lk(mu_);
  idle_cv_.wait(lk, [&] { return queue_.empty() && !busy_; });
}

BackgroundWriter::Snapshot BackgroundWriter::snapshot() const {
  std::lock_guard lk(mu_);
  return counts_;
}

std::size_t BackgroundWriter::queued() const {
  std::lock_guard lk(mu_);
  return queue_.size();
}

void BackgroundWriter::run() {
  for (;;) {
    Job job;
    {
      std::unique_lock lk(mu_);
      work_cv_.wait(lk, [&] { return stop_ || !queue_.empty(); });
      if (queue_.empty()) return;  // stopping, and everything queued is done
      job = std::move(queue_.front());
      queue_.pop_front();
      busy_ = true;
    }
    IoResult<void> r;
    switch (job.kind) {
      case Job::Kind::sync:
        r = sync_path(job.path);
        break;
      case Job::Kind::write:
        r = write_file_atomic(job.path, job.content);
        break;
      case Job::Kind::output:
        r = write_output(job.path, job.content, OutputOptions{job.mode});
        break;
    }
    {
      std::lock_guard lk(mu_);
      Counters& c = job.kind == Job::Kind::sync    ? counts_.syncs
                    : job.kind == Job::Kind::write ? counts_.writes
                                                   : counts_.outputs;
      if (r) {
        ++c.done;
        c.last_ok = true;
      } else {
        ++c.failed;
        c.last_ok = false;
        c.last_error = r.error().message;
      }
      busy_ = false;
      if (queue_.empty()) idle_cv_.notify_all();
    }
  }
}

}  // namespace nightsky
