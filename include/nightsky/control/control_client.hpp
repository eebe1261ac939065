// The client side of nightskyd's local control socket, behind nightskyctl:
// find the socket, send one request line, read newline-delimited JSON replies (each with a
// "class"; {"class":"error","error":"..."} is an error), and format them for a person.
// Formatting is pure (tested on documents); the I/O works on any connected stream descriptor, so
// tests drive it over a socketpair.
#pragma once

#include "nightsky/control/layer.hpp"

#include <atomic>
#include <chrono>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "nightsky/control/control_protocol.hpp"
#include "nightsky/core/result.hpp"
#include "nightsky/core/unique_fd.hpp"

namespace nightsky::ctl {

/// A request (control_protocol.hpp) and how the client shows its replies.
struct CtlRequest : ControlRequest {
  bool json = false;                        ///< print the raw JSON replies
  std::chrono::milliseconds timeout{5000};  ///< connect and each reply (not between watch lines)
};

/// Where the socket is: `explicit_path` if given, else `env_socket` ($NIGHTSKY_SOCKET) if
/// non-empty, else the one socket among run_dir/*/nightsky.sock and run_dir/nightsky.sock
/// (systemd's RuntimeDirectory=nightsky/%i). None or several: an error saying to pass --socket.
Expected<std::string, std::string> find_control_socket(
    const std::string& explicit_path, const char* env_socket,
    const std::string& run_dir = "/run/nightsky");

/// Connects to a Unix stream socket within `timeout`; the error text names the path and, for the
/// usual causes (absent, refused, permission), what to check.
Expected<UniqueFd, std::string> connect_unix(const std::string& path,
                                             std::chrono::milliseconds timeout);

// Formatting (pure).
/// The stats document inside a stats reply ({"class":"stats","stats":{...}} or the document
/// itself).
const nlohmann::json& stats_document(const nlohmann::json& reply);
/// Aligned "key  value" lines; nested objects flattened as dotted keys; "class" and "id" left out.
std::string format_status_text(const nlohmann::json& reply);
/// `nightskyctl status` for a person: at most 20 "Label : value" lines like `chronyc tracking`
/// (device and link, last reply age, clock, session, capture, samples and rejections, the
/// per-axis std with its 95 % interval, the verdict, marks). `stats` (the stats document, or
/// null) supplies the samples and the figures; without it those lines are left out.
std::string format_status_summary(const nlohmann::json& status, const nlohmann::json& stats);
/// One compact line ("key=value ..." of the flattened reply, no "class"/"id", no newline).
std::string format_watch_line(const nlohmann::json& reply);
/// The message of an error reply, nullopt for any other class.
std::optional<std::string> error_message(const nlohmann::json& reply);

/// Sends `req` over the connected stream `fd` and prints its replies to `out` (errors to `err`).
/// Returns the exit code: 0 on success, 1 on an error reply, a timeout, a broken connection or an
/// unparseable reply. Watch runs until the daemon closes the stream (exit 1: it went away) or
/// *stop becomes true (exit 0); `tty` selects the refreshing single-line view.
int run_request(int fd, const CtlRequest& req, std::ostream& out, std::ostream& err, bool tty,
                const std::atomic<bool>* stop = nullptr);

}  // namespace nightsky::ctl
