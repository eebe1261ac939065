// The answer to `sessions` without touching the disk on the event loop (issue 21: reading every
// session's stats.json on the loop, 150 sessions and 16 clients missed 13 of ~30 polls). A thread
// of its own scans the state directory every kSessionsRescan (and soon after refresh_soon(): a
// session began, ended or was archived), rereads a session's stats.json only when its size or
// modification time changed, and publishes a snapshot: every session's row already serialised.
// The loop takes the snapshot (a pointer copy) and adds the current session's row from the live
// stats document. A finished session's row is therefore at most kSessionsRescan old.
#pragma once

#include "nightsky/daemon/layer.hpp"

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "nightsky/core/io_error.hpp"
#include "nightsky/daemon/session_catalog.hpp"

namespace nightsky {

inline constexpr std::chrono::seconds kSessionsRescan{5};

class SessionsIndex {
 public:
  struct Snapshot {
    std::vector<SessionEntry> entries;  ///< by id (scan_sessions)
    /// session_row(...) of each entry, serialised; the current one's is empty (the caller has
    /// the live document).
    std::vector<std::string> rows;
    std::uint64_t generation = 0;  ///< scans published so far
  };
  struct Counters {
    std::uint64_t scans = 0;
    std::uint64_t stats_reads = 0;  ///< stats.json files (re)read
  };

  /// Scans once before returning (so the first `sessions` has rows), then in its thread.
  static IoResult<std::unique_ptr<SessionsIndex>> start(
      std::string state_dir, std::chrono::milliseconds rescan = kSessionsRescan);
  ~SessionsIndex();
  SessionsIndex(const SessionsIndex&) = delete;
  SessionsIndex& operator=(const SessionsIndex&) = delete;

  /// The latest snapshot (never null after start). Any thread; does not block on a scan.
  std::shared_ptr<const Snapshot> snapshot() const;
  /// Rescan now (asynchronously).
  void refresh_soon();
  /// Waits until a scan that began after this call has been published (tests, shutdown).
  void wait_fresh();
  Counters counters() const;

  /// The `sessions` reply: {"class":"sessions","sessions":[rows...]}, the current session's row
  /// from `live_stats` (the live stats document).
  static std::string reply_line(const Snapshot& snap, const nlohmann::json& live_stats);

 private:
  SessionsIndex(std::string state_dir, std::chrono::milliseconds rescan);
  void scan();
  void run();

  struct Cached {
    std::int64_t mtime_ns = 0;
    std::uint64_t size = 0;
    bool present = false;
    SessionEntry entry;
    std::string row;
  };

  std::string state_dir_;
  std::chrono::milliseconds rescan_;
  std::map<std::string, Cached> cache_;  ///< the thread's own
  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::shared_ptr<const Snapshot> snap_;
  bool wake_ = false;
  bool stop_ = false;
  std::uint64_t requested_ = 0, done_ = 0;
  Counters counters_;
  std::thread thread_;
};

}  // namespace nightsky
