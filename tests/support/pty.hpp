// A pseudo-terminal for the serial tests: the slave is opened by path exactly as the daemon opens
// /dev/ttyUSB0, the test plays the tracker on the master side.
#pragma once

#include <fcntl.h>
#include <poll.h>
#include <stdlib.h>
#include <unistd.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "nightsky/core/unique_fd.hpp"

namespace nightsky::test {

struct TestPty {
  UniqueFd master;    ///< non-blocking; closing it hangs the slave up
  std::string slave;  ///< /dev/pts/N
};

inline TestPty open_test_pty() {
  TestPty p;
  p.master.reset(::posix_openpt(O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC));
  EXPECT_TRUE(p.master.valid());
  EXPECT_EQ(::grantpt(p.master.get()), 0);
  EXPECT_EQ(::unlockpt(p.master.get()), 0);
  const char* name = ::ptsname(p.master.get());
  EXPECT_NE(name, nullptr);
  if (name != nullptr) p.slave = name;
  return p;
}

/// Reads `fd` until `n` bytes came, or nothing came for `timeout_ms` (a bound that ends a failed
/// test, not a window the test depends on), or it ended.
inline std::vector<std::uint8_t> read_fd_until(int fd, std::size_t n, int timeout_ms) {
  std::vector<std::uint8_t> got;
  pollfd p{fd, POLLIN, 0};
  while (got.size() < n && ::poll(&p, 1, timeout_ms) == 1) {
    std::array<std::uint8_t, 256> buf{};
    const ssize_t r = ::read(fd, buf.data(), buf.size());
    if (r <= 0) break;
    got.insert(got.end(), buf.begin(), buf.begin() + r);
  }
  return got;
}

}  // namespace nightsky::test
