// ControlServer over real Unix sockets. Everything runs in the test's thread: clients are
// non-blocking sockets, and the event loop is pumped while a client waits for its reply, which
// is exactly how the daemon's single thread serves them.
#include "nightsky/daemon/control_server.hpp"
#include "nightsky/daemon/control_commands.hpp"
#include "support/temp_files.hpp"

#include <fcntl.h>
#include <stdlib.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace nightsky {
namespace {

using namespace std::chrono_literals;
using Json = nlohmann::json;

class RecordingHandler : public ControlHandler {
 public:
  Json handle(const ControlRequest& r, const ControlClientInfo& client) override {
    requests.push_back(r);
    clients.push_back(client);
    if (throw_next) {
      throw_next = false;
      throw std::runtime_error("boom");
    }
    if (no_class_next) {
      no_class_next = false;
      return Json{{"value", 1}};
    }
    Json j{{"class", std::string(to_string(r.command))}, {"n", requests.size()}};
    if (r.command == ControlCommand::mark) j["text"] = r.text;
    if (r.command == ControlCommand::stats) j["pad"] = std::string(stats_padding, 'x');
    return j;
  }
  bool defer(const ControlRequest& r, const ControlClientInfo&,
             const DeferredReply& later) override {
    const bool later_one = (defer_stats && r.command == ControlCommand::stats) ||
                           (defer_watch && r.command == ControlCommand::watch);
    if (!later_one) return false;
    requests.push_back(r);
    deferred.push_back(later);
    return true;
  }
  bool defer_stats = false;  ///< stats are answered later, through `deferred`
  bool defer_watch = false;  ///< watch too (nightskyd: its first line from the back's counts)
  std::vector<DeferredReply> deferred;
  std::vector<ControlRequest> requests;
  std::vector<ControlClientInfo> clients;
  bool throw_next = false;
  bool no_class_next = false;
  std::size_t stats_padding = 0;
};

/// A scratch directory for the sockets (test::TempDir), with `dir / "name"` paths.
struct SocketDir : test::TempDir {
  SocketDir() : test::TempDir("nightsky-ctl") {}
  std::string operator/(const std::string& name) const { return path + "/" + name; }
};

UniqueFd connect_to(const std::string& path) {
  UniqueFd fd(::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0));
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  std::strncpy(addr.sun_path, path.c_str(), sizeof addr.sun_path - 1);
  if (::connect(fd.get(), reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) return UniqueFd();
  ::fcntl(fd.get(), F_SETFL, ::fcntl(fd.get(), F_GETFL) | O_NONBLOCK);
  return fd;
}

class ControlServerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto l = EventLoop::create();
    ASSERT_TRUE(l);
    loop = std::move(l).value();
    opts.path = dir / "nightsky.sock";
  }

  void start() { start(handler); }
  void start(ControlHandler& h) {
    auto s = ControlServer::start(*loop, opts, h);
    ASSERT_TRUE(s) << s.error().message;
    server = std::move(s).value();
  }

  struct Client {
    UniqueFd fd;
    std::string buffer;
    bool eof = false;
  };

  Client connect() {
    Client c;
    c.fd = connect_to(opts.path);
    EXPECT_TRUE(c.fd.valid()) << std::strerror(errno);
    return c;
  }

  static void send(Client& c, const std::string& text) {
    ASSERT_EQ(::send(c.fd.get(), text.data(), text.size(), MSG_NOSIGNAL),
              static_cast<ssize_t>(text.size()));
  }

  // Drains whatever the server has sent, without waiting.
  static void drain(Client& c) {
    char buf[65536];
    for (;;) {
      const ssize_t n = ::read(c.fd.get(), buf, sizeof buf);
      if (n > 0) {
        c.buffer.append(buf, static_cast<std::size_t>(n));
      } else {
        if (n == 0 || (errno != EAGAIN && errno != EWOULDBLOCK)) c.eof = true;
        return;
      }
    }
  }

  void pump(std::chrono::milliseconds for_how_long) {
    const auto end = std::chrono::steady_clock::now() + for_how_long;
    while (std::chrono::steady_clock::now() < end) ASSERT_TRUE(loop->run_once(5ms));
  }

  // The next reply line, pumping the server meanwhile; nullopt on EOF or timeout.
  std::optional<Json> reply(Client& c, std::chrono::milliseconds timeout = 2000ms) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    for (;;) {
      const auto nl = c.buffer.find('\n');
      if (nl != std::string::npos) {
        const std::string line = c.buffer.substr(0, nl);
        c.buffer.erase(0, nl + 1);
        return Json::parse(line);
      }
      if (c.eof || std::chrono::steady_clock::now() > end) return std::nullopt;
      EXPECT_TRUE(loop->run_once(5ms));
      drain(c);
    }
  }

  // True once the server has closed the connection (pending lines are left in the buffer).
  bool closed_by_server(Client& c, std::chrono::milliseconds timeout = 2000ms) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (!c.eof && std::chrono::steady_clock::now() < end) {
      EXPECT_TRUE(loop->run_once(5ms));
      drain(c);
    }
    return c.eof;
  }

  SocketDir dir;
  std::unique_ptr<EventLoop> loop;
  ControlServerOptions opts;
  RecordingHandler handler;
  std::unique_ptr<ControlServer> server;
};

