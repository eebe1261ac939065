#include "nightsky/daemon/session.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <system_error>

#include "nightsky/core/errno_text.hpp"

namespace nightsky {

namespace fs = std::filesystem;

namespace {

IoResult<void> write_all_fd(int fd, std::string_view s, const std::string& what) {
  while (!s.empty()) {
    const ssize_t n = ::write(fd, s.data(), s.size());
    if (n < 0) {
      if (errno == EINTR) continue;
      return Unexpected{last_os_error("cannot write ", what)};
    }
    s.remove_prefix(static_cast<std::size_t>(n));
  }
  return {};
}

IoResult<void> fsync_dir(const std::string& dir) {
  UniqueFd d(::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC));
  if (!d) return Unexpected{last_os_error("cannot open directory ", dir)};
  if (::fsync(d.get()) != 0) return Unexpected{last_os_error("cannot fsync directory ", dir)};
  return {};
}

}  // namespace

namespace {

/// The pid a lock holder wrote into `fd` (the lock file), or empty.
std::string lock_holder(int fd) {
  char buf[32] = {};
  const ssize_t n = ::pread(fd, buf, sizeof buf - 1, 0);
  std::string holder = n > 0 ? std::string(buf, static_cast<std::size_t>(n)) : std::string{};
  while (!holder.empty() && (holder.back() == '\n' || holder.back() == ' ')) holder.pop_back();
  return holder;
}

IoError in_use_error(const std::string& state_dir, const std::string& holder) {
  return IoError{EBUSY, "state directory " + state_dir + " is in use by another nightskyd" +
                            (holder.empty() ? std::string{} : " (pid " + holder + ")") + " (lock " +
                            state_dir + "/.lock)"};
}

}  // namespace

std::optional<IoError> state_dir_in_use(const std::string& state_dir) {
  // Read-only and a shared lock, at once released: the lock file is neither created nor written.
  UniqueFd fd(
      ::open((state_dir + "/.lock").c_str(), O_RDONLY | O_NOFOLLOW | O_NONBLOCK | O_CLOEXEC));
  if (!fd) return std::nullopt;
  if (::flock(fd.get(), LOCK_SH | LOCK_NB) == 0) return std::nullopt;
  if (errno != EWOULDBLOCK) return std::nullopt;  // lock_state_dir reports it
  return in_use_error(state_dir, lock_holder(fd.get()));
}

IoResult<UniqueFd> lock_state_dir(const std::string& state_dir) {
  std::error_code ec;
  fs::create_directories(state_dir, ec);
  if (ec) {
    return Unexpected{os_error(ec.value(), "cannot create state directory " + state_dir)};
  }
  if (::access(state_dir.c_str(), W_OK | X_OK) != 0) {
    return Unexpected{last_os_error("state directory is not writable: ", state_dir)};
  }
  const std::string lock_path = state_dir + "/.lock";
  // Never through a link, and only a regular file of ours (state_dir_guard.hpp).
  UniqueFd fd(::open(lock_path.c_str(),
                     O_RDWR | O_CREAT | O_NOFOLLOW | O_NONBLOCK | O_NOCTTY | O_CLOEXEC, 0644));
  if (!fd) return Unexpected{last_os_error("cannot open lock file ", lock_path)};
  struct stat lst {};
  if (::fstat(fd.get(), &lst) != 0 || !S_ISREG(lst.st_mode) || lst.st_uid != ::geteuid()) {
    return Unexpected{os_error(
        EPERM, "lock file " + lock_path + " is not a regular file of nightskyd's user: refused")};
  }
  if (::flock(fd.get(), LOCK_EX | LOCK_NB) != 0) {
    const int err = errno;
    if (err == EWOULDBLOCK) return Unexpected{in_use_error(state_dir, lock_holder(fd.get()))};
    return Unexpected{os_error(err, "cannot lock " + lock_path)};
  }
  if (::ftruncate(fd.get(), 0) == 0) {
    const std::string pid = std::to_string(::getpid()) + "\n";
    // For people (lock_holder); the lock holds without it. A variable, because glibc's fortified
    // pwrite is warn_unused_result and a cast to void does not silence GCC.
    [[maybe_unused]] const ssize_t written = ::pwrite(fd.get(), pid.data(), pid.size(), 0);
  }
  return fd;
}

std::string session_name(UtcNs t) {
  const std::time_t secs = static_cast<std::time_t>(t.ns / kNsPerSecond);
  std::tm tm{};
  ::gmtime_r(&secs, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H-%M-%SZ", &tm);
  return buf;
}

IoResult<SessionDir> open_session(const std::string& state_dir, bool new_session, UtcNs now) {
  const std::string current = state_dir + "/current";
  std::error_code ec;
  if (!new_session && fs::is_directory(current, ec)) {
    const auto target = fs::canonical(current, ec);
    if (!ec) return SessionDir{target.string(), true};
  }
  const std::string base = session_name(now);
  std::string name = base;
  for (int i = 2; fs::exists(state_dir + "/" + name, ec); ++i) {
    name = base + "-" + std::to_string(i);
  }
  const std::string dir = state_dir + "/" + name;
  if (::mkdir(dir.c_str(), 0755) != 0) {
    return Unexpected{last_os_error("cannot create session directory ", dir)};
  }
  const std::string tmp = current + ".tmp";
  ::unlink(tmp.c_str());
  if (::symlink(name.c_str(), tmp.c_str()) != 0) {
    return Unexpected{last_os_error("cannot create symlink ", tmp)};
  }
  if (::rename(tmp.c_str(), current.c_str()) != 0) {
    return Unexpected{last_os_error("cannot point ", current, " at ", dir)};
  }
  (void)fsync_dir(state_dir);
  return SessionDir{dir, false};
}

void abandon_new_session(const std::string& state_dir, const SessionDir& session) {
  if (session.resumed) return;
  const std::string name = fs::path(session.path).filename().string();
  ::unlink(session.capture_path().c_str());
  ::unlink(session.stats_path().c_str());
  ::rmdir(session.path.c_str());
  const std::string current = state_dir + "/current";
  std::array<char, 256> target{};
  const ssize_t n = ::readlink(current.c_str(), target.data(), target.size() - 1);
  if (n > 0 && std::string(target.data(), static_cast<std::size_t>(n)) == name) {
    ::unlink(current.c_str());
  }
  (void)fsync_dir(state_dir);
}

IoResult<void> write_file_atomic(const std::string& path, std::string_view content) {
  const std::string tmp = path + ".tmp";
  // A fresh file, never through a link or into a file someone left there.
  ::unlink(tmp.c_str());
  UniqueFd fd(::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0644));
  if (!fd) return Unexpected{last_os_error("cannot create ", tmp)};
  if (auto w = write_all_fd(fd.get(), content, tmp); !w) return w;
  if (::fsync(fd.get()) != 0) return Unexpected{last_os_error("cannot fsync ", tmp)};
  fd.reset();
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    return Unexpected{last_os_error("cannot rename ", tmp, " to ", path)};
  }
  const auto slash = path.rfind('/');
  if (slash != std::string::npos) (void)fsync_dir(path.substr(0, slash));
  return {};
}

}  // namespace nightsky
