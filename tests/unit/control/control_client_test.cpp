// nightskyctl's client library against a fake daemon on a socketpair or a temporary Unix socket:
// the request lines, reply parsing, error replies -> exit code and message, formatting.
#include "nightsky/control/control_client.hpp"

#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <ctime>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "nightsky/control/sessions_text.hpp"
#include "nightsky/control/stats_text.hpp"
#include "nightsky/core/utf8.hpp"
#include "support/status_reply.hpp"
#include "support/temp_files.hpp"

namespace {

namespace fs = std::filesystem;
using namespace nightsky;
using nlohmann::json;

/// A fake daemon on one end of a socketpair: reads one request line, records it, then writes
/// `replies` (each followed by '\n') and closes unless keep_open.
class FakeDaemon {
 public:
  FakeDaemon(std::vector<std::string> replies, bool keep_open = false) {
    int sv[2];
    EXPECT_EQ(socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, sv), 0);
    client_.reset(sv[0]);
    server_ = sv[1];
    thread_ = std::thread([this, replies = std::move(replies), keep_open] {
      std::string line;
      char c = 0;
      while (read(server_, &c, 1) == 1 && c != '\n') line += c;
      request_ = line;
      for (const auto& r : replies) {
        const std::string l = r + "\n";
        if (send(server_, l.data(), l.size(), MSG_NOSIGNAL) != static_cast<ssize_t>(l.size()))
          break;
      }
      if (keep_open) {
        while (read(server_, &c, 1) > 0) {
        }
      }
      close(server_);
    });
  }
  ~FakeDaemon() {
    client_.reset();  // a keep_open server ends when the client leaves
    if (thread_.joinable()) thread_.join();
  }
  int fd() const { return client_.get(); }
  /// The request line received (valid after the client is done).
  std::string request() {
    client_.reset();
    if (thread_.joinable()) thread_.join();
    return request_;
  }

 private:
  UniqueFd client_;
  int server_ = -1;
  std::thread thread_;
  std::string request_;
};

struct Run {
  int code = -1;
  std::string out, err;
};

Run run(FakeDaemon& d, ctl::CtlRequest req, bool tty = false) {
  std::ostringstream out, err;
  Run r;
  r.code = ctl::run_request(d.fd(), req, out, err, tty);
  r.out = out.str();
  r.err = err.str();
  return r;
}

ctl::CtlRequest request(ControlCommand c, std::string text = {}) {
  ctl::CtlRequest r;
  r.command = c;
  r.text = std::move(text);
  r.timeout = std::chrono::milliseconds(2000);
  return r;
}

TEST(CtlClient, RequestLines) {
  EXPECT_EQ(format_control_request(request(ControlCommand::stats)), "stats");
  EXPECT_EQ(format_control_request(request(ControlCommand::status)), "status");
  EXPECT_EQ(format_control_request(request(ControlCommand::watch)), "watch");
  EXPECT_EQ(format_control_request(request(ControlCommand::new_session)), "new-session");
  // mark goes as JSON, so quotes, leading blanks and newlines arrive intact on one line.
  const std::string text = "  focus \"adjusted\"\nby hand";
  const std::string line = format_control_request(request(ControlCommand::mark, text));
  EXPECT_EQ(line.find('\n'), std::string::npos);
  const auto j = json::parse(line);
  EXPECT_EQ(j["cmd"], "mark");
  EXPECT_EQ(j["text"], text);
}

TEST(CtlClient, StatusIsAlignedKeyValueLines) {
  const json reply = {{"class", "status"},         {"id", 3},
                      {"device", "/dev/ttyUSB0"},  {"link", {{"reconnects", 2}, {"bad_frames", 0}}},
                      {"identification", nullptr}, {"uptime_s", 12.5}};
  EXPECT_EQ(ctl::format_status_text(reply),
            "device           /dev/ttyUSB0\n"
            "identification   -\n"
            "link.bad_frames  0\n"
            "link.reconnects  2\n"
            "uptime_s         12.5\n");
  // The same when the daemon wraps the payload under its class name.
  const json wrapped = {{"class", "status"},
                        {"status", {{"device", "/dev/ttyUSB0"}, {"uptime_s", 12.5}}}};
  EXPECT_EQ(ctl::format_status_text(wrapped), "device    /dev/ttyUSB0\nuptime_s  12.5\n");
}

