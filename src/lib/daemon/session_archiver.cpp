#include "nightsky/daemon/session_archiver.hpp"

#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <chrono>
#include <utility>

#include "nightsky/core/errno_text.hpp"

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
  auto started = a->queue_.start([p = a.get()](std::string& capture) { return p->run(capture); },
                                 "the archiver thread", lower_this_thread);
  if (!started) return Unexpected{started.error()};
  return a;
}

SessionArchiver::~SessionArchiver() {
  queue_.stop();  // the archive in progress is finished, the rest dropped
}

void SessionArchiver::enqueue(std::string capture) {
  // A path queued twice is archived once.
  queue_.push(std::move(capture), [](std::string& queued, std::string& c) { return queued == c; });
}

std::vector<SessionArchiver::Outcome> SessionArchiver::done() {
  return queue_.locked([&] { return std::exchange(done_, {}); });
}

std::size_t SessionArchiver::pending() const {
  return queue_.pending();
}

void SessionArchiver::drain() {
  queue_.drain();
}

JobQueue<std::string>::Record SessionArchiver::run(std::string& capture) {
  const auto t0 = std::chrono::steady_clock::now();
  auto r = archive_capture(capture, options_);
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return [this, o = Outcome{std::move(capture), std::move(r), wall_s}]() mutable {
    done_.push_back(std::move(o));
  };
}

}  // namespace nightsky
