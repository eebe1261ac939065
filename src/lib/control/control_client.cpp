#include "nightsky/control/control_client.hpp"
#include "nightsky/control/sessions_text.hpp"
#include "nightsky/core/errno_text.hpp"
#include "nightsky/core/json_text.hpp"
#include "nightsky/core/utf8.hpp"

#include "nightsky/control/stats_text.hpp"
#include "nightsky/stats/daemon_status.hpp"

#include <errno.h>
#include <fcntl.h>
#include <glob.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <map>
#include <string_view>
#include <utility>

namespace nightsky::ctl {

namespace {

bool is_socket(const std::string& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0 && S_ISSOCK(st.st_mode);
}

std::int64_t monotonic_ms() {
  timespec ts{};
  ::clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000 + ts.tv_nsec / 1'000'000;
}

int remaining_ms(std::int64_t deadline_ms) {
  return static_cast<int>(std::max<std::int64_t>(0, deadline_ms - monotonic_ms()));
}

}  // namespace

Expected<std::string, std::string> find_control_socket(const std::string& explicit_path,
                                                       const char* env_socket,
                                                       const std::string& run_dir) {
  if (!explicit_path.empty()) return explicit_path;
  if (env_socket != nullptr && *env_socket != '\0') return std::string(env_socket);
  std::vector<std::string> found;
  glob_t g{};
  const std::string pattern = run_dir + "/*/nightsky.sock";
  if (::glob(pattern.c_str(), 0, nullptr, &g) == 0)
    for (std::size_t i = 0; i < g.gl_pathc; ++i) found.emplace_back(g.gl_pathv[i]);
  ::globfree(&g);
  if (is_socket(run_dir + "/nightsky.sock")) found.push_back(run_dir + "/nightsky.sock");
  if (found.size() == 1) return found.front();
  if (found.empty())
    return Unexpected{std::string("no nightskyd control socket found ($NIGHTSKY_SOCKET unset, "
                                  "nothing at ") +
                      pattern + " or " + run_dir + "/nightsky.sock); pass --socket PATH"};
  std::string list;
  for (const auto& f : found) list += "\n  " + f;
  return Unexpected{"several nightskyd control sockets; pass --socket PATH to choose one:" + list};
}

Expected<UniqueFd, std::string> connect_unix(const std::string& path,
                                             std::chrono::milliseconds timeout) {
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  if (path.empty() || path.size() >= sizeof addr.sun_path)
    return Unexpected{"socket path \"" + path + "\" is empty or longer than " +
                      std::to_string(sizeof addr.sun_path - 1) + " bytes"};
  std::memcpy(addr.sun_path, path.c_str(), path.size() + 1);
  const std::int64_t deadline = monotonic_ms() + timeout.count();
  for (;;) {
    UniqueFd fd(::socket(AF_UNIX, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0));
    if (!fd) return Unexpected{last_os_error("socket()").message};
    if (::connect(fd.get(), reinterpret_cast<const sockaddr*>(&addr), sizeof addr) == 0) return fd;
    const int err = errno;
    // A Unix socket's non-blocking connect fails with EAGAIN while the listen backlog is full
    // (a busy daemon): retry until the deadline.
    if ((err == EAGAIN || err == EINTR) && remaining_ms(deadline) > 0) {
      ::poll(nullptr, 0, std::min(50, remaining_ms(deadline)));
      continue;
    }
    std::string hint;
    if (err == ENOENT) hint = " (is nightskyd running? check the path or pass --socket)";
    if (err == ECONNREFUSED)
      hint = " (nothing is listening: a stale socket? is nightskyd running?)";
    if (err == EACCES || err == EPERM)
      hint = " (the socket is mode 0660: are you in the daemon's group?)";
    if (err == EAGAIN) hint = " (the daemon did not accept within the timeout)";
    return Unexpected{"cannot connect to " + path + ": " + errno_description(err) + hint};
  }
}

const nlohmann::json& stats_document(const nlohmann::json& reply) {
  const auto it = reply.find("stats");
  if (it != reply.end() && it->is_object()) return *it;
  return reply;
}

namespace {

// Every text this file prints goes through sanitize_utf8() or json_text(): a document may hold
// bytes that are not UTF-8 (a reply from something that is not nightskyd, a document built in
// this process), and a dump() of them would throw type_error.316 (json_text.hpp).

std::string scalar_text(const nlohmann::json& v) {
  if (v.is_string()) return sanitize_utf8(v.get_ref<const std::string&>());
  if (v.is_null()) return "-";
  if (v.is_number_float()) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.9g", v.get<double>());
    return buf;
  }
  return json_text(v);
}

void flatten(const nlohmann::json& v, const std::string& prefix,
             std::vector<std::pair<std::string, std::string>>& out) {
  if (v.is_object() && !v.empty()) {
    for (const auto& [k, sub] : v.items()) {
      if (prefix.empty() && (k == "class" || k == "id")) continue;
      flatten(sub, prefix.empty() ? k : prefix + "." + k, out);
    }
    return;
  }
  if (v.is_array()) {
    out.emplace_back(prefix, json_text(v));
    return;
  }
  out.emplace_back(prefix, scalar_text(v));
}

/// The object to show for a reply: {"class":"status","status":{...}} or the reply itself.
const nlohmann::json& payload(const nlohmann::json& reply) {
  if (reply.is_object()) {
    const auto cls = reply.find("class");
    if (cls != reply.end() && cls->is_string()) {
      const auto it = reply.find(cls->get<std::string>());
      if (it != reply.end() && it->is_object()) return *it;
    }
  }
  return reply;
}

}  // namespace