TEST(CtlClient, WatchLineIsCompact) {
  const json reply = {{"class", "watch"}, {"accepted", 120}, {"sigma", {{"x", 4.5}, {"y", 5.25}}}};
  EXPECT_EQ(ctl::format_watch_line(reply), "accepted=120 sigma.x=4.5 sigma.y=5.25");
}

TEST(CtlClient, DaemonWatchLineIsShort) {
  // DaemonWatch's keys (stats/daemon_status.hpp), with the widest values of a long night (14 h at
  // 10 Hz, a tenth rejected, outliers of up to 1000").
  const json reply = {{"class", "watch"},
                      {"t", "2026-12-18T20:00:01.123456789Z"},
                      {"accepted", 504000},
                      {"rejected", 50400},
                      {"cross_boresight_rms_arcsec", 7.0681234567},
                      {"z_std_arcsec", 55.0861234567},
                      {"verdict", "inconclusive"},
                      {"acquiring", true},
                      {"slots_missed", 1234},
                      {"last_sample",
                       {{"t", "2026-12-18T20:00:00.923456789Z"},
                        {"result", "outlier"},
                        {"error_arcsec", 999.994}}}};
  const std::string line = ctl::format_watch_line(reply);
  EXPECT_EQ(line,
            "20:00:01Z 504000 accepted 50400 rejected | xy rms 7.07\" z std 55.09\" | "
            "inconclusive | 1234 missed | last outlier 999.99\"");
  EXPECT_LE(line.size(), 120u) << line;
  json lost = reply;
  lost["acquiring"] = false;
  lost["slots_missed"] = 0;
  lost["last_sample"] = nullptr;
  lost["cross_boresight_rms_arcsec"] = nullptr;
  EXPECT_EQ(ctl::format_watch_line(lost),
            "20:00:01Z 504000 accepted 50400 rejected | xy rms - z std 55.09\" | "
            "inconclusive | device closed");
}

TEST(CtlClient, ErrorMessage) {
  EXPECT_EQ(ctl::error_message(json{{"class", "error"}, {"error", "boom"}}), "boom");
  EXPECT_FALSE(ctl::error_message(json{{"class", "status"}}));
}

using test::status_reply;  // support/status_reply.hpp

json committed_stats() {
  std::ifstream f(std::string(NIGHTSKY_TEST_DATA_DIR) + "/night-faults.expected.json");
  json doc = json::parse(f);
  doc["marks"] =
      json::array({{{"utc", "2026-12-13T13:00:00.000000000Z"}, {"t_ns", 1}, {"text", "dew"}}});
  doc["marks_total"] = 1203;
  return doc;
}

