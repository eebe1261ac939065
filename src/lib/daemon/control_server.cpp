#include "nightsky/daemon/control_server.hpp"

#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstddef>
#include <cstring>
#include <exception>

#include "nightsky/core/errno_text.hpp"

namespace nightsky {

namespace {

constexpr int kListenBacklog = 128;
constexpr std::size_t kReadChunk = 4096;
// Requests answered for one client before the others get a turn (the rest is deferred).
constexpr int kMaxLinesPerTurn = 64;
constexpr std::chrono::milliseconds kAcceptPause{200};

using Clock = std::chrono::steady_clock;

std::string_view trim(std::string_view s) {
  constexpr std::string_view kBlanks = " \t\r";
  const auto b = s.find_first_not_of(kBlanks);
  if (b == std::string_view::npos) return {};
  return s.substr(b, s.find_last_not_of(kBlanks) - b + 1);
}

// One reply line. Invalid UTF-8 (a mark text from a careless client, echoed back) is replaced
// rather than thrown: a reply must never take the loop down.
std::string to_line(const nlohmann::json& j) {
  std::string s = j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  s += '\n';
  return s;
}

nlohmann::json oversize_error(std::size_t bytes, std::size_t queue_bytes) {
  return control_error("the reply (" + std::to_string(bytes) +
                       " bytes) is longer than the client queue (" + std::to_string(queue_bytes) +
                       " bytes, daemon.client_queue_bytes)");
}

bool has_class(const nlohmann::json& j) {
  if (!j.is_object()) return false;
  const auto it = j.find("class");
  return it != j.end() && it->is_string();
}

}  // namespace

struct ControlServer::Client {
  ControlClientInfo info;
  UniqueFd fd;
  WatchId watch = 0;
  Interest interest = Interest::read;
  std::string in;   ///< bytes read, not yet answered (bounded, see read_from)
  std::string out;  ///< queued reply bytes; out[0, sent) already written
  std::size_t sent = 0;
  bool watching = false;
  bool eof = false;      ///< the client shut down its sending side
  bool closing = false;  ///< answer nothing more; close once `out` is written
  bool doomed = false;   ///< close at the next reap()
  bool service_scheduled = false;
  bool awaiting = false;  ///< a deferred reply is due: answer nothing more until it comes
  Clock::time_point last_input = Clock::now();
  Clock::time_point last_output = Clock::now();  ///< output queued on empty, or bytes sent

