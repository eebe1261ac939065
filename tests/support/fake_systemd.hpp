// Plays systemd for the unit tests of what notifies it (sd_notify.hpp): a datagram socket the
// notifications are sent to, named by $NOTIFY_SOCKET while it exists.
#pragma once

#include <stdlib.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cstddef>
#include <cstring>
#include <string>

#include <gtest/gtest.h>

#include "nightsky/core/unique_fd.hpp"
#include "support/temp_files.hpp"

namespace nightsky::test {

// Plays systemd: a datagram socket the notifications are sent to.
class FakeSystemd {
 public:
  // `name` is a path, or "@name" for the abstract namespace.
  explicit FakeSystemd(const std::string& name) : name_(name) {
    fd_.reset(::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0));
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    std::memcpy(addr.sun_path, name.data(), name.size());
    socklen_t len = static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + name.size());
    if (name[0] == '@') {
      addr.sun_path[0] = '\0';
    } else {
      ++len;
    }
    EXPECT_EQ(::bind(fd_.get(), reinterpret_cast<sockaddr*>(&addr), len), 0)
        << std::strerror(errno);
    timeval tv{2, 0};
    ::setsockopt(fd_.get(), SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    ::setenv("NOTIFY_SOCKET", name.c_str(), 1);
  }
  ~FakeSystemd() {
    ::unsetenv("NOTIFY_SOCKET");
    if (name_[0] == '/') ::unlink(name_.c_str());
  }
  std::string receive() {
    char buf[4096];
    const ssize_t n = ::recv(fd_.get(), buf, sizeof buf, 0);
    return n < 0 ? std::string("<nothing>") : std::string(buf, static_cast<std::size_t>(n));
  }

 private:
  std::string name_;
  UniqueFd fd_;
};

/// A fresh socket path in a temporary directory.
inline std::string temp_socket_path() {
  static const test::TempDir dir("nightsky-notify");
  static int n = 0;
  return dir.path + "/notify-" + std::to_string(++n) + ".sock";
}

}  // namespace nightsky::test
