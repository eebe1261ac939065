#include "nightsky/daemon/background_writer.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>

#include "nightsky/core/errno_text.hpp"
#include "nightsky/core/safe_output.hpp"
#include "nightsky/core/unique_fd.hpp"
#include "nightsky/daemon/session.hpp"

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
  auto started = w->queue_.start([p = w.get()](Job& job) { return p->run(job); },
                                 "the background writer thread");
  if (!started) return Unexpected{started.error()};
  return w;
}

BackgroundWriter::~BackgroundWriter() {
  queue_.stop();  // the queued work is done first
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
  // Merged: the queue holds one job per path and kind, with the latest content.
  queue_.push(std::move(job), [](Job& queued, Job& j) {
    if (queued.kind != j.kind || queued.path != j.path) return false;
    queued.content = std::move(j.content);
    return true;
  });
}

void BackgroundWriter::drain() {
  queue_.drain();
}

BackgroundWriter::Snapshot BackgroundWriter::snapshot() const {
  return queue_.locked([&] { return counts_; });
}

std::size_t BackgroundWriter::queued() const {
  return queue_.queued();
}

JobQueue<BackgroundWriter::Job>::Record BackgroundWriter::run(Job& job) {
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
  return [this, kind = job.kind, r = std::move(r)] {
    Counters& c = kind == Job::Kind::sync    ? counts_.syncs
                  : kind == Job::Kind::write ? counts_.writes
                                             : counts_.outputs;
    if (r) {
      ++c.done;
      c.last_ok = true;
    } else {
      ++c.failed;
      c.last_ok = false;
      c.last_error = r.error().message;
    }
  };
}

}  // namespace nightsky