TEST_F(ControlServerTest, AnswersBareWordAndJsonRequests) {
  start();
  Client c = connect();
  send(c, "stats\n");
  auto r1 = reply(c);
  ASSERT_TRUE(r1);
  EXPECT_EQ((*r1)["class"], "stats");

  send(c, "mark focus adjusted\n{\"cmd\":\"mark\",\"text\":\"dew heater on\",\"id\":\"m2\"}\n");
  auto r2 = reply(c);
  auto r3 = reply(c);
  ASSERT_TRUE(r2 && r3);
  EXPECT_EQ((*r2)["text"], "focus adjusted");
  EXPECT_EQ((*r3)["text"], "dew heater on");
  EXPECT_EQ((*r3)["id"], "m2");  // echoed
  ASSERT_EQ(handler.requests.size(), 3u);
  EXPECT_EQ(handler.requests[1].command, ControlCommand::mark);

  // Blank lines are skipped, CRLF is accepted.
  send(c, "\r\n\nstatus\r\n");
  auto r4 = reply(c);
  ASSERT_TRUE(r4);
  EXPECT_EQ((*r4)["class"], "status");
  EXPECT_EQ(server->counters().requests, 4u);
}

TEST_F(ControlServerTest, MalformedRequestsGetErrorRepliesAndTheConnectionStays) {
  start();
  Client c = connect();
  send(c, "{\"cmd\":\"stats\"\nreboot\n{\"cmd\":\"mark\"}\n");
  for (const char* needle : {"malformed JSON", "unknown command", "mark needs a text"}) {
    auto r = reply(c);
    ASSERT_TRUE(r) << needle;
    EXPECT_EQ((*r)["class"], "error");
    EXPECT_NE((*r)["error"].get<std::string>().find(needle), std::string::npos) << *r;
  }
  EXPECT_TRUE(handler.requests.empty());  // the handler never saw them
  send(c, "stats\n");
  auto ok = reply(c);
  ASSERT_TRUE(ok);
  EXPECT_EQ((*ok)["class"], "stats");
  EXPECT_EQ(server->counters().error_replies, 3u);
}

TEST_F(ControlServerTest, HandlerFaultsBecomeErrorReplies) {
  start();
  Client c = connect();
  handler.throw_next = true;
  send(c, "status\n");
  auto r = reply(c);
  ASSERT_TRUE(r);
  EXPECT_EQ((*r)["class"], "error");
  EXPECT_NE((*r)["error"].get<std::string>().find("boom"), std::string::npos);
  handler.no_class_next = true;
  send(c, "status\n");
  auto r2 = reply(c);
  ASSERT_TRUE(r2);
  EXPECT_EQ((*r2)["class"], "error");
  send(c, "status\n");
  auto r3 = reply(c);
  ASSERT_TRUE(r3);
  EXPECT_EQ((*r3)["class"], "status");
}

TEST_F(ControlServerTest, ServesConcurrentClientsInOrder) {
  start();
  constexpr int kClients = 20;
  constexpr int kRequests = 5;
  std::vector<Client> clients;
  for (int i = 0; i < kClients; ++i) clients.push_back(connect());
  // Interleave: every client has requests in flight at once.
  for (int k = 0; k < kRequests; ++k) {
    for (int i = 0; i < kClients; ++i) {
      send(clients[static_cast<std::size_t>(i)],
           "{\"cmd\":\"status\",\"id\":" + std::to_string(i * 100 + k) + "}\n");
    }
  }
  for (int i = 0; i < kClients; ++i) {
    for (int k = 0; k < kRequests; ++k) {
      auto r = reply(clients[static_cast<std::size_t>(i)]);
      ASSERT_TRUE(r) << "client " << i << " request " << k;
      EXPECT_EQ((*r)["id"], i * 100 + k);
    }
  }
  EXPECT_EQ(handler.requests.size(), static_cast<std::size_t>(kClients * kRequests));
  EXPECT_EQ(server->client_count(), static_cast<std::size_t>(kClients));
}

TEST_F(ControlServerTest, PipelinedRequestsWithLargeRepliesAreThrottledNotDropped) {
  opts.client_queue_bytes = 64 * 1024;
  handler.stats_padding = 20'000;  // 200 replies = 4 MB, far over the queue limit
  start();
  Client c = connect();
  std::string burst;
  for (int i = 0; i < 200; ++i) burst += "stats\n";
  send(c, burst);
  for (int i = 0; i < 200; ++i) {
    auto r = reply(c);
    ASSERT_TRUE(r) << "reply " << i;
    EXPECT_EQ((*r)["class"], "stats");
  }
  EXPECT_EQ(server->counters().dropped_slow, 0u);
}

TEST_F(ControlServerTest, OversizeRequestGetsAnErrorAndIsClosed) {
  start();
  Client big = connect();
  Client other = connect();
  send(big, std::string(5000, 'a'));  // no newline, over 4096
  auto r = reply(big);
  ASSERT_TRUE(r);
  EXPECT_EQ((*r)["class"], "error");
  EXPECT_NE((*r)["error"].get<std::string>().find("longer than 4096"), std::string::npos);
  EXPECT_TRUE(closed_by_server(big));
  EXPECT_EQ(server->counters().dropped_oversize, 1u);

  // A long line with its newline is just as oversize.
  Client big2 = connect();
  send(big2, "mark " + std::string(4100, 'b') + "\n");
  auto r2 = reply(big2);
  ASSERT_TRUE(r2);
  EXPECT_EQ((*r2)["class"], "error");
  EXPECT_TRUE(closed_by_server(big2));

  send(other, "status\n");
  auto ok = reply(other);
  ASSERT_TRUE(ok);
  EXPECT_EQ((*ok)["class"], "status");
}

