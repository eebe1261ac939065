// The local control socket: a Unix stream socket, newline-delimited requests
// (control_request.hpp), one JSON object per reply line, each with a "class". Runs inside the
// daemon's EventLoop; every socket is non-blocking and every buffer is bounded, so no client can
// stall acquisition:
//   * at most max_clients connections, the last of them kept for the daemon's uid and root
//     (admit_client), so that other users' idle connections cannot lock the owner out; one more
//     gets an error line and is closed;
//   * a request longer than max_request_bytes gets an error line and the connection is closed;
//   * replies and watch lines queue per client up to client_queue_bytes; a client that lets its
//     queue grow past that (a watcher that stopped reading) is dropped, and so is one whose
//     queued output has not moved for idle_timeout (a silent watcher, or a client that stopped
//     reading its replies); a single reply longer than the queue is replaced by an error reply
//     (the client stays);
//   * while a client's earlier replies are still queued, its further requests are not read (it is
//     throttled by its own socket, not by the server's memory);
//   * a client that sends nothing for idle_timeout is closed, except watchers, which by design
//     only listen (as long as they read).
// The server parses and polices; what a command does is the daemon's ControlHandler.
#pragma once

#include "nightsky/daemon/layer.hpp"

#include <sys/types.h>

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include <nlohmann/json.hpp>

#include "nightsky/acquisition/acquisition_config.hpp"
#include "nightsky/control/control_protocol.hpp"
#include "nightsky/core/io_error.hpp"
#include "nightsky/core/unique_fd.hpp"
#include "nightsky/daemon/event_loop.hpp"

namespace nightsky {

/// The connecting process, from SO_PEERCRED (taken by the kernel at connect(); cannot be
/// forged by the client).
struct PeerCredentials {
  std::int32_t pid = 0;
  std::uint32_t uid = 0;
  std::uint32_t gid = 0;
};

/// True for root and for the daemon's own uid: who may run privileged commands (new-session).
bool is_privileged_peer(const PeerCredentials& peer, std::uint32_t daemon_uid);

/// Whether a new connection from `peer` is accepted while `connected` clients are: anyone below
/// max_clients - 1, only an is_privileged_peer() for the last slot (with max_clients 1 the one
/// slot is the owner's), nobody beyond.
bool admit_client(std::size_t connected, std::size_t max_clients, const PeerCredentials& peer,
                  std::uint32_t daemon_uid);

struct ControlClientInfo {
  std::uint64_t id = 0;  ///< unique per connection for the server's lifetime
  PeerCredentials peer;
};

class ControlServer;

/// The reply to one request, given later (ControlHandler::defer): a reply that is computed off
/// the loop's thread (the stats document) is sent when it is ready. Call one of the two, once, in
/// the loop's thread; after the client has gone (or the server), it does nothing. A copy does
/// not make a second reply: the first call counts.
class DeferredReply {
 public:
  /// As ControlHandler::handle's reply (the request's "id" is added here).
  void send(nlohmann::json reply) const;
  /// A reply already serialised: one compact JSON object with a non-error "class", without the
  /// request's "id" and without the newline (so one serialisation can answer many clients).
  /// Only for a request without an id (`has_id()`); with one, send() it.
  void send_line(std::shared_ptr<const std::string> line) const;
  bool has_id() const { return id_.has_value(); }