std::vector<std::string> lines_of(const std::string& s) {
  std::vector<std::string> out;
  std::istringstream in(s);
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

TEST(CtlClient, StatusSummaryIsShortAndSaysWhatMatters) {
  const json stats = committed_stats();
  const std::string text = ctl::format_status_summary(status_reply(), stats);
  const auto lines = lines_of(text);
  EXPECT_LE(lines.size(), 20u) << text;
  EXPECT_GE(lines.size(), 14u) << text;
  for (const auto& l : lines) EXPECT_LE(l.size(), 120u) << l;
  const auto has = [&](const std::string& want) { return text.find(want) != std::string::npos; };
  EXPECT_TRUE(has("Daemon         : nightskyd 0.9.0, pid 4242, up 1 h 02 min\n")) << text;
  EXPECT_TRUE(has("Device         : /dev/ttyUSB0, open, \"ST-16RT2 fw 3.1\", 1 reconnects\n"))
      << text;
  EXPECT_TRUE(has("Last reply     : 0.4 s ago (polling, every 1 s, 0 slots missed)\n")) << text;
  EXPECT_TRUE(
      has("Clock          : NOT synchronised (unsynchronised), estimated error 16 s, max 16 s: "
          "samples rejected (clock)\n"))
      << text;
  EXPECT_TRUE(has("Session        : 2026-12-13T12-34-56Z, started 2026-12-13T12:34:56Z, resumed\n"))
      << text;
  EXPECT_TRUE(has("Directory      : /var/lib/nightsky/default/2026-12-13T12-34-56Z\n")) << text;
  // Samples and rejections by reason, the figures with their intervals: from the stats document.
  const auto& smp = stats["samples"];
  std::string samples =
      "Samples        : " + std::to_string(smp["accepted"].get<int>()) + " accepted; rejected: ";
  EXPECT_TRUE(has(samples)) << text;
  EXPECT_TRUE(has(std::to_string(smp["rejected"]["crc"].get<int>()) + " crc")) << text;
  EXPECT_TRUE(has(std::to_string(smp["rejected"]["outlier"].get<int>()) + " outlier")) << text;
  EXPECT_FALSE(has(" 0 clock")) << text;  // reasons with no rejection are left out
  const auto& ex = stats["error_arcsec"]["x"];
  char want[160];
  std::snprintf(want, sizeof want, "Error x (std)  : %.3f\"  95 %% [%.3f, %.3f]\n",
                ex["std"].get<double>(), ex["std_ci95"][0].get<double>(),
                ex["std_ci95"][1].get<double>());
  EXPECT_TRUE(has(want)) << text;
  EXPECT_TRUE(has("Verdict        : " + stats["verdict"]["result"].get<std::string>() + " (x " +
                  stats["verdict"]["x"]["result"].get<std::string>()))
      << text;
  EXPECT_TRUE(has("Marks          : 1203, last 2026-12-13T13:00:00.000000000Z \"dew\"\n")) << text;
  EXPECT_TRUE(has("Socket         : 1 clients, 0 watchers, 12 requests\n")) << text;
}

TEST(CtlClient, StatusSummaryOfALostDeviceWithoutStats) {
  json st = status_reply();
  st["device"]["open"] = false;
  st["device"]["open_failures"] = 7;
  st["acquisition"]["last_reply_age_s"] = nullptr;
  for (const char* k : {"synchronised", "state", "esterror_s", "maxerror_s", "offset_s",
                        "frequency_ppm", "events_written"})
    st["clock"].erase(k);  // the clock not read yet
  st["clock"]["ok"] = nullptr;
  st["clock"]["read_errors"] = 3;
  const std::string text = ctl::format_status_summary(st, nullptr);
  EXPECT_NE(text.find("Device         : /dev/ttyUSB0, NOT OPEN (7 open failures)"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("Last reply     : none yet"), std::string::npos) << text;
  EXPECT_NE(text.find("Clock          : state unknown (3 read errors)"), std::string::npos) << text;
  EXPECT_EQ(text.find("Samples"), std::string::npos) << text;
  // A document missing everything still formats: one row naming the first missing key.
  EXPECT_NE(ctl::format_status_summary(json{{"class", "status"}}, json::object())
                .find("Daemon         : - (status document: `version` is missing)\n"),
            std::string::npos);
  // A renamed key is named, not shown as "-".
  json renamed = status_reply();
  renamed["device"]["opened"] = renamed["device"]["open"];
  renamed["device"].erase("open");
  EXPECT_EQ(ctl::format_status_summary(renamed, nullptr),
            "Daemon         : - (status document: `device.open` is missing)\n");
}

TEST(CtlClient, StatusSummaryShowsTheTrackerSilence) {
  const json stats = committed_stats();
  json st = status_reply();
  // Answering (support/status_reply.hpp: not silent, no warning yet, threshold 10 s).
  std::string text = ctl::format_status_summary(st, stats);
  EXPECT_NE(text.find("Tracker        : answering (no silence over 10 s)\n"), std::string::npos)
      << text;
  st["acquisition"]["silence_warnings"] = 2;
  text = ctl::format_status_summary(st, stats);
  EXPECT_NE(text.find("Tracker        : answering; 2 silences over 10 s this run\n"),
            std::string::npos)
      << text;

  // Silent now: for how long, since when (by this host's clock), the threshold, the count.
  st["acquisition"]["tracker_silent"] = true;
  st["acquisition"]["tracker_silent_s"] = 45.2;
  st["acquisition"]["silence_warnings"] = 3;
  text = ctl::format_status_summary(st, stats);
  std::smatch m;
  ASSERT_TRUE(std::regex_search(
      text, m,
      std::regex("Tracker        : SILENT for 45\\.2 s, since (\\d\\d):(\\d\\d):(\\d\\d)Z \\(no "
                 "valid reply; warned after 10 s; 3 silences this run\\)\n")))
      << text;
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  const int now_s = tm.tm_hour * 3600 + tm.tm_min * 60 + tm.tm_sec;
  const int since_s = std::stoi(m[1]) * 3600 + std::stoi(m[2]) * 60 + std::stoi(m[3]);
  const int ago_s = ((now_s - since_s) % 86400 + 86400) % 86400;
  EXPECT_GE(ago_s, 44) << text;
  EXPECT_LE(ago_s, 47) << text;
  const auto lines = lines_of(text);
  EXPECT_LE(lines.size(), 20u) << text;
  for (const auto& l : lines) EXPECT_LE(l.size(), 120u) << l;
  // The row sits with the acquisition, after "Last reply".
  EXPECT_LT(text.find("Last reply"), text.find("Tracker")) << text;
}

TEST(CtlClient, BytesThatAreNotUtf8ArePrintedAsValidUtf8) {
  const std::string bad = "ST-16RT2 \xff\xfe";
  const std::string replaced = "ST-16RT2 \xEF\xBF\xBD\xEF\xBF\xBD";
  json st = status_reply();
  st["device"]["identification"] = bad;
  st["device"]["node"] = "/dev/tty\xc3";  // a character cut short
  st["extra"] = json::array({bad, 1});    // an array is dumped
  st["\xfe key"] = 1;                     // a key

  const std::string flat = ctl::format_status_text(st);
  EXPECT_TRUE(is_valid_utf8(flat)) << flat;
  const auto line_of = [&](const std::string& key) {
    for (const auto& l : lines_of(flat))
      if (l.rfind(key + " ", 0) == 0) return l.substr(l.find_first_not_of(' ', key.size()));
    return std::string("(no line)");
  };
  EXPECT_EQ(line_of("device.identification"), replaced) << flat;
  EXPECT_EQ(line_of("device.node"), "/dev/tty\xEF\xBF\xBD") << flat;
  EXPECT_EQ(line_of("extra"), "[\"" + replaced + "\",1]") << flat;
  EXPECT_NE(flat.find("\xEF\xBF\xBD key"), std::string::npos) << flat;

  const std::string watch = ctl::format_watch_line(st);
  EXPECT_TRUE(is_valid_utf8(watch)) << watch;
  EXPECT_NE(watch.find("device.identification=" + replaced), std::string::npos) << watch;

  json stats = committed_stats();
  stats["marks"][0]["text"] = "d\xe9w";  // Latin-1
  // A long reason whose 57-byte cut falls inside a two-byte character.
  stats["verdict"]["reasons"] = json::array({std::string(56, 'a') + "\xc3\xa9\xc3\xa9 and more"});
  const std::string summary = ctl::format_status_summary(st, stats);
  EXPECT_TRUE(is_valid_utf8(summary)) << summary;
  EXPECT_NE(summary.find(", open, \"" + replaced + "\""), std::string::npos) << summary;
  EXPECT_NE(summary.find("\"d\xEF\xBF\xBDw\"\n"), std::string::npos) << summary;
  EXPECT_NE(summary.find("): " + std::string(56, 'a') + "...\n"), std::string::npos) << summary;

  const auto msg = ctl::error_message(json{{"class", "error"}, {"error", bad}});
  ASSERT_TRUE(msg);
  EXPECT_EQ(*msg, replaced);
  const auto msg2 = ctl::error_message(json{{"class", "error"}, {"error", json::array({bad})}});
  ASSERT_TRUE(msg2);
  EXPECT_EQ(*msg2, "[\"" + replaced + "\"]");

  const std::string sessions =
      ctl::format_sessions_text(json{{"class", "sessions"},
                                     {"sessions", json::array({{{"id", "2026-12-13T12-34-56Z"},
                                                                {"current", true},
                                                                {"verdict", json::array({bad})},
                                                                {"capture", bad}}})}});
  EXPECT_TRUE(is_valid_utf8(sessions)) << sessions;
  EXPECT_NE(sessions.find(replaced), std::string::npos) << sessions;

  // Over the socket: a line of such bytes is no reply, and is quoted as valid UTF-8.
  FakeDaemon d({"{\"class\":\"status\",\"status\":{\"x\":\"\xff\xfe\"}}"});
  const auto r = run(d, request(ControlCommand::status));
  EXPECT_EQ(r.code, 1);
  EXPECT_TRUE(is_valid_utf8(r.err)) << r.err;
  EXPECT_TRUE(is_valid_utf8(r.out)) << r.out;
  EXPECT_NE(r.err.find("not a reply"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("\"x\":\"\xEF\xBF\xBD\xEF\xBF\xBD\""), std::string::npos) << r.err;
}

TEST(CtlClient, StatusOverTheSocketAsksForStatusAndStats) {
  json stats = committed_stats();
  stats["class"] = "stats";
  FakeDaemon d({status_reply().dump(), stats.dump()});
  const auto r = run(d, request(ControlCommand::status));
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.out, ctl::format_status_summary(status_reply(), stats));
  EXPECT_EQ(r.err, "");
  EXPECT_EQ(d.request(), "status");  // the fake reads one line; "stats" follows it
  // --json: the full status document, unchanged, and nothing else asked for.
  FakeDaemon dj({status_reply().dump()});
  auto req = request(ControlCommand::status);
  req.json = true;
  const auto rj = run(dj, req);
  EXPECT_EQ(rj.code, 0) << rj.err;
  EXPECT_EQ(json::parse(rj.out), status_reply());
  // The stats reply missing: the status part is shown, and the failure said.
  FakeDaemon d2({status_reply().dump()});
  const auto r2 = run(d2, request(ControlCommand::status));
  EXPECT_EQ(r2.code, 1);
  EXPECT_NE(r2.out.find("Directory      : /var/lib"), std::string::npos) << r2.out;
  // (the fake closes with "stats" unread: a reset or an end of stream, both said)
  EXPECT_NE(r2.err.find("nightskyctl: "), std::string::npos) << r2.err;
}

TEST(CtlClient, ErrorReplyIsExitOneWithTheMessage) {
  FakeDaemon d({R"({"class":"error","error":"new-session is allowed only to uid 107"})"});
  const auto r = run(d, request(ControlCommand::new_session));
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(r.out, "");
  EXPECT_EQ(r.err, "nightskyctl: new-session is allowed only to uid 107\n");
  EXPECT_EQ(d.request(), "new-session");
}

TEST(CtlClient, JsonPrintsTheRawReply) {
  const std::string raw = R"({"class":"mark","ok":true})";
  FakeDaemon d({raw});
  auto req = request(ControlCommand::mark, "focus");
  req.json = true;
  const auto r = run(d, req);
  EXPECT_EQ(r.code, 0);
  EXPECT_EQ(r.out, raw + "\n");
  EXPECT_EQ(json::parse(d.request())["text"], "focus");
}

TEST(CtlClient, StatsUsesTheStatsTable) {
  std::ifstream f(std::string(NIGHTSKY_TEST_DATA_DIR) + "/night-faults.expected.json");
  json doc = json::parse(f);
  const std::string table = format_stats_text(doc);
  json reply = doc;
  reply["class"] = "stats";
  FakeDaemon d1({reply.dump()});
  const auto r1 = run(d1, request(ControlCommand::stats));
  EXPECT_EQ(r1.code, 0) << r1.err;
  EXPECT_EQ(r1.out, table);
  FakeDaemon d2({json{{"class", "stats"}, {"stats", doc}}.dump()});
  const auto r2 = run(d2, request(ControlCommand::stats));
  EXPECT_EQ(r2.out, table);
  // An incomplete document is shown as keys, not dereferenced blindly.
  FakeDaemon d3({json{{"class", "stats"}, {"samples", {{"accepted", 1}}}}.dump()});
  const auto r3 = run(d3, request(ControlCommand::stats));
  EXPECT_EQ(r3.code, 0);
  EXPECT_EQ(r3.out, "samples.accepted  1\n");
  EXPECT_NE(r3.err.find("not in the expected form"), std::string::npos);
}

TEST(CtlClient, StatsColumnTitlesSitOverTheirValues) {
  std::ifstream f(std::string(NIGHTSKY_TEST_DATA_DIR) + "/night-faults.expected.json");
  const std::string table = format_stats_text(json::parse(f));
  std::string header, row;
  for (const auto& l : lines_of(table)) {
    if (l.rfind("  error (arcsec)", 0) == 0) header = l;
    if (l.rfind("  x (cross-boresight)", 0) == 0) row = l;
  }
  ASSERT_FALSE(header.empty()) << table;
  ASSERT_FALSE(row.empty()) << table;
  // The first five values are numbers right-aligned under mean, rms, std, 3-sigma, max|e|.
  std::vector<std::size_t> ends;
  for (std::size_t i = 21; i < row.size() && ends.size() < 5; ++i)
    if (row[i] != ' ' && (i + 1 == row.size() || row[i + 1] == ' ')) ends.push_back(i + 1);
  ASSERT_EQ(ends.size(), 5u) << row;
  const char* titles[5] = {"mean", "rms", "std", "3-sigma", "max|e|"};
  for (std::size_t k = 0; k < 5; ++k) {
    const auto at = header.find(std::string(" ") + titles[k] + " ");
    ASSERT_NE(at, std::string::npos) << titles[k] << "\n" << header;
    EXPECT_EQ(at + 1 + std::string(titles[k]).size(), ends[k]) << titles[k] << "\n"
                                                               << header << "\n"
                                                               << row;
  }
  // The interval starts under its title, and n_eff ends where the row does.
  EXPECT_EQ(header.find("std 95 % interval"), row.find('[')) << header << "\n" << row;
  EXPECT_EQ(header.size(), row.size()) << header << "\n" << row;
}

TEST(CtlClient, BadRepliesAndSilenceAreErrors) {
  {
    FakeDaemon d({"this is not json"});
    const auto r = run(d, request(ControlCommand::status));
    EXPECT_EQ(r.code, 1);
    EXPECT_NE(r.err.find("not a reply"), std::string::npos);
  }
  {
    FakeDaemon d({R"({"no_class":1})"});
    EXPECT_EQ(run(d, request(ControlCommand::status)).code, 1);
  }
  {
    FakeDaemon d({});  // closes without replying
    const auto r = run(d, request(ControlCommand::stats));
    EXPECT_EQ(r.code, 1);
    EXPECT_NE(r.err.find("closed the connection without replying"), std::string::npos);
  }
  {
    FakeDaemon d({}, true);  // never answers
    auto req = request(ControlCommand::status);
    req.timeout = std::chrono::milliseconds(200);
    const auto r = run(d, req);
    EXPECT_EQ(r.code, 1);
    EXPECT_NE(r.err.find("no reply within 0.2 s"), std::string::npos) << r.err;
  }
}

TEST(CtlClient, WatchPlainAndRefreshing) {
  const std::vector<std::string> lines = {R"({"class":"watch","accepted":1})",
                                          R"({"class":"watch","accepted":2})"};
  {
    FakeDaemon d(lines);
    const auto r = run(d, request(ControlCommand::watch));
    EXPECT_EQ(r.out, "accepted=1\naccepted=2\n");
    EXPECT_EQ(r.code, 1) << "the daemon went away";
    EXPECT_EQ(d.request(), "watch");
  }
  {
    FakeDaemon d(lines);
    const auto r = run(d, request(ControlCommand::watch), true);
    EXPECT_EQ(r.out, "\r\033[2Kaccepted=1\r\033[2Kaccepted=2\n");
  }
  {
    // An error in the stream ends it with exit 1.
    FakeDaemon d({lines[0], R"({"class":"error","error":"shutting down"})"});
    const auto r = run(d, request(ControlCommand::watch));
    EXPECT_EQ(r.code, 1);
    EXPECT_EQ(r.err, "nightskyctl: shutting down\n");
  }
  {
    // A stop request (Ctrl-C) ends a watch with exit 0.
    FakeDaemon d({lines[0]}, true);
    std::atomic<bool> stop{false};
    std::ostringstream out, err;
    std::thread t([&] {
      std::this_thread::sleep_for(std::chrono::milliseconds(300));
      stop.store(true);
    });
    EXPECT_EQ(ctl::run_request(d.fd(), request(ControlCommand::watch), out, err, false, &stop), 0);
    t.join();
    EXPECT_EQ(out.str(), "accepted=1\n");
  }
}

class CtlSocketDir : public ::testing::Test {
 protected:
  void SetUp() override {
    scratch_ = std::make_unique<test::TempDir>("nightskyctl");
    dir_ = scratch_->path;
  }
  void TearDown() override { scratch_.reset(); }
  std::unique_ptr<test::TempDir> scratch_;
  /// A listening Unix socket at `path`.
  UniqueFd listen_at(const fs::path& path) {
    fs::create_directories(path.parent_path());
    UniqueFd fd(socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0));
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    std::snprintf(a.sun_path, sizeof a.sun_path, "%s", path.c_str());
    EXPECT_EQ(bind(fd.get(), reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
    EXPECT_EQ(listen(fd.get(), 4), 0);
    return fd;
  }
  fs::path dir_;
};

TEST_F(CtlSocketDir, ResolvesTheSocket) {
  const std::string run_dir = dir_.string();
  // An explicit path and $NIGHTSKY_SOCKET win, in that order, without looking.
  EXPECT_EQ(ctl::find_control_socket("/x.sock", "/y.sock", run_dir).value(), "/x.sock");
  EXPECT_EQ(ctl::find_control_socket("", "/y.sock", run_dir).value(), "/y.sock");
  // Nothing there: a clear error that says what to do.
  auto none = ctl::find_control_socket("", "", run_dir);
  ASSERT_FALSE(none);
  EXPECT_NE(none.error().find("pass --socket"), std::string::npos);
  // Exactly one (systemd's RuntimeDirectory=nightsky/%i): found.
  auto a = listen_at(dir_ / "ttyUSB0" / "nightsky.sock");
  EXPECT_EQ(ctl::find_control_socket("", nullptr, run_dir).value(),
            (dir_ / "ttyUSB0" / "nightsky.sock").string());
  // Two: an error naming both.
  auto b = listen_at(dir_ / "nightsky.sock");
  auto two = ctl::find_control_socket("", nullptr, run_dir);
  ASSERT_FALSE(two);
  EXPECT_NE(two.error().find("ttyUSB0/nightsky.sock"), std::string::npos) << two.error();
  EXPECT_NE(two.error().find("several"), std::string::npos);
}

TEST_F(CtlSocketDir, ConnectsAndTalksOverARealSocket) {
  const fs::path path = dir_ / "nightsky.sock";
  auto listener = listen_at(path);
  std::thread server([&] {
    UniqueFd c(accept(listener.get(), nullptr, nullptr));
    std::string line;
    char ch = 0;
    while (read(c.get(), &ch, 1) == 1 && ch != '\n') line += ch;
    const std::string reply = json{{"class", "status"}, {"request", line}}.dump() + "\n";
    EXPECT_EQ(write(c.get(), reply.data(), reply.size()), static_cast<ssize_t>(reply.size()));
  });
  auto fd = ctl::connect_unix(path.string(), std::chrono::milliseconds(2000));
  ASSERT_TRUE(fd) << fd.error();
  std::ostringstream out, err;
  auto req = request(ControlCommand::status);
  req.json = true;
  EXPECT_EQ(ctl::run_request(fd->get(), req, out, err, false), 0);
  server.join();
  EXPECT_EQ(json::parse(out.str())["request"], "status");
}

TEST_F(CtlSocketDir, ConnectErrorsSayWhatToCheck) {
  auto missing = ctl::connect_unix((dir_ / "absent.sock").string(), std::chrono::milliseconds(100));
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.error().find("is nightskyd running?"), std::string::npos) << missing.error();
  { auto stale = listen_at(dir_ / "stale.sock"); }  // closed: the file stays, nobody listens
  auto refused = ctl::connect_unix((dir_ / "stale.sock").string(), std::chrono::milliseconds(100));
  ASSERT_FALSE(refused);
  EXPECT_NE(refused.error().find("nothing is listening"), std::string::npos) << refused.error();
}

}  // namespace