TEST_F(ControlServerTest, AWatcherThatNeverReadsIsDroppedAndOthersAreServed) {
  opts.client_queue_bytes = 64 * 1024;
  start();
  Client deaf = connect();
  Client watcher = connect();
  Client other = connect();
  send(deaf, "watch\n");
  send(watcher, "watch\n");
  pump(20ms);
  ASSERT_EQ(server->watcher_count(), 2u);
  auto first = reply(watcher);
  ASSERT_TRUE(first);
  EXPECT_EQ((*first)["class"], "watch");

  const Json line{{"class", "watch"}, {"pad", std::string(2000, 'w')}};
  int broadcasts = 0;
  while (server->counters().dropped_slow == 0 && broadcasts < 5000) {
    server->broadcast(line);
    ++broadcasts;
    ASSERT_TRUE(loop->run_once(0ms));
    drain(watcher);  // this watcher keeps up
    watcher.buffer.clear();
  }
  EXPECT_EQ(server->counters().dropped_slow, 1u);
  EXPECT_EQ(server->watcher_count(), 1u);
  // The socket buffers (hundreds of kB) plus the 64 kB queue, at ~2 kB a line.
  EXPECT_GT(broadcasts, 32);

  send(other, "status\n");
  auto ok = reply(other);
  ASSERT_TRUE(ok);
  EXPECT_EQ((*ok)["class"], "status");
  server->broadcast(line);
  auto still = reply(watcher);
  ASSERT_TRUE(still);
  EXPECT_EQ((*still)["class"], "watch");
  EXPECT_EQ(server->client_count(), 2u);
}

TEST_F(ControlServerTest, TooManyClientsGetAnErrorLineAndAreClosed) {
  opts.max_clients = 2;
  start();
  Client a = connect();
  Client b = connect();
  pump(20ms);
  Client c = connect();
  auto r = reply(c);
  ASSERT_TRUE(r);
  EXPECT_EQ((*r)["class"], "error");
  EXPECT_NE((*r)["error"].get<std::string>().find("too many clients"), std::string::npos);
  EXPECT_TRUE(closed_by_server(c));
  EXPECT_EQ(server->counters().rejected_too_many, 1u);
  EXPECT_EQ(server->client_count(), 2u);

  // A slot frees when a client leaves.
  a.fd.reset();
  pump(20ms);
  Client d = connect();
  send(d, "status\n");
  auto ok = reply(d);
  ASSERT_TRUE(ok);
  EXPECT_EQ((*ok)["class"], "status");
}

TEST_F(ControlServerTest, IdleClientsAreClosedButWatchersAreNot) {
  opts.idle_timeout = 100ms;
  start();
  Client idle = connect();
  Client watcher = connect();
  send(watcher, "watch\n");
  ASSERT_TRUE(reply(watcher));
  pump(400ms);
  auto r = reply(idle);
  ASSERT_TRUE(r);
  EXPECT_EQ((*r)["class"], "error");
  EXPECT_NE((*r)["error"].get<std::string>().find("idle"), std::string::npos);
  EXPECT_TRUE(closed_by_server(idle));
  EXPECT_EQ(server->counters().closed_idle, 1u);
  EXPECT_EQ(server->watcher_count(), 1u);
}

TEST_F(ControlServerTest, HalfClosedClientStillGetsItsReplies) {
  start();
  Client c = connect();
  send(c, "status\nstats");  // the last request has no newline
  ASSERT_EQ(::shutdown(c.fd.get(), SHUT_WR), 0);
  auto r1 = reply(c);
  auto r2 = reply(c);
  ASSERT_TRUE(r1 && r2);
  EXPECT_EQ((*r1)["class"], "status");
  EXPECT_EQ((*r2)["class"], "stats");
  EXPECT_TRUE(closed_by_server(c));
}

TEST_F(ControlServerTest, HandlerSeesPeerCredentials) {
  start();
  Client c = connect();
  send(c, "status\n");
  ASSERT_TRUE(reply(c));
  ASSERT_EQ(handler.clients.size(), 1u);
  EXPECT_EQ(handler.clients[0].peer.uid, ::getuid());
  EXPECT_EQ(handler.clients[0].peer.gid, ::getgid());
  EXPECT_EQ(handler.clients[0].peer.pid, ::getpid());

  // Our own uid is privileged: new-session reaches the handler.
  send(c, "new-session\n");
  auto r = reply(c);
  ASSERT_TRUE(r);
  EXPECT_EQ((*r)["class"], "new-session");
}

TEST(ControlServerPolicy, PrivilegedPeerIsRootOrTheDaemonsUid) {
  EXPECT_TRUE(is_privileged_peer(PeerCredentials{1, 0, 0}, 1000));
  EXPECT_TRUE(is_privileged_peer(PeerCredentials{1, 1000, 1000}, 1000));
  EXPECT_FALSE(is_privileged_peer(PeerCredentials{1, 1001, 1000}, 1000));
}