std::string format_status_text(const nlohmann::json& reply) {
  std::vector<std::pair<std::string, std::string>> rows;
  flatten(payload(reply), "", rows);
  std::size_t width = 0;
  for (const auto& r : rows) width = std::max(width, r.first.size());
  std::string s;
  for (const auto& [k, v] : rows) {
    s += k;
    s.append(width - k.size() + 2, ' ');
    s += v;
    s += '\n';
  }
  return sanitize_utf8(s);  // the keys too
}

namespace {

/// The first `max_bytes` of UTF-8 text `s`, not cutting a character in two.
std::string utf8_prefix(const std::string& s, std::size_t max_bytes) {
  if (s.size() <= max_bytes) return s;
  std::size_t cut = max_bytes;
  while (cut > 0 && (static_cast<unsigned char>(s[cut]) & 0xC0) == 0x80) --cut;
  return s.substr(0, cut);
}

/// "0.4 s", "3 min 12 s", "2 h 05 min".
std::string duration_text(double s) {
  char buf[64];
  if (s < 60.0) {
    std::snprintf(buf, sizeof buf, "%.1f s", s);
  } else if (s < 3600.0) {
    std::snprintf(buf, sizeof buf, "%d min %02d s", static_cast<int>(s / 60.0),
                  static_cast<int>(std::fmod(s, 60.0)));
  } else {
    std::snprintf(buf, sizeof buf, "%d h %02d min", static_cast<int>(s / 3600.0),
                  static_cast<int>(std::fmod(s, 3600.0) / 60.0));
  }
  return buf;
}

/// The session's start from its directory name (DIR/2026-12-13T12-34-56Z[-N]), ISO 8601.
std::string session_start(const std::string& id) {
  // YYYY-MM-DDTHH-MM-SSZ: positions 13 and 16 hold '-' for ':'.
  if (id.size() < 20 || id[10] != 'T' || id[13] != '-' || id[16] != '-' || id[19] != 'Z') return {};
  std::string t = id.substr(0, 20);
  t[13] = ':';
  t[16] = ':';
  return t;
}

void row(std::string& s, const char* label, const std::string& value) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%-15s: ", label);
  s += buf;
  s += value;
  s += '\n';
}

std::string number(const std::optional<double>& v, const char* f);

/// The tracker-silence line (operator_warnings.hpp): silent now (for how long, since when by
/// this host's clock), else how many silences were warned about.
std::string silence_text(const StatusAcquisition& acq) {
  const std::uint64_t warnings = acq.silence_warnings;
  const std::string threshold = number(acq.silence_warning_s, "%g") + " s";
  const std::string count = std::to_string(warnings) + (warnings == 1 ? " silence" : " silences");
  if (!acq.tracker_silent) {
    return warnings == 0 ? "answering (no silence over " + threshold + ")"
                         : "answering; " + count + " over " + threshold + " this run";
  }
  std::string t = "SILENT";
  if (const auto& for_s = acq.tracker_silent_s) {
    t += " for " + duration_text(*for_s);
    timespec now{};
    ::clock_gettime(CLOCK_REALTIME, &now);
    const auto since = static_cast<std::time_t>(now.tv_sec - std::llround(*for_s));
    std::tm tm{};
    char buf[32];
    if (::gmtime_r(&since, &tm) != nullptr && std::strftime(buf, sizeof buf, "%H:%M:%SZ", &tm) > 0)
      t += std::string(", since ") + buf;
  }
  return t + " (no valid reply; warned after " + threshold + "; " + count + " this run)";
}

