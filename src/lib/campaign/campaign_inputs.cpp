#include "nightsky/campaign/campaign_inputs.hpp"

#include <algorithm>
#include <cerrno>
#include <filesystem>
#include <map>
#include <system_error>

#include "nightsky/capture/capture_event.hpp"
#include "nightsky/capture/capture_reader.hpp"
#include "nightsky/core/errno_text.hpp"
#include "nightsky/core/exit_codes.hpp"

namespace nightsky {

namespace fs = std::filesystem;

namespace {

int exit_code_for(const CaptureError& e) {
  return e.errno_value == 0 ? kExitDataErr : e.errno_value == ENOENT ? kExitNoInput : kExitIoErr;
}

/// A session directory's capture: `capture`, else `capture.zst`. Both are there only after an
/// archive was interrupted between its rename and the unlink: the `.zst` was verified equal to
/// the plain file by then (capture_archive.hpp), so either is the night; the plain one is taken.
std::optional<std::string> session_capture(const fs::path& dir) {
  std::error_code ec;
  for (const char* name : {"capture", "capture.zst"}) {
    const fs::path p = dir / name;
    if (fs::is_regular_file(p, ec)) return p.string();
  }
  return std::nullopt;
}

struct Probe {
  std::string path;
  std::string session;
  std::optional<std::int64_t> first_t_ns;
  std::string error;
  int exit_code = 0;
  std::size_t order = 0;  ///< position on the command line
};

/// The session id and first time tag of one capture, from its records up to the first tx/rx.
Probe probe_capture(const std::string& path, const std::string& dir_session, std::size_t order) {
  Probe p;
  p.path = path;
  p.order = order;
  p.session = dir_session.empty() ? path : dir_session;
  auto opened = CaptureReader::open(path);
  if (!opened) {
    p.error = opened.error().to_string();
    p.exit_code = exit_code_for(opened.error());
    return p;
  }
  CaptureRecord rec;
  for (;;) {
    auto more = opened.value().next(rec);
    if (!more) {
      p.error = more.error().to_string();
      p.exit_code = exit_code_for(more.error());
      return p;
    }
    if (!more.value()) break;
    if (!p.first_t_ns) p.first_t_ns = rec.t_ns;
    if (rec.dir == CaptureRecord::Dir::tx || rec.dir == CaptureRecord::Dir::rx) break;
    if (rec.dir != CaptureRecord::Dir::ev) continue;
    auto ev = parse_event(rec.text);
    if (!ev) continue;
    if (const auto* s = std::get_if<SessionEvent>(&ev.value()); s && !s->id.empty()) {
      p.session = s->id;
      break;
    }
  }
  return p;
}

}  // namespace

std::vector<CampaignNightInput> group_campaign_inputs(const std::vector<std::string>& inputs) {
  std::vector<Probe> probes;
  std::size_t order = 0;
  auto missing = [&](const std::string& path, const std::string& session, std::string why) {
    Probe p;
    p.path = path;
    p.session = session;
    p.error = path + ": " + std::move(why);
    p.exit_code = kExitNoInput;
    p.order = order++;
    probes.push_back(std::move(p));
  };
  for (const std::string& in : inputs) {
    std::error_code ec;
    const fs::path path(in);
    if (!fs::exists(path, ec)) {
      missing(in, path.filename().string(), errno_description(ENOENT));
      continue;
    }
    if (fs::is_directory(path, ec)) {
      const std::string name = path.lexically_normal().filename().empty()
                                   ? path.lexically_normal().parent_path().filename().string()
                                   : path.lexically_normal().filename().string();
      if (auto cap = session_capture(path)) {
        probes.push_back(probe_capture(*cap, name, order++));
        continue;
      }
      // A state directory: its session directories (not the `current` link, which repeats one).
      std::vector<fs::path> sessions;
      for (const auto& entry : fs::directory_iterator(path, ec))
        if (!entry.is_symlink(ec) && entry.is_directory(ec)) sessions.push_back(entry.path());
      std::sort(sessions.begin(), sessions.end());
      bool any = false;
      for (const fs::path& s : sessions) {
        if (auto cap = session_capture(s)) {
          probes.push_back(probe_capture(*cap, s.filename().string(), order++));
          any = true;
        } else {
          missing(s.string(), s.filename().string(),
                  "a session directory without capture or capture.zst");
          any = true;
        }
      }
      if (!any) missing(in, name, "no capture or capture.zst in it, nor session directories");
      continue;
    }
    // A capture file named like a session's (`<id>/capture[.zst]`) is of that session.
    const std::string base = path.filename().string();
    const std::string dir_session = (base == "capture" || base == "capture.zst")
                                        ? path.lexically_normal().parent_path().filename().string()
                                        : std::string{};
    probes.push_back(probe_capture(in, dir_session, order++));
  }

  // Group by session; a session with an unreadable capture fails as a whole.
  std::map<std::string, std::vector<const Probe*>> by_session;
  for (const Probe& p : probes) by_session[p.session].push_back(&p);
  std::vector<CampaignNightInput> nights;
  std::vector<std::size_t> first_order;
  for (auto& [session, files] : by_session) {
    std::stable_sort(files.begin(), files.end(), [](const Probe* a, const Probe* b) {
      if (a->first_t_ns && b->first_t_ns) return *a->first_t_ns < *b->first_t_ns;
      return a->first_t_ns.has_value() && !b->first_t_ns.has_value();
    });
    CampaignNightInput night;
    night.session = session;
    std::size_t first = files.front()->order;
    for (const Probe* p : files) {
      // The same file twice (a session directory and its capture) is replayed once.
      if (std::find(night.captures.begin(), night.captures.end(), p->path) == night.captures.end())
        night.captures.push_back(p->path);
      first = std::min(first, p->order);
      if (!night.first_t_ns && p->first_t_ns) night.first_t_ns = p->first_t_ns;
      if (!p->error.empty() && night.error.empty()) {
        night.error = p->error;
        night.exit_code = p->exit_code;
      }
    }
    nights.push_back(std::move(night));
    first_order.push_back(first);
  }
  std::vector<std::size_t> idx(nights.size());
  for (std::size_t i = 0; i < idx.size(); ++i) idx[i] = i;
  std::stable_sort(idx.begin(), idx.end(), [&](std::size_t a, std::size_t b) {
    const auto& ta = nights[a].first_t_ns;
    const auto& tb = nights[b].first_t_ns;
    if (ta && tb) return *ta != *tb ? *ta < *tb : first_order[a] < first_order[b];
    if (ta.has_value() != tb.has_value()) return ta.has_value();
    return first_order[a] < first_order[b];
  });
  std::vector<CampaignNightInput> sorted;
  sorted.reserve(nights.size());
  for (std::size_t i : idx) sorted.push_back(std::move(nights[i]));
  return sorted;
}

}  // namespace nightsky