// Another uid, for real: a child that has dropped root connects. Needs root to set up.
TEST_F(ControlServerTest, NewSessionIsRefusedToOtherUsers) {
  if (::geteuid() != 0) GTEST_SKIP() << "needs root to connect as another uid";
  opts.socket_mode = 0666;
  ASSERT_EQ(::chmod(dir.path.c_str(), 0755), 0);
  start();
  int pipefd[2];
  ASSERT_EQ(::pipe(pipefd), 0);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ::close(pipefd[0]);
    if (::setgid(65534) != 0 || ::setuid(65534) != 0) ::_exit(2);
    UniqueFd fd(::socket(AF_UNIX, SOCK_STREAM, 0));
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    std::strncpy(addr.sun_path, opts.path.c_str(), sizeof addr.sun_path - 1);
    if (::connect(fd.get(), reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) ::_exit(3);
    const std::string req = "new-session\nstatus\n";
    if (::write(fd.get(), req.data(), req.size()) != static_cast<ssize_t>(req.size())) ::_exit(4);
    std::string got;
    char buf[4096];
    while (std::count(got.begin(), got.end(), '\n') < 2) {
      const ssize_t n = ::read(fd.get(), buf, sizeof buf);
      if (n <= 0) break;
      got.append(buf, static_cast<std::size_t>(n));
    }
    [[maybe_unused]] ssize_t w = ::write(pipefd[1], got.data(), got.size());
    ::_exit(0);
  }
  ::close(pipefd[1]);
  int status = 0;
  const auto end = std::chrono::steady_clock::now() + 5s;
  while (::waitpid(child, &status, WNOHANG) == 0 && std::chrono::steady_clock::now() < end) {
    ASSERT_TRUE(loop->run_once(5ms));
  }
  ASSERT_TRUE(WIFEXITED(status));
  ASSERT_EQ(WEXITSTATUS(status), 0);
  std::string got;
  char buf[4096];
  ssize_t n;
  while ((n = ::read(pipefd[0], buf, sizeof buf)) > 0) got.append(buf, static_cast<std::size_t>(n));
  ::close(pipefd[0]);
  const auto nl = got.find('\n');
  ASSERT_NE(nl, std::string::npos) << got;
  const Json refused = Json::parse(got.substr(0, nl));
  EXPECT_EQ(refused["class"], "error");
  EXPECT_NE(refused["error"].get<std::string>().find("you are uid 65534"), std::string::npos);
  const Json allowed = Json::parse(got.substr(nl + 1, got.find('\n', nl + 1) - nl - 1));
  EXPECT_EQ(allowed["class"], "status");
  // The handler saw only the allowed request, with the child's credentials.
  ASSERT_EQ(handler.requests.size(), 1u);
  EXPECT_EQ(handler.clients[0].peer.uid, 65534u);
  EXPECT_EQ(handler.clients[0].peer.pid, child);
}

TEST_F(ControlServerTest, SocketFileHasMode0660AndIsRemovedAtExit) {
  start();
  struct stat st {};
  ASSERT_EQ(::stat(opts.path.c_str(), &st), 0);
  EXPECT_TRUE(S_ISSOCK(st.st_mode));
  EXPECT_EQ(st.st_mode & 0777, 0660u);
  server.reset();
  EXPECT_FALSE(std::filesystem::exists(opts.path));
}