std::string text_or(const std::string& v, const std::string& fallback = "-");

/// The daemon, its device and the link's counts.
void daemon_rows(std::string& s, const DaemonStatus& st) {
  row(s, "Daemon",
      "nightskyd " + text_or(st.version) + ", pid " + std::to_string(st.pid) + ", up " +
          duration_text(st.uptime_s));

  const StatusDevice& dev = st.device;
  std::string device = text_or(dev.path);
  if (dev.open) {
    if (!dev.node.empty() && dev.node != dev.path) device += " -> " + sanitize_utf8(dev.node);
    device += ", open";
    if (!dev.identification.empty()) device += ", \"" + sanitize_utf8(dev.identification) + "\"";
  } else {
    device += ", NOT OPEN (" + std::to_string(dev.open_failures) + " open failures)";
  }
  device += ", " + std::to_string(dev.reconnects) + " reconnects";
  row(s, "Device", device);

  const StatusLink& link = st.link;
  row(s, "Link",
      std::to_string(link.requests) + " requests, " + std::to_string(link.replies) + " replies, " +
          std::to_string(link.timeouts) + " timeouts, " + std::to_string(link.crc_errors) +
          " CRC errors, " + std::to_string(link.bad_frames) + " bad frames");
}

/// The last reply, a silent tracker and the clock.
void acquisition_rows(std::string& s, const DaemonStatus& st) {
  const StatusAcquisition& acq = st.acquisition;
  std::string last = "none yet";
  if (acq.last_reply_age_s) last = duration_text(*acq.last_reply_age_s) + " ago";
  row(s, "Last reply",
      last + " (" + text_or(acq.phase) + ", every " + number(acq.poll_interval_s, "%g") + " s, " +
          std::to_string(acq.slots_missed) + " slots missed)");
  row(s, "Tracker", silence_text(acq));

  const StatusClock& clk = st.clock;
  std::string clock;
  if (clk.synchronised) {
    clock = *clk.synchronised ? "synchronised" : "NOT synchronised";
    clock += " (" + text_or(clk.state.value_or("")) + "), estimated error " +
             number(clk.esterror_s, "%.3g") + " s, max " + number(clk.maxerror_s, "%.3g") + " s";
    if (clk.ok == false) clock += ": samples rejected (clock)";
  } else {
    clock = "state unknown (" + std::to_string(clk.read_errors) + " read errors)";
  }
  row(s, "Clock", clock);
}

/// The session, its directory and its capture.
void session_rows(std::string& s, const DaemonStatus& st) {
  const std::string& dir = st.session.dir;
  const std::string id = dir.empty() ? "-" : dir.substr(dir.find_last_of('/') + 1);
  std::string session = sanitize_utf8(id);
  if (const std::string t = session_start(id); !t.empty()) session += ", started " + t;
  if (st.session.resumed) session += ", resumed";
  row(s, "Session", session);
  row(s, "Directory", text_or(dir));
  if (const auto& cap = st.capture) {
    std::string c = std::to_string(cap->records) + " records, ";
    c += cap->ok ? "ok" : "WRITE FAILING";
    c += ", backlog " + std::to_string(cap->backlog_bytes) + " B";
    if (cap->dropped_records > 0)
      c += ", " + std::to_string(cap->dropped_records) + " records dropped";
    row(s, "Capture", c);
  }
}

std::string number(const std::optional<double>& v, const char* f) {
  if (!v || std::isnan(*v)) return "-";
  char buf[64];
  std::snprintf(buf, sizeof buf, f, *v);
  return buf;
}

std::string number(double v, const char* f) {
  return number(std::optional<double>(v), f);
}

std::string text_or(const std::string& v, const std::string& fallback) {
  return v.empty() ? fallback : sanitize_utf8(v);
}

