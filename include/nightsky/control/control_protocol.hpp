// The local control socket's protocol, the one definition that nightskyd (the server) and
// nightskyctl (the client) share; no I/O here.
//
// A line is either a bare word with an optional argument,
//     stats | status | watch | sessions | new-session | mark <text>
// or a JSON object,
//     {"cmd":"mark","text":"focus adjusted"}   {"cmd":"stats","id":7}
// where an optional "id" (any JSON scalar) is echoed in the reply so a client can match replies
// to pipelined requests. Anything else is an error the server answers with
// {"class":"error","error":"..."}; the connection stays open.
#pragma once

#include "nightsky/control/layer.hpp"

#include <optional>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "nightsky/core/io_error.hpp"

namespace nightsky {

enum class ControlCommand { stats, status, watch, mark, new_session, sessions };

/// "stats", "status", "watch", "mark", "new-session", "sessions".
std::string_view to_string(ControlCommand c);
std::optional<ControlCommand> parse_control_command(std::string_view word);

struct ControlRequest {
  ControlCommand command = ControlCommand::stats;
  std::string text;                  ///< mark's annotation (non-empty for mark, else empty)
  std::optional<nlohmann::json> id;  ///< JSON requests' "id", echoed in the reply
};

/// The request line a client sends (without '\n'): a bare word, or for mark a JSON object (so any
/// text, quotes or leading blanks included, arrives intact). parse_control_request() reads it
/// back to the same request.
std::string format_control_request(const ControlRequest& r);

/// Parses one line (without its '\n'; a trailing '\r' and surrounding blanks are ignored).
/// A blank line is an error too: the server skips blank lines before calling this.
IoResult<ControlRequest> parse_control_request(std::string_view line);

/// {"class":"error","error":message}
nlohmann::json control_error(std::string_view message);

}  // namespace nightsky