TEST_F(ControlServerTest, StaleSocketIsReplacedLiveOneIsNot) {
  // A socket file left by a killed daemon: bound, never unlinked, nobody listening.
  {
    UniqueFd stale(::socket(AF_UNIX, SOCK_STREAM, 0));
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    std::strncpy(addr.sun_path, opts.path.c_str(), sizeof addr.sun_path - 1);
    ASSERT_EQ(::bind(stale.get(), reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
  }
  ASSERT_TRUE(std::filesystem::exists(opts.path));
  start();
  Client c = connect();
  send(c, "status\n");
  ASSERT_TRUE(reply(c));

  // A second server on the same path: someone is listening, so it refuses.
  RecordingHandler h2;
  auto second = ControlServer::start(*loop, opts, h2);
  ASSERT_FALSE(second);
  EXPECT_NE(second.error().message.find("already listening"), std::string::npos)
      << second.error().message;
  // ... and the first one still works.
  send(c, "status\n");
  ASSERT_TRUE(reply(c));
}

TEST_F(ControlServerTest, APathThatIsNotASocketIsNeverReplaced) {
  { std::ofstream(opts.path) << "precious\n"; }
  auto s = ControlServer::start(*loop, opts, handler);
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message.find("not a socket"), std::string::npos) << s.error().message;
  std::ifstream in(opts.path);
  std::string content;
  std::getline(in, content);
  EXPECT_EQ(content, "precious");
}

TEST(ControlServerPolicy, TheLastSlotIsKeptForTheOwnerAndRoot) {
  constexpr std::uint32_t kDaemonUid = 1000;
  const PeerCredentials other{1, 1001, 1001}, owner{2, 1000, 1000}, root{3, 0, 0};
  // 32 slots: others take 31 of them, the 32nd is the owner's or root's.
  for (std::size_t n = 0; n < 31; ++n) EXPECT_TRUE(admit_client(n, 32, other, kDaemonUid)) << n;
  EXPECT_FALSE(admit_client(31, 32, other, kDaemonUid));
  EXPECT_TRUE(admit_client(31, 32, owner, kDaemonUid));
  EXPECT_TRUE(admit_client(31, 32, root, kDaemonUid));
  for (const auto& p : {other, owner, root}) EXPECT_FALSE(admit_client(32, 32, p, kDaemonUid));
  // One slot: it is the owner's.
  EXPECT_FALSE(admit_client(0, 1, other, kDaemonUid));
  EXPECT_TRUE(admit_client(0, 1, owner, kDaemonUid));
  EXPECT_FALSE(admit_client(1, 1, owner, kDaemonUid));
}

// Other users' connections fill every slot they may have; the owner still gets in. For real: a
// child that has dropped root to uid 65534 holds its connections open. Needs root to set up.
TEST_F(ControlServerTest, OtherUsersCannotTakeTheOwnersLastSlot) {
  if (::geteuid() != 0) GTEST_SKIP() << "needs root to connect as another uid";
  opts.socket_mode = 0666;
  opts.max_clients = 3;
  ASSERT_EQ(::chmod(dir.path.c_str(), 0755), 0);
  start();
  int report[2], hold[2];
  ASSERT_EQ(::pipe(report), 0);
  ASSERT_EQ(::pipe(hold), 0);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ::close(report[0]);
    ::close(hold[1]);
    if (::setgid(65534) != 0 || ::setuid(65534) != 0) ::_exit(2);
    std::vector<UniqueFd> fds;
    for (int i = 0; i < 3; ++i) {
      UniqueFd fd(::socket(AF_UNIX, SOCK_STREAM, 0));
      sockaddr_un addr{};
      addr.sun_family = AF_UNIX;
      std::strncpy(addr.sun_path, opts.path.c_str(), sizeof addr.sun_path - 1);
      if (::connect(fd.get(), reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) ::_exit(3);
      fds.push_back(std::move(fd));
    }
    // The third is refused: its error line, then EOF.
    std::string got;
    char buf[4096];
    for (;;) {
      const ssize_t n = ::read(fds[2].get(), buf, sizeof buf);
      if (n <= 0) break;
      got.append(buf, static_cast<std::size_t>(n));
    }
    [[maybe_unused]] ssize_t w = ::write(report[1], got.data(), got.size());
    ::close(report[1]);
    char c = 0;
    [[maybe_unused]] ssize_t r = ::read(hold[0], &c, 1);  // keep the two others open until told
    ::_exit(0);
  }
  ::close(report[1]);
  ::close(hold[0]);
  ::fcntl(report[0], F_SETFL, O_NONBLOCK);
  std::string got;
  const auto end = std::chrono::steady_clock::now() + 5s;
  bool eof = false;
  while (!eof && std::chrono::steady_clock::now() < end) {
    ASSERT_TRUE(loop->run_once(5ms));
    char buf[4096];
    const ssize_t n = ::read(report[0], buf, sizeof buf);
    if (n > 0) got.append(buf, static_cast<std::size_t>(n));
    if (n == 0) eof = true;
  }
  ::close(report[0]);
  ASSERT_TRUE(eof) << "the child did not report";
  const auto nl = got.find('\n');
  ASSERT_NE(nl, std::string::npos) << got;
  const Json refused = Json::parse(got.substr(0, nl));
  EXPECT_EQ(refused["class"], "error");
  EXPECT_NE(refused["error"].get<std::string>().find("the last one kept for uid 0 and root"),
            std::string::npos)
      << refused.dump();
  EXPECT_EQ(server->client_count(), 2u);
  EXPECT_EQ(server->counters().rejected_reserved, 1u);

  // The owner (this process, root) takes the last slot and is served.
  Client owner = connect();
  send(owner, "status\n");
  auto ok = reply(owner);
  ASSERT_TRUE(ok);
  EXPECT_EQ((*ok)["class"], "status");
  EXPECT_EQ(server->client_count(), 3u);
  // Now every slot is taken, the owner's second connection too is refused.
  Client more = connect();
  auto r = reply(more);
  ASSERT_TRUE(r);
  EXPECT_EQ((*r)["class"], "error");
  EXPECT_EQ(server->counters().rejected_too_many, 2u);
  EXPECT_EQ(server->counters().rejected_reserved, 1u);

  ::close(hold[1]);
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
}

TEST_F(ControlServerTest, AReplyLongerThanTheQueueIsAnErrorReplyAndTheClientStays) {
  opts.client_queue_bytes = 64 * 1024;
  start();
  Client c = connect();
  handler.stats_padding = 100 * 1024;
  send(c, "{\"cmd\":\"stats\",\"id\":7}\n");
  auto r = reply(c);
  ASSERT_TRUE(r);
  EXPECT_EQ((*r)["class"], "error");
  EXPECT_EQ((*r)["id"], 7);
  const std::string e = (*r)["error"].get<std::string>();
  EXPECT_NE(e.find("longer than the client queue (65536 bytes"), std::string::npos) << e;
  EXPECT_EQ(server->counters().oversize_replies, 1u);
  EXPECT_EQ(server->counters().dropped_slow, 0u);
  // Still connected, and a reply that fits goes through.
  handler.stats_padding = 1000;
  send(c, "stats\n");
  auto ok = reply(c);
  ASSERT_TRUE(ok);
  EXPECT_EQ((*ok)["class"], "stats");
  EXPECT_EQ((*ok)["pad"].get<std::string>().size(), 1000u);
  EXPECT_EQ(server->client_count(), 1u);
}

// A watcher that never reads is exempt from the idle rule (it only listens), but once its queued
// output has not moved for the idle timeout it is dropped and counted, long before the queue
// limit would catch it; a watcher that reads stays.
TEST_F(ControlServerTest, ASilentWatcherWhoseOutputStallsIsDropped) {
  opts.idle_timeout = 300ms;
  start();
  Client deaf = connect();
  Client reader = connect();
  send(deaf, "watch\n");
  send(reader, "watch\n");
  ASSERT_TRUE(reply(reader));
  pump(20ms);
  ASSERT_EQ(server->watcher_count(), 2u);
  // Fill the deaf one's socket buffer, so that its output stops moving.
  const Json line{{"class", "watch"}, {"pad", std::string(4000, 'w')}};
  const auto end = std::chrono::steady_clock::now() + 10s;
  while (server->counters().dropped_stalled == 0 && std::chrono::steady_clock::now() < end) {
    server->broadcast(line);  // at most 400 kB/s: the stall rule, not the 1 MiB queue, acts
    pump(10ms);
    drain(reader);
    reader.buffer.clear();
  }
  EXPECT_EQ(server->counters().dropped_stalled, 1u);
  EXPECT_EQ(server->counters().dropped_slow, 0u);  // the 1 MiB queue was never reached
  EXPECT_EQ(server->watcher_count(), 1u);
  EXPECT_TRUE(closed_by_server(deaf));
  server->broadcast(line);
  auto still = reply(reader);
  ASSERT_TRUE(still);
  EXPECT_EQ((*still)["class"], "watch");
}

TEST(ControlServerOptions, FromDaemonConfig) {
  DaemonConfig d;
  d.max_clients = 7;
  d.client_idle_timeout_s = 2.5;
  const auto o = control_server_options(d, "/run/nightsky/nightsky.sock");
  EXPECT_EQ(o.path, "/run/nightsky/nightsky.sock");
  EXPECT_EQ(o.max_clients, 7u);
  EXPECT_EQ(o.max_request_bytes, 4096u);
  EXPECT_EQ(o.client_queue_bytes, 1u << 20);
  EXPECT_EQ(o.idle_timeout, 2500ms);
  EXPECT_EQ(o.socket_mode, 0660u);
}

}  // namespace
}  // namespace nightsky