/// The stats document's samples, std per axis, verdict and marks (nothing without one; one row
/// naming what is wrong for a document that is not one).
void stats_rows(std::string& s, const nlohmann::json& doc) {
  if (!doc.is_object()) return;
  StatsSnapshot stats;
  try {
    stats = stats_from_json(doc);
  } catch (const StatsDocumentError& e) {
    row(s, "Samples", std::string("- (") + e.what() + ")");
    return;
  }
  std::string samples = std::to_string(stats.samples.accepted) + " accepted";
  std::string reasons;
  std::map<std::string_view, std::uint64_t> rejected;  // by name, as the document's keys are
  for (std::size_t i = 0; i < kRejectionCount; ++i)
    rejected[kRejectionNames[i]] = stats.samples.rejected.n[i];
  for (const auto& [k, v] : rejected)
    if (v > 0) reasons += (reasons.empty() ? "" : ", ") + std::to_string(v) + " " + std::string(k);
  samples += reasons.empty() ? ", none rejected" : "; rejected: " + reasons;
  row(s, "Samples", samples);
  const char* axes[3] = {"x", "y", "z"};
  const char* labels[3] = {"Error x (std)", "Error y (std)", "Error z (std)"};
  for (std::size_t k = 0; k < 3; ++k) {
    const StatsAxisError& a = stats.error_arcsec[k];
    std::string v = number(a.std, "%.3f") + "\"";
    if (a.std_ci95)
      v += "  95 % [" + number((*a.std_ci95)[0], "%.3f") + ", " + number((*a.std_ci95)[1], "%.3f") +
           "]";
    if (!a.std) v = "-";
    row(s, labels[k], v);
  }
  std::string vt = "-";
  if (stats.verdict) {
    const StatsVerdict& verdict = *stats.verdict;
    vt = text_or(verdict.result) + " (";
    for (std::size_t k = 0; k < 3; ++k)
      vt += std::string(k ? ", " : "") + axes[k] + " " + text_or(verdict[k].result);
    vt += ")";
    if (!verdict.reasons.empty()) {
      std::string r = verdict.reasons[0];
      if (r.size() > 60) r = utf8_prefix(r, 57) + "...";
      vt += ": " + r;
    }
  }
  row(s, "Verdict", vt);
  if (stats.marks) {
    const auto& marks = *stats.marks;
    std::string m = std::to_string(stats.marks_total.value_or(marks.size()));
    if (!marks.empty()) {
      const StatsMark& lm = marks.back();
      m += ", last " + text_or(lm.utc) + " \"" + text_or(lm.text, "") + "\"";
    }
    row(s, "Marks", m);
  }
}

}  // namespace

std::string format_status_summary(const nlohmann::json& status_reply,
                                  const nlohmann::json& stats_reply) {
  const nlohmann::json& stats = stats_reply.is_object() ? stats_document(stats_reply) : stats_reply;
  std::string s;
  std::optional<DaemonStatus> st;
  try {
    st = status_from_json(payload(status_reply));
  } catch (const DaemonStatusError& e) {
    row(s, "Daemon", std::string("- (") + e.what() + ")");
  }
  if (st) {
    daemon_rows(s, *st);
    acquisition_rows(s, *st);
    session_rows(s, *st);
  }
  stats_rows(s, stats);
  if (st && st->socket)
    row(s, "Socket",
        std::to_string(st->socket->clients) + " clients, " + std::to_string(st->socket->watchers) +
            " watchers, " + std::to_string(st->socket->requests) + " requests");
  return sanitize_utf8(s);
}

namespace {

/// nightskyd's watch line (DaemonWatch, stats/daemon_status.hpp) as one short line (about 120
/// columns at most, 100 on a usual night): the time of day, the counts, the figures to 0.01",
/// the verdict, the device only when it is closed, missed poll slots only when there are some,
/// the estimator's decision about the last sample. Not a watch line of nightskyd's: nullopt.
std::optional<std::string> daemon_watch_text(const nlohmann::json& line) {
  DaemonWatch w;
  try {
    w = watch_from_json(line);
  } catch (const DaemonStatusError&) {
    return std::nullopt;
  }
  // 2026-12-18T20:00:01.123456789Z -> 20:00:01Z
  const std::string time_of_day = w.t.size() < 19 ? w.t : w.t.substr(11, 8) + "Z";
  const auto arcsec = [](const std::optional<double>& v) {
    if (!v || std::isnan(*v)) return std::string("-");
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.2f\"", *v);
    return std::string(buf);
  };
  std::string s = time_of_day + " " + std::to_string(w.accepted) + " accepted " +
                  std::to_string(w.rejected) + " rejected | xy rms " +
                  arcsec(w.cross_boresight_rms_arcsec) + " z std " + arcsec(w.z_std_arcsec) +
                  " | " + w.verdict;
  if (!w.acquiring) s += " | device closed";
  if (w.slots_missed > 0) s += " | " + std::to_string(w.slots_missed) + " missed";
  if (w.last_sample)
    s += " | last " + w.last_sample->result + " " + arcsec(w.last_sample->error_arcsec);
  return sanitize_utf8(s);
}

}  // namespace

