#include "nightsky/daemon/sessions_index.hpp"

#include <sys/stat.h>

#include <fstream>
#include <sstream>

#include "nightsky/core/json_text.hpp"
#include "nightsky/daemon/worker_thread.hpp"

namespace nightsky {

SessionsIndex::SessionsIndex(std::string state_dir, std::chrono::milliseconds rescan)
    : state_dir_(std::move(state_dir)), rescan_(rescan) {}

IoResult<std::unique_ptr<SessionsIndex>> SessionsIndex::start(std::string state_dir,
                                                              std::chrono::milliseconds rescan) {
  std::unique_ptr<SessionsIndex> idx(new SessionsIndex(std::move(state_dir), rescan));
  idx->scan();
  auto t = start_worker_thread([p = idx.get()] { p->run(); }, "the sessions index");
  if (!t) return Unexpected{t.error()};
  idx->thread_ = std::move(t.value());
  return idx;
}

SessionsIndex::~SessionsIndex() {
  {
    std::lock_guard<std::mutex> lk(mu_);
    stop_ = true;
  }
  cv_.notify_all();
  if (thread_.joinable()) thread_.join();
}

std::shared_ptr<const SessionsIndex::Snapshot> SessionsIndex::snapshot() const {
  std::lock_guard<std::mutex> lk(mu_);
  return snap_;
}

void SessionsIndex::refresh_soon() {
  {
    std::lock_guard<std::mutex> lk(mu_);
    wake_ = true;
    ++requested_;
  }
  cv_.notify_all();
}

void SessionsIndex::wait_fresh() {
  std::unique_lock<std::mutex> lk(mu_);
  wake_ = true;
  const std::uint64_t want = ++requested_;
  cv_.notify_all();
  cv_.wait(lk, [&] { return done_ >= want || stop_; });
}

SessionsIndex::Counters SessionsIndex::counters() const {
  std::lock_guard<std::mutex> lk(mu_);
  return counters_;
}

void SessionsIndex::run() {
  std::unique_lock<std::mutex> lk(mu_);
  while (!stop_) {
    cv_.wait_for(lk, rescan_, [&] { return wake_ || stop_; });
    if (stop_) break;
    wake_ = false;
    const std::uint64_t covers = requested_;
    lk.unlock();
    scan();
    lk.lock();
    done_ = std::max(done_, covers);
    cv_.notify_all();
  }
}

void SessionsIndex::scan() {
  // The thread's own work: readdir, stat, and a read of each changed stats.json.
  auto entries = scan_sessions(state_dir_);
  auto snap = std::make_shared<Snapshot>();
  std::map<std::string, Cached> next;
  std::uint64_t reads = 0;
  for (const auto& e : entries) {
    Cached c;
    c.entry = e;
    struct stat st {};
    const std::string stats_path = e.path + "/stats.json";
    if (::stat(stats_path.c_str(), &st) == 0 && S_ISREG(st.st_mode)) {
      c.present = true;
      c.size = static_cast<std::uint64_t>(st.st_size);
      c.mtime_ns =
          static_cast<std::int64_t>(st.st_mtim.tv_sec) * 1'000'000'000 + st.st_mtim.tv_nsec;
    }
    if (!e.current) {
      const auto old = cache_.find(e.id);
      if (old != cache_.end() && old->second.present == c.present && old->second.size == c.size &&
          old->second.mtime_ns == c.mtime_ns && old->second.entry.has_capture == e.has_capture &&
          old->second.entry.has_archive == e.has_archive &&
          old->second.entry.capture_bytes == e.capture_bytes && !old->second.row.empty()) {
        c.row = old->second.row;
      } else {
        ++reads;
        c.row = json_text(sessions_document({e}, nlohmann::json())[0]);
      }
    }
    snap->entries.push_back(e);
    snap->rows.push_back(c.row);
    next.emplace(e.id, std::move(c));
  }
  cache_ = std::move(next);
  std::lock_guard<std::mutex> lk(mu_);
  snap->generation = ++counters_.scans;
  counters_.stats_reads += reads;
  snap_ = std::move(snap);
}

std::string SessionsIndex::reply_line(const Snapshot& snap, const nlohmann::json& live_stats) {
  std::string out = R"({"class":"sessions","sessions":[)";
  for (std::size_t i = 0; i < snap.entries.size(); ++i) {
    if (i > 0) out += ',';
    if (snap.entries[i].current) {
      out += json_text(session_row(snap.entries[i], live_stats));
    } else {
      out += snap.rows[i];
    }
  }
  out += "]}";
  return out;
}

}  // namespace nightsky