namespace nightsky {
namespace {

TEST_F(ControlServerTest, ADeferredWatchSubscribesWithItsFirstLineUnlessRefused) {
  handler.defer_watch = true;
  start();
  Client a = connect();
  Client b = connect();
  send(a, "watch\n");
  while (handler.deferred.empty()) ASSERT_TRUE(loop->run_once(5ms));
  send(b, "{\"cmd\":\"watch\",\"id\":7}\n");
  while (handler.deferred.size() < 2) ASSERT_TRUE(loop->run_once(5ms));
  EXPECT_EQ(server->watcher_count(), 0u);  // not a watcher before its first line
  server->broadcast(Json{{"class", "watch"}, {"n", 0}});
  handler.deferred[0].send(Json{{"class", "watch"}, {"n", 1}});
  handler.deferred[1].send(Json{{"class", "error"}, {"error", "no"}});
  auto ra = reply(a);
  auto rb = reply(b);
  ASSERT_TRUE(ra && rb);
  EXPECT_EQ((*ra)["n"], 1);  // the broadcast before it did not reach it
  EXPECT_EQ((*rb)["class"], "error");
  EXPECT_EQ((*rb)["id"], 7);
  EXPECT_EQ(server->watcher_count(), 1u);
  EXPECT_EQ(server->counters().deferred, 2u);
  server->broadcast(Json{{"class", "watch"}, {"n", 2}});
  auto next = reply(a);
  ASSERT_TRUE(next);
  EXPECT_EQ((*next)["n"], 2);
  drain(b);
  EXPECT_TRUE(b.buffer.empty()) << b.buffer;  // refused: not subscribed
}

TEST_F(ControlServerTest, DeferredRepliesKeepTheClientsOrderWhileOthersAreServed) {
  handler.defer_stats = true;
  start();
  Client a = connect();
  Client b = connect();
  send(a, "stats\nstatus\n");
  while (handler.deferred.empty()) ASSERT_TRUE(loop->run_once(5ms));
  send(b, "status\n");
  auto rb = reply(b);  // b is answered while a's stats is still being computed
  ASSERT_TRUE(rb);
  EXPECT_EQ((*rb)["class"], "status");
  drain(a);
  EXPECT_TRUE(a.buffer.empty()) << a.buffer;  // nothing for a: its status waits behind its stats
  ASSERT_EQ(handler.requests.size(), 2u);     // a's stats, b's status: not a's status yet
  EXPECT_EQ(server->counters().deferred, 1u);
  handler.deferred[0].send(Json{{"class", "stats"}, {"n", 42}});
  auto r1 = reply(a);
  auto r2 = reply(a);
  ASSERT_TRUE(r1 && r2);
  EXPECT_EQ((*r1)["class"], "stats");
  EXPECT_EQ((*r1)["n"], 42);
  EXPECT_EQ((*r2)["class"], "status");
  handler.deferred[0].send(Json{{"class", "stats"}, {"n", 43}});  // a second call: ignored
  send(a, "status\n");
  auto r3 = reply(a);
  ASSERT_TRUE(r3);
  EXPECT_EQ((*r3)["class"], "status");
}

TEST_F(ControlServerTest, ADeferredLineIsSentAsItIsAndAnIdGoesThroughJson) {
  handler.defer_stats = true;
  start();
  Client c = connect();
  send(c, "stats\n");
  while (handler.deferred.empty()) ASSERT_TRUE(loop->run_once(5ms));
  EXPECT_FALSE(handler.deferred[0].has_id());
  handler.deferred[0].send_line(
      std::make_shared<const std::string>(R"({"class":"stats","value":1.5})"));
  auto r = reply(c);
  ASSERT_TRUE(r);
  EXPECT_EQ(*r, Json::parse(R"({"class":"stats","value":1.5})"));
  send(c, "{\"cmd\":\"stats\",\"id\":7}\n");
  while (handler.deferred.size() < 2) ASSERT_TRUE(loop->run_once(5ms));
  EXPECT_TRUE(handler.deferred[1].has_id());
  handler.deferred[1].send(Json{{"class", "stats"}, {"value", 2}});
  r = reply(c);
  ASSERT_TRUE(r);
  EXPECT_EQ((*r)["id"], 7);
  EXPECT_EQ((*r)["value"], 2);
}

TEST_F(ControlServerTest, ADeferredReplyLongerThanTheQueueIsAnErrorReply) {
  opts.client_queue_bytes = 1024;
  handler.defer_stats = true;
  start();
  Client c = connect();
  send(c, "stats\n");
  while (handler.deferred.empty()) ASSERT_TRUE(loop->run_once(5ms));
  handler.deferred[0].send_line(std::make_shared<const std::string>(
      R"({"class":"stats","pad":")" + std::string(2000, 'x') + R"("})"));
  auto r = reply(c);
  ASSERT_TRUE(r);
  EXPECT_EQ((*r)["class"], "error");
  EXPECT_EQ(server->counters().oversize_replies, 1u);
}

TEST_F(ControlServerTest, ADeferredReplyToAClientThatLeftOrAGoneServerIsDropped) {
  handler.defer_stats = true;
  start();
  {
    Client c = connect();
    send(c, "stats\n");
    while (handler.deferred.empty()) ASSERT_TRUE(loop->run_once(5ms));
  }  // closed before its reply
  while (server->client_count() > 0) ASSERT_TRUE(loop->run_once(5ms));
  handler.deferred[0].send(Json{{"class", "stats"}});  // nobody to send it to: nothing happens
  Client d = connect();
  send(d, "stats\n");
  while (handler.deferred.size() < 2) ASSERT_TRUE(loop->run_once(5ms));
  server.reset();
  handler.deferred[1].send(Json{{"class", "stats"}});  // the server is gone: nothing happens
}

/// nightskyd's side of the commands, by hand: each `done` is kept until the test answers it.
class ScriptedTarget final : public ControlTarget {
 public:
  void status(std::function<void(const DaemonStatus&)> done) override {
    statuses.push_back(std::move(done));
  }
  void watch_line(std::function<void(const DaemonWatch&)> done) override {
    watches.push_back(std::move(done));
  }
  void stats_document(StatsBuilder::Done done) override { documents.push_back(std::move(done)); }
  std::string sessions_reply(const Json& current) const override {
    return Json{{"class", "sessions"}, {"current_n", current["n"]}}.dump();
  }
  std::uint64_t marks_in_session() const override { return resumed_marks + marks.size(); }
  void write_mark(const std::string& text) override { marks.push_back(text); }
  Expected<NextSessionDirs, StartupError> begin_next_session() override {
    ++next_sessions;
    if (!next_error.empty()) return Unexpected{StartupError{kExitCantCreate, next_error}};
    return NextSessionDirs{"/state/20261218T183000Z", "/state/20261217T180000Z"};
  }

