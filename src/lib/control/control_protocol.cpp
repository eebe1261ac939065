#include "nightsky/control/control_protocol.hpp"

#include <array>
#include <utility>

#include "nightsky/core/errno_text.hpp"
#include "nightsky/core/json_text.hpp"
#include "nightsky/core/utf8.hpp"

namespace nightsky {

namespace {

constexpr std::array<std::pair<ControlCommand, std::string_view>, 6> kCommands = {{
    {ControlCommand::stats, "stats"},
    {ControlCommand::status, "status"},
    {ControlCommand::watch, "watch"},
    {ControlCommand::mark, "mark"},
    {ControlCommand::new_session, "new-session"},
    {ControlCommand::sessions, "sessions"},
}};

constexpr std::string_view kBlanks = " \t\r\n";

std::string_view trim(std::string_view s) {
  const auto b = s.find_first_not_of(kBlanks);
  if (b == std::string_view::npos) return {};
  const auto e = s.find_last_not_of(kBlanks);
  return s.substr(b, e - b + 1);
}

Unexpected<IoError> unknown_command(std::string_view word) {
  std::string m = "unknown command \"" + std::string(word) + "\" (known:";
  for (const auto& [c, name] : kCommands) m.append(" ").append(name);
  m += ")";
  return Unexpected{plain_error(std::move(m))};
}

// The argument rule shared by both syntaxes.
IoResult<ControlRequest> finish(ControlCommand c, std::string text) {
  ControlRequest r;
  r.command = c;
  if (c == ControlCommand::mark) {
    if (text.empty()) return Unexpected{plain_error("mark needs a text: mark <text>")};
    r.text = std::move(text);
  } else if (!text.empty()) {
    return Unexpected{plain_error(std::string(to_string(c)) + " takes no argument")};
  }
  return r;
}

IoResult<ControlRequest> parse_json(std::string_view line) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(line);
  } catch (const nlohmann::json::exception& e) {
    // nlohmann reports syntax errors (parse_error) and numbers too large for a double
    // (out_of_range.406, {"cmd":7e777}) only as exceptions; turned into a value right here, as
    // every bad request line is an expected failure. The text quotes the bytes read up to the
    // error, which can end inside a multi-byte character: made text again. Both found by
    // tests/fuzz/fuzz_control.cpp.
    return Unexpected{
        plain_error(sanitize_utf8(std::string("malformed JSON request: ") + e.what()))};
  }
  if (!j.is_object())
    return Unexpected{plain_error("a JSON request must be an object with \"cmd\"")};
  const auto cmd = j.find("cmd");
  if (cmd == j.end() || !cmd->is_string()) {
    return Unexpected{plain_error("a JSON request needs \"cmd\" (a string)")};
  }
  const std::string word = cmd->get<std::string>();
  const auto c = parse_control_command(word);
  if (!c) return unknown_command(word);
  std::string text;
  std::optional<nlohmann::json> id;
  for (const auto& [key, value] : j.items()) {
    if (key == "cmd") continue;
    if (key == "text") {
      if (!value.is_string()) return Unexpected{plain_error("\"text\" must be a string")};
      text = value.get<std::string>();
    } else if (key == "id") {
      if (!value.is_primitive())
        return Unexpected{plain_error("\"id\" must be a string or a number")};
      id = value;
    } else {
      return Unexpected{plain_error("unknown key \"" + key + "\" in request")};
    }
  }
  auto r = finish(*c, std::move(text));
  if (r) r->id = std::move(id);
  return r;
}

}  // namespace

std::string_view to_string(ControlCommand c) {
  for (const auto& [cmd, name] : kCommands) {
    if (cmd == c) return name;
  }
  return "?";
}

std::optional<ControlCommand> parse_control_command(std::string_view word) {
  for (const auto& [cmd, name] : kCommands) {
    if (name == word) return cmd;
  }
  return std::nullopt;
}

IoResult<ControlRequest> parse_control_request(std::string_view line) {
  // A client's bytes (a mark typed in a Latin-1 terminal) become text here, before anything
  // echoes or stores them: ill-formed UTF-8 is replaced by U+FFFD (core/utf8.hpp), so a JSON
  // request with such bytes in a string parses too.
  std::string repaired;
  if (!is_valid_utf8(line)) {
    repaired = sanitize_utf8(line);
    line = repaired;
  }
  const std::string_view s = trim(line);
  if (s.empty()) return Unexpected{plain_error("empty request")};
  if (s.front() == '{' || s.front() == '[') return parse_json(s);
  const auto sp = s.find_first_of(" \t");
  const std::string_view word = s.substr(0, sp);
  const std::string_view rest =
      sp == std::string_view::npos ? std::string_view{} : trim(s.substr(sp));
  const auto c = parse_control_command(word);
  if (!c) return unknown_command(word);
  return finish(*c, std::string(rest));
}

std::string format_control_request(const ControlRequest& r) {
  if (r.command == ControlCommand::mark)
    return json_text(nlohmann::json{{"cmd", "mark"}, {"text", sanitize_utf8(r.text)}});
  return std::string(to_string(r.command));
}

nlohmann::json control_error(std::string_view message) {
  return nlohmann::json{{"class", "error"}, {"error", std::string(message)}};
}

}  // namespace nightsky
