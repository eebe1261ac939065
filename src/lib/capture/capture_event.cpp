#include "nightsky/capture/capture_event.hpp"

#include <cmath>

#include <sys/timex.h>

#include <nlohmann/json.hpp>

#include "nightsky/core/json_text.hpp"
#include "nightsky/core/utf8.hpp"

namespace nightsky {

std::string_view clock_state_name(int state) {
  switch (state) {
    case TIME_OK:
      return "TIME_OK";
    case TIME_INS:
      return "TIME_INS";
    case TIME_DEL:
      return "TIME_DEL";
    case TIME_OOP:
      return "TIME_OOP";
    case TIME_WAIT:
      return "TIME_WAIT";
    case TIME_ERROR:
      return "TIME_ERROR";
    default:
      return "unknown";
  }
}

std::string_view to_string(SessionEvent::State s) {
  switch (s) {
    case SessionEvent::State::start:
      return "start";
    case SessionEvent::State::resume:
      return "resume";
    default:
      return "end";
  }
}

std::string_view to_string(LinkEvent::State s) {
  return s == LinkEvent::State::open ? "open" : "closed";
}

namespace {

// The clock record is written in a fixed key order (ordered_json: the order is for people); the
// others as nlohmann::json writes an object (keys sorted), as nightskyd always wrote them.
std::string format_clock(const ClockState& s) {
  nlohmann::ordered_json j;
  j["event"] = "clock";
  j["sync"] = s.synchronised;
  j["state"] = s.state;
  j["state_name"] = clock_state_name(s.state);
  j["esterror_s"] = s.esterror_s;
  j["maxerror_s"] = s.maxerror_s;
  j["offset_s"] = s.offset_s;
  j["frequency_ppm"] = s.frequency_ppm;
  j["status"] = s.status_bits;
  // dump() writes the shortest decimal that reads back to the same double.
  return json_text(j);
}

Expected<ClockState, std::string> parse_clock(const nlohmann::json& j) {
  ClockState s;
  std::string missing;
  auto note = [&](const char* key) { missing += missing.empty() ? key : std::string(", ") + key; };
  auto number = [&](const char* key, double& out) {
    const auto it = j.find(key);
    if (it == j.end() || !it->is_number()) return note(key);
    out = it->get<double>();
  };
  auto integer = [&](const char* key, int& out) {
    const auto it = j.find(key);
    if (it == j.end() || !it->is_number_integer()) return note(key);
    out = it->get<int>();
  };
  const auto sync = j.find("sync");
  if (sync == j.end() || !sync->is_boolean()) {
    note("sync");
  } else {
    s.synchronised = sync->get<bool>();
  }
  integer("state", s.state);
  integer("status", s.status_bits);
  number("esterror_s", s.esterror_s);
  number("maxerror_s", s.maxerror_s);
  number("offset_s", s.offset_s);
  number("frequency_ppm", s.frequency_ppm);
  if (!missing.empty()) return Unexpected{"clock event: missing or mistyped " + missing};
  return s;
}

std::string text_of(const nlohmann::json& j, const char* key) {
  const auto it = j.find(key);
  return it != j.end() && it->is_string() ? it->get<std::string>() : std::string{};
}

struct Writer {
  std::string operator()(const SessionEvent& e) const {
    nlohmann::json j = {{"event", "session"}, {"state", to_string(e.state)}};
    if (e.state != SessionEvent::State::end) {
      j["version"] = e.version;
      j["device"] = e.device;
      j["pid"] = e.pid;
    }
    if (!e.id.empty()) j["id"] = e.id;
    return json_text(j);
  }
  std::string operator()(const LinkEvent& e) const {
    nlohmann::json j = {{"event", "link"}, {"state", to_string(e.state)}};
    if (e.state == LinkEvent::State::open) {
      j["device"] = e.device;
      j["node"] = e.node;
    } else {
      j["reason"] = e.reason;
    }
    return json_text(j);
  }
  std::string operator()(const ClockEvent& e) const { return format_clock(e.clock); }
  std::string operator()(const ClockStepEvent& e) const {
    return json_text(nlohmann::json{
        {"event", "clock_step"}, {"step_s", e.step_s}, {"expected_ns", e.expected_ns}});
  }
  std::string operator()(const MarkEvent& e) const {
    return json_text(nlohmann::json{{"event", "mark"}, {"text", e.text}});
  }
  std::string operator()(const ConfigEvent& e) const {
    return json_text(nlohmann::json{{"event", "config"}, {"version", e.version}, {"toml", e.toml}});
  }
  std::string operator()(const UnknownEvent& e) const {
    return json_text(nlohmann::json{{"event", e.kind}});
  }
};

}  // namespace

std::string format_event(const CaptureEvent& event) {
  return std::visit(Writer{}, event);
}

Expected<CaptureEvent, std::string> parse_event(std::string_view text) {
  // A capture edited by hand or written by another tool may hold bytes that are not UTF-8; the
  // event still counts (its strings carry U+FFFD), rather than being dropped as malformed JSON.
  std::string repaired;
  if (!is_valid_utf8(text)) {
    repaired = sanitize_utf8(text);
    text = repaired;
  }
  const auto j = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded() || !j.is_object())
    return Unexpected{std::string("event: not a JSON object")};
  const auto kind_it = j.find("event");
  if (kind_it == j.end() || !kind_it->is_string())
    return Unexpected{std::string("event: no string \"event\" key")};
  const std::string kind = kind_it->get<std::string>();
  if (kind == "clock") {
    auto c = parse_clock(j);
    if (!c) return Unexpected{c.error()};
    return CaptureEvent{ClockEvent{c.value()}};
  }
  if (kind == "clock_step") {
    const auto st = j.find("step_s");
    if (st == j.end() || !st->is_number() || !std::isfinite(st->get<double>()))
      return Unexpected{std::string("clock_step event: missing or mistyped step_s")};
    ClockStepEvent e;
    e.step_s = st->get<double>();
    if (const auto x = j.find("expected_ns"); x != j.end() && x->is_number_integer())
      e.expected_ns = x->get<std::int64_t>();
    return CaptureEvent{e};
  }
  if (kind == "mark") return CaptureEvent{MarkEvent{text_of(j, "text")}};
  if (kind == "config") {
    const auto t = j.find("toml");
    if (t == j.end() || !t->is_string())
      return Unexpected{std::string("config event: missing or mistyped toml")};
    return CaptureEvent{ConfigEvent{text_of(j, "version"), t->get<std::string>()}};
  }
  if (kind == "link") {
    LinkEvent e;
    e.state = text_of(j, "state") == "closed" ? LinkEvent::State::closed : LinkEvent::State::open;
    e.device = text_of(j, "device");
    e.node = text_of(j, "node");
    e.reason = text_of(j, "reason");
    return CaptureEvent{e};
  }
  if (kind == "session") {
    SessionEvent e;
    const std::string st = text_of(j, "state");
    e.state = st == "resume" ? SessionEvent::State::resume
              : st == "end"  ? SessionEvent::State::end
                             : SessionEvent::State::start;
    e.version = text_of(j, "version");
    e.device = text_of(j, "device");
    if (const auto p = j.find("pid"); p != j.end() && p->is_number_integer())
      e.pid = p->get<long long>();
    e.id = text_of(j, "id");
    return CaptureEvent{e};
  }
  return CaptureEvent{UnknownEvent{kind}};
}

}  // namespace nightsky