  std::vector<std::function<void(const DaemonStatus&)>> statuses;
  std::vector<std::function<void(const DaemonWatch&)>> watches;
  std::vector<StatsBuilder::Done> documents;
  std::vector<std::string> marks;
  std::uint64_t resumed_marks = 0;
  int next_sessions = 0;
  std::string next_error;
};

std::shared_ptr<const StatsDocument> scripted_document(int n) {
  auto d = std::make_shared<StatsDocument>();
  d->json = Json{{"schema", "nightsky-stats/1"}, {"n", n}};
  d->stats_line = std::make_shared<const std::string>(
      R"({"class":"stats","n":)" + std::to_string(n) + R"(,"schema":"nightsky-stats/1"})");
  return d;
}

class ControlCommandsTest : public ControlServerTest {
 protected:
  void SetUp() override {
    ControlServerTest::SetUp();
    start(commands);
  }
  /// Pumps the loop until `pred`, which the server's reading of a request makes true.
  template <class Pred>
  void pump_until(Pred pred) {
    while (!pred()) ASSERT_TRUE(loop->run_once(5ms));
  }
  ScriptedTarget target;
  /// The default rates (a burst of 10 a connection), a budget of 3 marks a session.
  MarkDesk desk{MarkLimits{.per_session = 3}, std::chrono::steady_clock::now()};
  ControlCommands commands{target, desk};
};

TEST_F(ControlCommandsTest, StatsAndSessionsAreAnsweredWhenTheDocumentIsReadyInTheirForm) {
  Client bare = connect();
  Client with_id = connect();
  send(bare, "stats\n");
  send(with_id, R"({"cmd":"stats","id":7})"
                "\n");
  pump_until([&] { return target.documents.size() == 2; });
  drain(bare);
  EXPECT_EQ(bare.buffer, "");  // nothing before the document
  target.documents[0](scripted_document(1));
  target.documents[1](scripted_document(1));
  // Without an id: the builder's line as it is; with one: the document, its class and the id.
  pump_until([&] {
    drain(bare);
    return bare.buffer.find('\n') != std::string::npos;
  });
  EXPECT_EQ(bare.buffer, R"({"class":"stats","n":1,"schema":"nightsky-stats/1"})"
                         "\n");
  bare.buffer.clear();
  auto r = reply(with_id);
  ASSERT_TRUE(r);
  EXPECT_EQ(*r, (Json{{"class", "stats"}, {"n", 1}, {"schema", "nightsky-stats/1"}, {"id", 7}}));

  // No session: an error reply; `sessions` takes the current row from the live document.
  send(bare, "stats\nsessions\n");
  pump_until([&] { return target.documents.size() == 3; });
  target.documents[2](nullptr);
  auto e = reply(bare);
  ASSERT_TRUE(e);
  EXPECT_EQ(*e, (Json{{"class", "error"}, {"error", "no stats document (no session)"}}));
  pump_until([&] { return target.documents.size() == 4; });
  target.documents[3](scripted_document(5));
  auto s = reply(bare);
  ASSERT_TRUE(s);
  EXPECT_EQ(*s, (Json{{"class", "sessions"}, {"current_n", 5}}));
  EXPECT_EQ(server->counters().deferred, 4u);
}

TEST_F(ControlCommandsTest, StatusAndWatchAreTheTargetsDocumentsAndWatchSubscribes) {
  Client c = connect();
  send(c, "status\n");
  pump_until([&] { return target.statuses.size() == 1; });
  DaemonStatus st;
  st.version = "9.9.9";
  st.pid = 4242;
  st.device.path = "/dev/ttyST16";
  target.statuses[0](st);
  auto r = reply(c);
  ASSERT_TRUE(r);
  EXPECT_EQ(*r, to_json(st));
  EXPECT_EQ((*r)["class"], "status");
  EXPECT_EQ((*r)["pid"], 4242);

  send(c, "watch\n");
  pump_until([&] { return target.watches.size() == 1; });
  EXPECT_EQ(server->watcher_count(), 0u);
  DaemonWatch w;
  w.t = "2026-12-18T18:30:00.000Z";
  w.accepted = 17;
  target.watches[0](w);
  auto first = reply(c);
  ASSERT_TRUE(first);
  EXPECT_EQ(*first, to_json(w));
  EXPECT_EQ(server->watcher_count(), 1u);
}

TEST_F(ControlCommandsTest, AMarkIsWrittenOnlyWhenAdmittedAndTheReplyCountsTheSessionsMarks) {
  target.resumed_marks = 1;  // the session holds one mark before this run
  Client c = connect();
  send(c, "mark dew heater on\n");
  auto ok = reply(c);
  ASSERT_TRUE(ok);
  EXPECT_EQ(*ok, (Json{{"class", "ok"},
                       {"command", "mark"},
                       {"text", "dew heater on"},
                       {"truncated", false},
                       {"marks_total", 2}}));
  ASSERT_EQ(target.marks, (std::vector<std::string>{"dew heater on"}));

  // The session's budget is 3 (daemon.max_marks_per_session): the fourth mark is refused before
  // any rate is asked, and nothing is written.
  send(c, "mark focus\nmark again\n");
  auto second = reply(c);
  auto third = reply(c);
  ASSERT_TRUE(second && third);
  EXPECT_EQ((*second)["marks_total"], 3);
  EXPECT_EQ((*third)["class"], "error");
  EXPECT_NE((*third)["error"].get<std::string>().find("mark refused: this session holds 3 marks"),
            std::string::npos)
      << *third;
  EXPECT_EQ(target.marks.size(), 2u);
  EXPECT_EQ(desk.counts().refused_budget, 1u);
}

TEST_F(ControlCommandsTest, NewSessionRepliesBothDirectoriesOrWhyItFailed) {
  Client c = connect();
  send(c, "new-session\n");
  auto ok = reply(c);
  ASSERT_TRUE(ok);
  EXPECT_EQ(*ok, (Json{{"class", "ok"},
                       {"command", "new-session"},
                       {"session", "/state/20261218T183000Z"},
                       {"previous", "/state/20261217T180000Z"}}));
  target.next_error = "cannot open capture: No space left on device";
  send(c, "new-session\n");
  auto failed = reply(c);
  ASSERT_TRUE(failed);
  EXPECT_EQ(*failed, (Json{{"class", "error"},
                           {"error",
                            "new session failed: cannot open capture: No space left on "
                            "device"}}));
  EXPECT_EQ(target.next_sessions, 2);
}

}  // namespace
}  // namespace nightsky