std::string format_watch_line(const nlohmann::json& reply) {
  if (auto line = daemon_watch_text(payload(reply))) return *line;
  std::vector<std::pair<std::string, std::string>> rows;
  flatten(payload(reply), "", rows);
  std::string s;
  for (const auto& [k, v] : rows) {
    if (!s.empty()) s += ' ';
    s += k + "=" + v;
  }
  return sanitize_utf8(s);
}

std::optional<std::string> error_message(const nlohmann::json& reply) {
  if (!reply.is_object() || reply.value("class", std::string()) != "error") return std::nullopt;
  const auto it = reply.find("error");
  if (it == reply.end()) return std::string("error reply without a message");
  return it->is_string() ? sanitize_utf8(it->get<std::string>()) : json_text(*it);
}

namespace {

/// Reads '\n'-terminated lines from a non-blocking stream descriptor.
class LineReader {
 public:
  explicit LineReader(int fd) : fd_(fd) {}

  enum class Status { line, eof, timeout, stopped, error };

  /// Waits up to timeout_ms (-1: forever) for the next line; checks *stop every 250 ms.
  Status next(std::string& line, int timeout_ms, const std::atomic<bool>* stop) {
    const std::int64_t deadline = timeout_ms < 0 ? -1 : monotonic_ms() + timeout_ms;
    for (;;) {
      const auto nl = buf_.find('\n');
      if (nl != std::string::npos) {
        line = buf_.substr(0, nl);
        buf_.erase(0, nl + 1);
        if (!line.empty() && line.back() == '\r') line.pop_back();
        return Status::line;
      }
      if (eof_) return Status::eof;
      if (stop != nullptr && stop->load()) return Status::stopped;
      int wait = 250;
      if (deadline >= 0) {
        const int left = remaining_ms(deadline);
        if (left == 0) return Status::timeout;
        wait = std::min(wait, left);
      }
      pollfd p{fd_, POLLIN, 0};
      const int rc = ::poll(&p, 1, wait);
      if (rc < 0 && errno != EINTR) return error(errno);
      if (rc <= 0) continue;
      char chunk[4096];
      const ssize_t n = ::read(fd_, chunk, sizeof chunk);
      if (n > 0) {
        buf_.append(chunk, static_cast<std::size_t>(n));
      } else if (n == 0) {
        eof_ = true;
        if (!buf_.empty()) {  // a last line without '\n'
          line = std::exchange(buf_, {});
          return Status::line;
        }
      } else if (errno != EAGAIN && errno != EINTR) {
        return error(errno);
      }
    }
  }
  const std::string& error_text() const { return error_; }

 private:
  Status error(int err) {
    error_ = errno_description(err);
    return Status::error;
  }
  int fd_;
  std::string buf_;
  std::string error_;
  bool eof_ = false;
};

bool write_all(int fd, const std::string& data, int timeout_ms, std::string& err) {
  const std::int64_t deadline = monotonic_ms() + timeout_ms;
  std::size_t done = 0;
  while (done < data.size()) {
    const ssize_t n = ::send(fd, data.data() + done, data.size() - done, MSG_NOSIGNAL);
    if (n > 0) {
      done += static_cast<std::size_t>(n);
      continue;
    }
    if (n < 0 && errno != EAGAIN && errno != EINTR) {
      err = errno_description(errno);
      return false;
    }
    if (remaining_ms(deadline) == 0) {
      err = "timed out";
      return false;
    }
    pollfd p{fd, POLLOUT, 0};
    ::poll(&p, 1, remaining_ms(deadline));
  }
  return true;
}

/// format_stats_text() of the typed document; a document that is not one (stats_from_json names
/// the key) is shown as keys instead.
std::string stats_text(const nlohmann::json& doc, std::ostream& err) {
  std::string why;
  try {
    return sanitize_utf8(format_stats_text(stats_from_json(doc)));
  } catch (const StatsDocumentError& e) {
    why = e.what();  // and the generic view
  }
  err << "nightskyctl: the stats document is not in the expected form (" << sanitize_utf8(why)
      << "); showing it as keys\n";
  return format_status_text(doc);
}

/// The request's line, and for a person's status summary the stats request's after it.
std::string request_lines(const CtlRequest& req, bool summary) {
  std::string lines = format_control_request(req) + "\n";
  if (summary) {
    CtlRequest stats_req = req;
    stats_req.command = ControlCommand::stats;
    lines += format_control_request(stats_req) + "\n";
  }
  return lines;
}

/// A one-reply command's reply: the line itself with --json, else the command's text.
void print_reply(const CtlRequest& req, const std::string& line, const nlohmann::json& reply,
                 std::ostream& out, std::ostream& err) {
  if (req.json) {
    out << line << "\n";
  } else if (req.command == ControlCommand::stats) {
    out << stats_text(stats_document(reply), err);
  } else if (req.command == ControlCommand::sessions) {
    out << format_sessions_text(reply);
  } else {
    out << format_status_text(reply);
  }
  out << std::flush;
}

}  // namespace

