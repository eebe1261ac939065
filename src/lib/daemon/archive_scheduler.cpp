#include "nightsky/daemon/archive_scheduler.hpp"

#include <spdlog/spdlog.h>

#include <filesystem>
#include <system_error>

#include "nightsky/daemon/session_catalog.hpp"

namespace nightsky {

ArchiveScheduler::ArchiveScheduler(std::unique_ptr<SessionArchiver> archiver,
                                   std::chrono::milliseconds wait)
    : archiver_(std::move(archiver)), wait_(wait) {}

void ArchiveScheduler::queue(const std::string& session_dir, Clock::time_point now) {
  backlog_.emplace_back(session_dir + "/capture", now);
}

void ArchiveScheduler::queue_finished(const std::string& state_dir, const std::string& current_id,
                                      Clock::time_point now) {
  const auto sessions = scan_sessions(state_dir);
  for (const auto& s : sessions_to_archive(sessions)) {
    if (s.id == current_id) continue;  // never the session being recorded
    spdlog::info("session {} is finished and not archived: archiving its capture", s.path);
    queue(s.path, now);
  }
  for (const auto& s : sessions) {
    if (s.has_partial_tmp && !s.has_capture && !s.current && s.id != current_id) {
      std::error_code ec;
      std::filesystem::remove(s.path + "/capture.zst.tmp", ec);
    }
  }
}

namespace {

void log_outcome(const SessionArchiver::Outcome& o) {
  if (!o.result) {
    spdlog::warn("archive of {} failed: {} (the capture is kept; tried again at the next start)",
                 o.capture, o.result.error().to_string());
    return;
  }
  const auto& r = o.result.value();
  if (r.already_archived) {
    spdlog::info("archived {}: already done ({} bytes)", r.archive_path, r.compressed_bytes);
    return;
  }
  const double ratio = r.compressed_bytes > 0 ? static_cast<double>(r.plain_bytes) /
                                                    static_cast<double>(r.compressed_bytes)
                                              : 0.0;
  spdlog::info(
      "archived {}: {} -> {} bytes (ratio {:.2f}) in {:.2f} s (compress {:.2f} s, verify {:.2f} "
      "s)",
      r.archive_path, r.plain_bytes, r.compressed_bytes, ratio, o.wall_s, r.compress_s, r.verify_s);
}

}  // namespace

ArchiveScheduler::Collected ArchiveScheduler::collect(bool writer_idle, Clock::time_point now) {
  for (auto it = backlog_.begin(); it != backlog_.end();) {
    if (writer_idle || now - it->second >= wait_) {
      archiver_->enqueue(std::move(it->first));
      it = backlog_.erase(it);
    } else {
      ++it;
    }
  }
  Collected c;
  for (const auto& o : archiver_->done()) {
    log_outcome(o);
    ++(o.result ? c.archived : c.failed);
  }
  return c;
}

std::size_t ArchiveScheduler::pending() const {
  return backlog_.size() + archiver_->pending();
}

}  // namespace nightsky
