// libFuzzer target: the control socket's request parser (control/control_protocol.hpp), with
// arbitrary bytes as one request line. A request that parses is formatted the way nightskyctl
// sends it and must parse back to the same request; every text that can reach a reply (the mark
// text, an error message echoing the line) is written with nlohmann's strict dump(), which
// throws on text that is not UTF-8. Seeds: tests/fuzz/corpus_control/.
#include <cstdint>
#include <cstdio>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "nightsky/control/control_protocol.hpp"

#define NIGHTSKY_FUZZ_TARGET "fuzz_control"
#include "fuzz_check.hpp"

using nightsky::fuzz::check;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace nightsky;
  const std::string_view line(reinterpret_cast<const char*>(data), size);
  auto r = parse_control_request(line);
  if (!r) {
    check(r.error().errno_value == 0, "a bad request is not an OS error");
    check(!r.error().message.empty(), "a bad request says why");
    (void)control_error(r.error().message).dump();  // strict
    return 0;
  }
  check((r->command == ControlCommand::mark) == !r->text.empty(), "only mark has a text");
  // The daemon's reply to a mark echoes its text.
  (void)nlohmann::json{{"class", "ok"}, {"command", "mark"}, {"text", r->text}}.dump();
  if (r->id) (void)nlohmann::json{{"id", *r->id}}.dump();
  const std::string sent = format_control_request(*r);
  check(sent.find('\n') == std::string::npos, "a request is one line");
  auto back = parse_control_request(sent);
  check(back.has_value(), "what the client sends parses");
  check(back->command == r->command, "same command back");
  check(back->text == r->text, "same text back");
  return 0;
}