int run_request(int fd, const CtlRequest& req, std::ostream& out, std::ostream& err, bool tty,
                const std::atomic<bool>* stop) {
  const int timeout_ms = static_cast<int>(req.timeout.count());
  std::string why;
  // The person's status summary also shows the samples and figures: the stats document, asked
  // for on the same connection (the status document stays cheap for the daemon to build).
  const bool summary = req.command == ControlCommand::status && !req.json;
  const std::string lines = request_lines(req, summary);
  std::optional<nlohmann::json> status_reply;  // summary: the first of its two replies
  // summary: a reply that did not come shows the status without the figures, and fails.
  const auto status_only = [&] {
    if (status_reply) out << format_status_summary(*status_reply, nullptr) << std::flush;
  };
  if (!write_all(fd, lines, timeout_ms, why)) {
    err << "nightskyctl: cannot send the request: " << why << "\n";
    return 1;
  }
  LineReader reader(fd);
  const bool watch = req.command == ControlCommand::watch;
  bool first = true;
  bool line_open = false;  // a refreshing watch line is on screen without its newline
  auto end_line = [&] {
    if (line_open) out << "\n" << std::flush;
    line_open = false;
  };
  for (;;) {
    std::string line;
    // The first reply must come within the timeout; a watch stream then runs without one.
    const auto st = reader.next(line, watch && !first ? -1 : timeout_ms, stop);
    if (st == LineReader::Status::stopped) {
      end_line();
      return 0;
    }
    if (st == LineReader::Status::timeout) {
      end_line();
      status_only();
      err << "nightskyctl: no reply within " << timeout_ms / 1000.0 << " s\n";
      return 1;
    }
    if (st == LineReader::Status::error) {
      end_line();
      status_only();
      err << "nightskyctl: reading the reply: " << reader.error_text() << "\n";
      return 1;
    }
    if (st == LineReader::Status::eof) {
      end_line();
      status_only();
      err << "nightskyctl: the daemon closed the connection" << (first ? " without replying" : "")
          << "\n";
      return 1;
    }
    if (line.find_first_not_of(" \t") == std::string::npos) continue;
    first = false;
    const auto reply = nlohmann::json::parse(line, nullptr, false);
    if (reply.is_discarded() || !reply.is_object() || !reply.contains("class")) {
      end_line();
      // (Such a line may be anything, bytes that are not UTF-8 included.)
      err << "nightskyctl: not a reply (JSON object with a \"class\"): "
          << sanitize_utf8(utf8_prefix(line, 200)) << "\n";
      return 1;
    }
    if (const auto msg = error_message(reply)) {
      end_line();
      status_only();
      if (req.json) out << line << "\n" << std::flush;
      err << "nightskyctl: " << *msg << "\n";
      return 1;
    }
    if (summary) {
      if (!status_reply) {
        status_reply = reply;
        continue;
      }
      out << format_status_summary(*status_reply, reply) << std::flush;
      return 0;
    }
    if (!watch) {
      print_reply(req, line, reply, out, err);
      return 0;
    }
    if (req.json) {
      out << line << "\n" << std::flush;
    } else if (tty) {
      out << "\r\033[2K" << format_watch_line(reply) << std::flush;  // refresh in place
      line_open = true;
    } else {
      out << format_watch_line(reply) << "\n" << std::flush;
    }
  }
}

}  // namespace nightsky::ctl