 private:
  friend class ControlServer;
  ControlServer* server_ = nullptr;
  std::weak_ptr<bool> life_;
  std::uint64_t client_ = 0;
  std::optional<nlohmann::json> id_;
  bool subscribes_ = false;  ///< a `watch`: a non-error reply makes the client a watcher
  std::shared_ptr<bool> done_ = std::make_shared<bool>(false);
};

/// What the daemon does with each request. Called in the loop's thread; must not block.
class ControlHandler {
 public:
  virtual ~ControlHandler() = default;
  /// The reply: a JSON object with a string "class" ({"class":"error","error":...} for a
  /// refusal). For `watch`, a non-error reply also subscribes the client to broadcast().
  /// An exception or a reply without "class" becomes an error reply; it never reaches the loop.
  virtual nlohmann::json handle(const ControlRequest& request, const ControlClientInfo& client) = 0;
  /// Asked first: true takes the request to be answered later through `later` (then handle()
  /// is not called; for `watch`, a non-error later reply subscribes the client to broadcast()).
  /// Until that reply, the client's further requests wait, so its replies stay in request order;
  /// other clients are served meanwhile. An exception counts as false.
  virtual bool defer(const ControlRequest& /*request*/, const ControlClientInfo& /*client*/,
                     const DeferredReply& /*later*/) {
    return false;
  }
};

struct ControlServerOptions {
  std::string path;                  ///< socket file
  std::uint32_t socket_mode = 0660;  ///< permission bits of the socket file
  std::size_t max_clients = 32;
  std::size_t max_request_bytes = 4096;
  std::size_t client_queue_bytes = 1 << 20;
  std::chrono::milliseconds idle_timeout{600'000};
  /// Commands only is_privileged_peer() clients may run; others get an error reply.
  std::vector<ControlCommand> privileged = {ControlCommand::new_session};
};

/// Options from the [daemon] section; `path` is the resolved socket path (daemon.socket, else
/// $RUNTIME_DIRECTORY/nightsky.sock, decided by the caller).
ControlServerOptions control_server_options(const DaemonConfig& d, std::string path);

/// Health of the socket, by reason (style.md: "health is data").
struct ControlServerCounters {
  std::uint64_t accepted = 0;
  std::uint64_t rejected_too_many = 0;  ///< over max_clients, or the reserved slot (below)
  std::uint64_t rejected_reserved = 0;  ///< of those: a non-owner refused the owner's last slot
  std::uint64_t requests = 0;           ///< lines answered (including error replies)
  std::uint64_t error_replies = 0;
  std::uint64_t dropped_oversize = 0;  ///< request over max_request_bytes
  std::uint64_t dropped_slow = 0;      ///< output queue over client_queue_bytes
  std::uint64_t dropped_stalled = 0;   ///< queued output that did not move for idle_timeout
  std::uint64_t oversize_replies = 0;  ///< replies over client_queue_bytes, sent as an error
  std::uint64_t deferred = 0;          ///< requests answered later (ControlHandler::defer)
  std::uint64_t closed_idle = 0;
  std::uint64_t accept_errors = 0;  ///< e.g. EMFILE; accepting pauses briefly
};

class ControlServer {
 public:
  /// Binds and listens on opts.path. An existing socket file is replaced only if nobody is
  /// listening on it (a connect attempt is refused); a live listener, or a path that is not a
  /// socket, is a failure that says so.
  static IoResult<std::unique_ptr<ControlServer>> start(EventLoop& loop, ControlServerOptions opts,
                                                        ControlHandler& handler);
  ControlServer(const ControlServer&) = delete;
  ControlServer& operator=(const ControlServer&) = delete;
  /// Closes every connection and removes the socket file, if it is still the one we bound.
  ~ControlServer();

  /// Sends `line` (compact JSON + '\n') to every watching client; call once a second.
  void broadcast(const nlohmann::json& line);

  std::size_t client_count() const { return clients_.size(); }
  std::size_t watcher_count() const;
  const ControlServerCounters& counters() const { return counters_; }
  const std::string& path() const { return opts_.path; }

 private:
  struct Client;
  friend class DeferredReply;
  ControlServer(EventLoop& loop, ControlServerOptions opts, ControlHandler& handler);

  IoResult<void> bind_and_listen();
  void on_listen_ready();
  void pause_accepting();
  void on_client_event(std::uint64_t id, IoEvents ev);
  void service(Client& c);  ///< reads, answers, writes as far as flow control allows
  void read_from(Client& c);
  void answer(Client& c, std::string_view line);
  /// The reply's id, size check and error count, then queued (answer and the deferred replies).
  void finish_reply(Client& c, const std::optional<nlohmann::json>& id, nlohmann::json reply);
  void finish_line(Client& c, const std::string& line);
  /// A deferred reply arrived: queued, and the client's next requests are served.
  void deferred_done(std::uint64_t client, const std::function<void(Client&)>& queue);
  void queue_text(Client& c, std::string_view text);
  void queue_json(Client& c, const nlohmann::json& j);
  void close_with_error(Client& c, std::string_view message);
  void flush(Client& c);
  void push(Client& c);  ///< flush + interest update, without answering more requests
  void update_interest(Client& c);
  void schedule_service(Client& c);
  void doom(Client& c);  ///< marks for closing at the next reap()
  void sweep_idle();
  void reap();

  EventLoop& loop_;
  ControlServerOptions opts_;
  ControlHandler& handler_;
  std::uint32_t daemon_uid_ = 0;
  UniqueFd listen_fd_;
  WatchId listen_watch_ = 0;
  bool listen_paused_ = false;
  TimerId idle_timer_ = 0;
  TimerId resume_timer_ = 0;
  dev_t bound_dev_ = 0;  ///< identity of the socket file we created, so the destructor
  ino_t bound_ino_ = 0;  ///< never unlinks a newer daemon's socket
  std::uint64_t next_client_id_ = 1;
  std::unordered_map<std::uint64_t, std::unique_ptr<Client>> clients_;
  int dispatch_depth_ = 0;  ///< >0 while inside a client callback: reap() waits until it ends
  ControlServerCounters counters_;
  /// Deferred work holds a weak_ptr to this, so it does nothing once the server is gone.
  std::shared_ptr<bool> life_ = std::make_shared<bool>(true);
};

}  // namespace nightsky
