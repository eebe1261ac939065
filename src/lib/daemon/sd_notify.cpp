#include "nightsky/daemon/sd_notify.hpp"

#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cstddef>
#include <cstdlib>
#include <cstring>
#include <string>

#include "nightsky/core/errno_text.hpp"
#include "nightsky/core/unique_fd.hpp"

namespace nightsky::systemd {

namespace {

std::optional<long long> env_integer(const char* name) {
  const char* v = std::getenv(name);
  if (v == nullptr || *v == '\0') return std::nullopt;
  long long out = 0;
  const char* end = v + std::strlen(v);
  const auto [p, ec] = std::from_chars(v, end, out);
  if (ec != std::errc() || p != end) return std::nullopt;
  return out;
}

}  // namespace

IoResult<bool> notify(std::string_view message) {
  const char* path = std::getenv("NOTIFY_SOCKET");
  if (path == nullptr || *path == '\0') return false;
  const std::size_t len = std::strlen(path);

  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  // Abstract names are not NUL-terminated, so they may use the whole of sun_path.
  if ((path[0] != '/' && path[0] != '@') || len > sizeof addr.sun_path ||
      (path[0] == '/' && len == sizeof addr.sun_path)) {
    return Unexpected{
        plain_error(std::string("sd_notify: unsupported NOTIFY_SOCKET \"") + path + "\"")};
  }
  std::memcpy(addr.sun_path, path, len);
  if (path[0] == '@') addr.sun_path[0] = '\0';
  const auto addr_len =
      static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + len + (path[0] == '/' ? 1 : 0));

  UniqueFd fd(::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0));
  if (!fd) return Unexpected{last_os_error("sd_notify: socket")};
  const ssize_t n = ::sendto(fd.get(), message.data(), message.size(), MSG_NOSIGNAL | MSG_DONTWAIT,
                             reinterpret_cast<const sockaddr*>(&addr), addr_len);
  if (n < 0) return Unexpected{last_os_error("sd_notify: send to ", path)};
  return true;
}

IoResult<bool> ready() {
  return notify("READY=1");
}

IoResult<bool> status(std::string_view text) {
  std::string m = "STATUS=";
  m.append(text);
  for (std::size_t i = 7; i < m.size(); ++i) {
    if (m[i] == '\n' || m[i] == '\r') m[i] = ' ';
  }
  return notify(m);
}

IoResult<bool> watchdog() {
  return notify("WATCHDOG=1");
}

IoResult<bool> stopping() {
  return notify("STOPPING=1");
}

std::optional<std::chrono::microseconds> watchdog_interval() {
  const auto usec = env_integer("WATCHDOG_USEC");
  if (!usec || *usec <= 0) return std::nullopt;
  // WATCHDOG_PID names the process the watchdog is for; a child that inherited the
  // environment must not take it as its own.
  if (const auto pid = env_integer("WATCHDOG_PID");
      pid && *pid != static_cast<long long>(::getpid())) {
    return std::nullopt;
  }
  return std::chrono::microseconds(*usec);
}

}  // namespace nightsky::systemd