  std::size_t pending() const { return out.size() - sent; }
  bool has_line() const { return in.find('\n') != std::string::npos; }
};

bool is_privileged_peer(const PeerCredentials& peer, std::uint32_t daemon_uid) {
  return peer.uid == 0 || peer.uid == daemon_uid;
}

bool admit_client(std::size_t connected, std::size_t max_clients, const PeerCredentials& peer,
                  std::uint32_t daemon_uid) {
  if (connected >= max_clients) return false;
  if (connected + 1 < max_clients) return true;
  return is_privileged_peer(peer, daemon_uid);
}

ControlServerOptions control_server_options(const DaemonConfig& d, std::string path) {
  ControlServerOptions o;
  o.path = std::move(path);
  o.max_clients = d.max_clients;
  o.max_request_bytes = d.max_request_bytes;
  o.client_queue_bytes = d.client_queue_bytes;
  o.idle_timeout =
      std::chrono::milliseconds(static_cast<std::int64_t>(d.client_idle_timeout_s * 1e3));
  return o;
}

ControlServer::ControlServer(EventLoop& loop, ControlServerOptions opts, ControlHandler& handler)
    : loop_(loop), opts_(std::move(opts)), handler_(handler), daemon_uid_(::geteuid()) {}

IoResult<std::unique_ptr<ControlServer>> ControlServer::start(EventLoop& loop,
                                                              ControlServerOptions opts,
                                                              ControlHandler& handler) {
  if (opts.max_clients == 0 || opts.max_request_bytes == 0 || opts.client_queue_bytes == 0 ||
      opts.idle_timeout.count() <= 0) {
    return Unexpected{plain_error("control socket: limits must be positive")};
  }
  std::unique_ptr<ControlServer> s(new ControlServer(loop, std::move(opts), handler));
  if (auto b = s->bind_and_listen(); !b) return Unexpected{b.error()};
  ControlServer* self = s.get();
  auto w = loop.watch(s->listen_fd_.get(), Interest::read,
                      [self](IoEvents) { self->on_listen_ready(); });
  if (!w) return Unexpected{w.error()};
  s->listen_watch_ = *w;
  // Idle connections are found by a sweep, not a timer per client: a few dozen clients at most.
  const auto period = std::clamp<std::chrono::milliseconds>(
      s->opts_.idle_timeout / 4, std::chrono::milliseconds(10), std::chrono::milliseconds(1000));
  auto t = loop.add_timer(period, period, [self](std::uint64_t) { self->sweep_idle(); });
  if (!t) return Unexpected{t.error()};
  s->idle_timer_ = *t;
  return s;
}

ControlServer::~ControlServer() {
  loop_.cancel_timer(idle_timer_);
  loop_.cancel_timer(resume_timer_);
  loop_.unwatch(listen_watch_);
  for (auto& [id, c] : clients_) loop_.unwatch(c->watch);
  clients_.clear();
  listen_fd_.reset();
  struct stat st {};
  if (::lstat(opts_.path.c_str(), &st) == 0 && st.st_dev == bound_dev_ && st.st_ino == bound_ino_) {
    ::unlink(opts_.path.c_str());
  }
}

IoResult<void> ControlServer::bind_and_listen() {
  const std::string& path = opts_.path;
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  if (path.empty() || path.size() >= sizeof addr.sun_path) {
    return Unexpected{plain_error("control socket path \"" + path + "\" is empty or longer than " +
                                  std::to_string(sizeof addr.sun_path - 1) + " bytes")};
  }
  std::memcpy(addr.sun_path, path.c_str(), path.size() + 1);
  const auto* sa = reinterpret_cast<const sockaddr*>(&addr);
  const auto sa_len = static_cast<socklen_t>(sizeof addr);

  listen_fd_.reset(::socket(AF_UNIX, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0));
  if (!listen_fd_) return Unexpected{last_os_error("control socket: socket()")};

  for (int attempt = 0;; ++attempt) {
    // Created 0600 (umask 0177), widened to socket_mode below: never briefly wider than asked.
    // Changing the process umask is safe here: nightskyd binds before it starts its only other
    // thread (the background writer, which creates files).
    const mode_t old_umask = ::umask(0177);
    const int r = ::bind(listen_fd_.get(), sa, sa_len);
    const int err = errno;
    ::umask(old_umask);
    if (r == 0) break;
    if (err != EADDRINUSE || attempt > 0) {
      return Unexpected{os_error(err, "cannot bind control socket " + path)};
    }
    // Something is at the path. Replace it only if it is a socket nobody listens on: the
    // leftover of a daemon that was killed (a file of any other kind is never touched).
    struct stat st {};
    if (::lstat(path.c_str(), &st) != 0) {
      if (errno == ENOENT) continue;  // went away meanwhile
      return Unexpected{last_os_error("cannot inspect existing ", path)};
    }
    if (!S_ISSOCK(st.st_mode)) {
      return Unexpected{plain_error("control socket path " + path +
                                    " exists and is not a socket; not replacing it")};
    }
    UniqueFd probe(::socket(AF_UNIX, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0));
    if (!probe) return Unexpected{last_os_error("control socket: socket()")};
    if (::connect(probe.get(), sa, sa_len) == 0 || errno == EAGAIN || errno == EINPROGRESS) {
      // Accepted, or a listener whose backlog is full: alive either way.
      return Unexpected{
          IoError{EADDRINUSE, "another process is already listening on control socket " + path +
                                  " (a second nightskyd?)"}};
    }
    if (errno != ECONNREFUSED)
      return Unexpected{last_os_error("cannot probe existing socket ", path)};
    if (::unlink(path.c_str()) != 0 && errno != ENOENT) {
      return Unexpected{last_os_error("cannot remove stale control socket ", path)};
    }
  }
  if (::chmod(path.c_str(), static_cast<mode_t>(opts_.socket_mode)) != 0) {
    return Unexpected{last_os_error("cannot set the mode of control socket ", path)};
  }
  struct stat st {};
  if (::lstat(path.c_str(), &st) == 0) {
    bound_dev_ = st.st_dev;
    bound_ino_ = st.st_ino;
  }
  if (::listen(listen_fd_.get(), kListenBacklog) != 0) {
    return Unexpected{last_os_error("cannot listen on control socket ", path)};
  }
  return {};
}

void ControlServer::pause_accepting() {
  // Out of descriptors: the listening socket stays readable, so a level-triggered watch would
  // spin. Stop watching it for a moment instead.
  if (listen_paused_) return;
  listen_paused_ = true;
  (void)loop_.modify(listen_watch_, Interest::none);
  auto t = loop_.add_timer(kAcceptPause, std::chrono::nanoseconds(0), [this](std::uint64_t) {
    resume_timer_ = 0;
    listen_paused_ = false;
    (void)loop_.modify(listen_watch_, Interest::read);
  });
  if (t) resume_timer_ = *t;
}

void ControlServer::on_listen_ready() {
  if (listen_paused_) return;
  for (;;) {
    const int fd = ::accept4(listen_fd_.get(), nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
    if (fd < 0) {
      const int err = errno;
      if (is_would_block(err)) return;
      if (err == EINTR || err == ECONNABORTED) continue;
      ++counters_.accept_errors;
      if (err == EMFILE || err == ENFILE || err == ENOBUFS || err == ENOMEM) pause_accepting();
      return;
    }
    UniqueFd cfd(fd);
    PeerCredentials peer;
    ucred cred{};
    socklen_t len = sizeof cred;
    if (::getsockopt(cfd.get(), SOL_SOCKET, SO_PEERCRED, &cred, &len) == 0) {
      peer =
          PeerCredentials{static_cast<std::int32_t>(cred.pid), static_cast<std::uint32_t>(cred.uid),
                          static_cast<std::uint32_t>(cred.gid)};
    } else {
      // Unknown credentials must not pass as root (uid 0): use "nobody".
      peer = PeerCredentials{0, 65534, 65534};
    }
    if (!admit_client(clients_.size(), opts_.max_clients, peer, daemon_uid_)) {
      ++counters_.rejected_too_many;
      const bool reserved = clients_.size() < opts_.max_clients;
      if (reserved) ++counters_.rejected_reserved;
      const std::string line = to_line(control_error(
          "too many clients (at most " + std::to_string(opts_.max_clients) +
          (reserved ? ", the last one kept for uid " + std::to_string(daemon_uid_) + " and root"
                    : std::string{}) +
          "); try again later"));
      // Best effort: a fresh socket's buffer takes one short line. Closing right after is safe
      // on a Unix socket: the line is already in the peer's receive queue.
      [[maybe_unused]] const ssize_t n =
          ::send(cfd.get(), line.data(), line.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
      continue;
    }
    auto c = std::make_unique<Client>();
    c->info.id = next_client_id_++;
    c->info.peer = peer;
    const std::uint64_t id = c->info.id;
    auto w = loop_.watch(cfd.get(), Interest::read,
                         [this, id](IoEvents ev) { on_client_event(id, ev); });
    if (!w) {
      ++counters_.accept_errors;
      continue;
    }
    c->watch = *w;
    c->fd = std::move(cfd);
    ++counters_.accepted;
    clients_.emplace(id, std::move(c));
  }
}

void ControlServer::on_client_event(std::uint64_t id, IoEvents ev) {
  const auto it = clients_.find(id);
  if (it == clients_.end()) return;
  Client& c = *it->second;
  ++dispatch_depth_;
  if (ev.error() || ev.hangup()) {
    // EPOLLHUP on a Unix stream socket: the peer closed both directions; nothing we write
    // can arrive, and requests still buffered could not be answered.
    doom(c);
  } else {
    if (ev.readable()) read_from(c);
    service(c);
  }
  --dispatch_depth_;
  reap();
}

void ControlServer::read_from(Client& c) {
  // Read only when everything asked so far has been answered and handed to the kernel: a
  // client that does not read its replies stops being read, so `in` stays one chunk at most.
  if (c.doomed || c.eof || c.closing || c.awaiting || c.pending() > 0 || c.has_line()) return;
  char buf[kReadChunk];
  const ssize_t n = ::read(c.fd.get(), buf, sizeof buf);
  if (n > 0) {
    c.last_input = Clock::now();
    c.in.append(buf, static_cast<std::size_t>(n));
  } else if (n == 0) {
    c.eof = true;
    // `printf stats | nc -U ...`: a last request without its newline is still a request.
    if (!c.in.empty() && c.in.back() != '\n') c.in += '\n';
  } else if (!is_would_block(errno) && errno != EINTR) {
    doom(c);
  }
}

void ControlServer::service(Client& c) {
  int answered = 0;
  while (!c.doomed) {
    if (c.pending() > 0) {
      flush(c);
      if (c.doomed || c.pending() > 0) break;  // throttled until writable
    }
    if (c.closing || c.awaiting) break;
    const auto nl = c.in.find('\n');
    if (nl == std::string::npos) break;
    if (answered == kMaxLinesPerTurn) {
      schedule_service(c);
      break;
    }
    const std::string line = c.in.substr(0, nl);
    c.in.erase(0, nl + 1);
    if (line.size() > opts_.max_request_bytes) {
      ++counters_.dropped_oversize;
      close_with_error(
          c, "request longer than " + std::to_string(opts_.max_request_bytes) + " bytes; closing");
      continue;
    }
    answer(c, line);
    ++answered;
  }
  if (c.doomed) return;
  if (!c.closing && !c.has_line() && c.in.size() > opts_.max_request_bytes) {
    ++counters_.dropped_oversize;
    close_with_error(
        c, "request longer than " + std::to_string(opts_.max_request_bytes) + " bytes; closing");
    flush(c);
    if (c.doomed) return;
  }
  if (c.pending() == 0 && !c.awaiting && (c.closing || (c.eof && !c.has_line()))) {
    doom(c);  // said all there is to say
    return;
  }
  update_interest(c);
}

void ControlServer::answer(Client& c, std::string_view raw) {
  const std::string_view line = trim(raw);
  if (line.empty()) return;  // blank lines (a person pressing Enter in nc) are not requests
  ++counters_.requests;
  nlohmann::json reply;
  auto req = parse_control_request(line);
  if (!req) {
    reply = control_error(req.error().message);
  } else if (std::find(opts_.privileged.begin(), opts_.privileged.end(), req->command) !=
                 opts_.privileged.end() &&
             !is_privileged_peer(c.info.peer, daemon_uid_)) {
    reply = control_error(std::string(to_string(req->command)) + " is allowed only to uid " +
                          std::to_string(daemon_uid_) + " (the daemon's) or root; you are uid " +
                          std::to_string(c.info.peer.uid));
  } else {
    DeferredReply later;
    later.server_ = this;
    later.life_ = life_;
    later.client_ = c.info.id;
    later.id_ = req->id;
    later.subscribes_ = req->command == ControlCommand::watch;
    bool deferred = false;
    c.awaiting = true;  // a reply sent from inside defer() finds the client waiting for it
    try {
      deferred = handler_.defer(*req, c.info, later);
    } catch (const std::exception&) {
      deferred = false;
    }
    if (deferred) {
      ++counters_.deferred;
      return;
    }
    c.awaiting = false;
    try {
      reply = handler_.handle(*req, c.info);
    } catch (const std::exception& e) {
      // The handler is the daemon's code; a bug there must cost one reply, not the night.
      reply = control_error(std::string("internal error: ") + e.what());
    }
    if (!has_class(reply)) reply = control_error("internal error: reply without a \"class\"");
    if (req->command == ControlCommand::watch && reply["class"] != "error") c.watching = true;
  }
  finish_reply(c, req ? req->id : std::nullopt, std::move(reply));
}

void ControlServer::finish_reply(Client& c, const std::optional<nlohmann::json>& id,
                                 nlohmann::json reply) {
  if (id) reply["id"] = *id;
  std::string text = to_line(reply);
  if (text.size() > opts_.client_queue_bytes) {
    // It could never be queued: say so instead of dropping the client for it.
    ++counters_.oversize_replies;
    nlohmann::json err = oversize_error(text.size(), opts_.client_queue_bytes);
    if (id) err["id"] = *id;
    reply = std::move(err);
    text = to_line(reply);
  }
  if (reply["class"] == "error") ++counters_.error_replies;
  queue_text(c, text);
}

void ControlServer::finish_line(Client& c, const std::string& line) {
  std::string text = line + '\n';
  if (text.size() > opts_.client_queue_bytes) {
    ++counters_.oversize_replies;
    ++counters_.error_replies;
    text = to_line(oversize_error(text.size(), opts_.client_queue_bytes));
  }
  queue_text(c, text);
}

void ControlServer::deferred_done(std::uint64_t client, const std::function<void(Client&)>& queue) {
  const auto it = clients_.find(client);
  if (it == clients_.end()) return;
  Client& c = *it->second;
  ++dispatch_depth_;
  if (!c.doomed && c.awaiting) {
    c.awaiting = false;
    queue(c);
    if (dispatch_depth_ == 1) {
      service(c);  // the reply goes out, and the requests that waited for it are answered
    } else {
      schedule_service(c);  // sent from inside defer(): served after the current request
    }
  }
  --dispatch_depth_;
  reap();
}

void DeferredReply::send(nlohmann::json reply) const {
  if (*done_ || life_.expired()) return;
  *done_ = true;
  if (!has_class(reply)) reply = control_error("internal error: reply without a \"class\"");
  const bool subscribe = subscribes_ && reply["class"] != "error";
  server_->deferred_done(client_, [&](ControlServer::Client& c) {
    server_->finish_reply(c, id_, std::move(reply));
    if (subscribe && !c.doomed) c.watching = true;
  });
}

void DeferredReply::send_line(std::shared_ptr<const std::string> line) const {
  if (*done_ || life_.expired()) return;
  if (id_ || !line) {  // a contract violation: answer anyway, through the JSON path
    send(line ? nlohmann::json::parse(*line, nullptr, false) : nlohmann::json());
    return;
  }
  *done_ = true;
  server_->deferred_done(client_, [&](ControlServer::Client& c) {
    server_->finish_line(c, *line);
    if (subscribes_ && !c.doomed) c.watching = true;  // a line: a non-error class (contract)
  });
}

void ControlServer::queue_text(Client& c, std::string_view text) {
  if (c.doomed) return;
  if (c.pending() + text.size() > opts_.client_queue_bytes) {
    ++counters_.dropped_slow;
    doom(c);
    return;
  }
  if (c.pending() == 0) c.last_output = Clock::now();  // the stall clock starts now
  if (c.sent > 0 && c.sent >= c.out.size() / 2) {      // reclaim the written front now and then
    c.out.erase(0, c.sent);
    c.sent = 0;
  }
  c.out.append(text);
}

void ControlServer::queue_json(Client& c, const nlohmann::json& j) {
  queue_text(c, to_line(j));
}

void ControlServer::close_with_error(Client& c, std::string_view message) {
  queue_json(c, control_error(message));
  c.closing = true;
  c.in.clear();
}

void ControlServer::flush(Client& c) {
  while (!c.doomed && c.pending() > 0) {
    const ssize_t n =
        ::send(c.fd.get(), c.out.data() + c.sent, c.pending(), MSG_NOSIGNAL | MSG_DONTWAIT);
    if (n > 0) {
      c.sent += static_cast<std::size_t>(n);
      c.last_output = Clock::now();
    } else if (n < 0 && errno == EINTR) {
      continue;
    } else if (n < 0 && is_would_block(errno)) {
      break;
    } else {
      doom(c);  // EPIPE, ECONNRESET: the client left
    }
  }
  if (c.pending() == 0) {
    c.out.clear();
    c.sent = 0;
  }
}

void ControlServer::push(Client& c) {
  // Writes what is queued without answering further requests: broadcast() and the idle sweep
  // use this, so a handler that broadcasts cannot recurse into itself.
  flush(c);
  if (c.doomed) return;
  if (c.closing && c.pending() == 0) {
    doom(c);
    return;
  }
  update_interest(c);
}

void ControlServer::update_interest(Client& c) {
  const bool want_read = !c.eof && !c.closing && !c.awaiting && c.pending() == 0 && !c.has_line();
  const bool want_write = c.pending() > 0;
  const Interest want = want_read && want_write ? Interest::read_write
                        : want_read             ? Interest::read
                        : want_write            ? Interest::write
                                                : Interest::none;
  if (want == c.interest) return;
  if (loop_.modify(c.watch, want)) {
    c.interest = want;
  } else {
    doom(c);
  }
}

void ControlServer::schedule_service(Client& c) {
  if (c.service_scheduled) return;
  c.service_scheduled = true;
  const std::uint64_t id = c.info.id;
  loop_.defer([this, id, life = std::weak_ptr<bool>(life_)] {
    if (life.expired()) return;
    const auto it = clients_.find(id);
    if (it == clients_.end()) return;
    it->second->service_scheduled = false;
    ++dispatch_depth_;
    service(*it->second);
    --dispatch_depth_;
    reap();
  });
}

void ControlServer::doom(Client& c) {
  c.doomed = true;
  c.watching = false;
}

void ControlServer::broadcast(const nlohmann::json& line) {
  const std::string text = to_line(line);
  ++dispatch_depth_;
  for (auto& [id, c] : clients_) {
    if (!c->watching || c->doomed || c->closing) continue;
    queue_text(*c, text);
    push(*c);
  }
  --dispatch_depth_;
  reap();
}

std::size_t ControlServer::watcher_count() const {
  return static_cast<std::size_t>(std::count_if(
      clients_.begin(), clients_.end(), [](const auto& kv) { return kv.second->watching; }));
}

void ControlServer::sweep_idle() {
  const auto now = Clock::now();
  ++dispatch_depth_;
  for (auto& [id, c] : clients_) {
    if (c->doomed) continue;
    if (c->pending() > 0 && now - c->last_output >= opts_.idle_timeout) {
      // Its output has not moved for the idle timeout: a watcher that never reads (exempt from
      // the input rule below), or a client that stopped reading its replies.
      ++counters_.dropped_stalled;
      doom(*c);
      continue;
    }
    if (c->watching || c->closing || c->awaiting) continue;
    if (now - c->last_input < opts_.idle_timeout) continue;
    ++counters_.closed_idle;
    close_with_error(
        *c, "idle for " + std::to_string(opts_.idle_timeout.count() / 1000) + " s; closing");
    push(*c);
  }
  --dispatch_depth_;
  reap();
}

void ControlServer::reap() {
  if (dispatch_depth_ > 0) return;
  for (auto it = clients_.begin(); it != clients_.end();) {
    if (it->second->doomed) {
      loop_.unwatch(it->second->watch);
      it = clients_.erase(it);  // closes the descriptor
    } else {
      ++it;
    }
  }
}

}  // namespace nightsky
