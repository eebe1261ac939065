#include "nightsky/daemon/state_dir_guard.hpp"

#include <dirent.h>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstdio>
#include <string_view>

#include "nightsky/core/errno_text.hpp"
#include "nightsky/core/safe_output.hpp"
#include "nightsky/core/unique_fd.hpp"

namespace nightsky {

namespace {

std::string uid_text(uid_t u) {
  return "uid " + std::to_string(static_cast<unsigned long>(u));
}

IoError refused(const std::string& path, const std::string& why, const std::string& fix) {
  return plain_error("state directory: " + path + " " + why +
                     ": refused, nightskyd writes nothing under its state directory that is "
                     "not its own (" +
                     fix + ")");
}

IoResult<void> check_directory_mode(const std::string& path, const struct stat& st) {
  const uid_t me = ::geteuid();
  if (st.st_uid != me) {
    return Unexpected{
        refused(path, "is owned by " + uid_text(st.st_uid) + ", not by nightskyd's " + uid_text(me),
                "chown it to the daemon's user, or give another --state-dir")};
  }
  if ((st.st_mode & (S_IWGRP | S_IWOTH)) != 0) {
    char mode[8];
    std::snprintf(mode, sizeof mode, "%04o", static_cast<unsigned>(st.st_mode & 07777));
    return Unexpected{refused(path, std::string("is writable by others (mode ") + mode + ")",
                              "chmod go-w it, or give a private --state-dir")};
  }
  return {};
}

std::string link_target(int dirfd, const char* name) {
  std::array<char, 4096> buf{};
  const ssize_t n = ::readlinkat(dirfd, name, buf.data(), buf.size() - 1);
  return n < 0 ? std::string{} : std::string(buf.data(), static_cast<std::size_t>(n));
}

/// Every entry of the directory `fd` (named `path`) owned by us and not a link; subdirectories
/// (a session's) checked one level further when `depth` > 0.
IoResult<void> check_entries(int fd, const std::string& path, int depth, bool top) {
  const int dup = ::fcntl(fd, F_DUPFD_CLOEXEC, 3);
  if (dup < 0) return Unexpected{last_os_error("cannot read directory ", path)};
  DIR* d = ::fdopendir(dup);
  if (d == nullptr) {
    ::close(dup);
    return Unexpected{last_os_error("cannot read directory ", path)};
  }
  const uid_t me = ::geteuid();
  IoResult<void> result{};
  while (const dirent* e = ::readdir(d)) {
    const std::string_view name = e->d_name;
    if (name == "." || name == "..") continue;
    const std::string entry = path + "/" + std::string(name);
    struct stat st {};
    if (::fstatat(fd, e->d_name, &st, AT_SYMLINK_NOFOLLOW) != 0) {
      if (errno == ENOENT) continue;  // gone meanwhile
      result = Unexpected{last_os_error("cannot inspect ", entry)};
      break;
    }
    if (st.st_uid != me) {
      result = Unexpected{refused(
          entry, "is owned by " + uid_text(st.st_uid) + ", not by nightskyd's " + uid_text(me),
          "remove it, or chown it to the daemon's user")};
      break;
    }
    if (S_ISLNK(st.st_mode)) {
      const std::string target = link_target(fd, e->d_name);
      const bool own_link = top && (name == "current" || name == "current.tmp");
      if (!own_link) {
        result = Unexpected{refused(entry, "is a symbolic link (to " + target + ")",
                                    "remove it: nightskyd follows no link there but its own "
                                    "`current`")};
        break;
      }
      if (name == "current" && (target.empty() || target.find('/') != std::string::npos ||
                                target == "." || target == "..")) {
        result = Unexpected{
            refused(entry, "points at " + target + ", not at a session directory beside it",
                    "remove it; nightskyd then starts a new session")};
        break;
      }
      continue;
    }
    if (S_ISDIR(st.st_mode) && depth > 0) {
      if (auto m = check_directory_mode(entry, st); !m) {
        result = m;
        break;
      }
      UniqueFd sub(::openat(fd, e->d_name, O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC));
      if (!sub) {
        result = Unexpected{last_os_error("cannot open directory ", entry)};
        break;
      }
      if (auto c = check_entries(sub.get(), entry, depth - 1, false); !c) {
        result = c;
        break;
      }
    }
  }
  ::closedir(d);
  return result;
}

}  // namespace

IoResult<void> check_state_dir_is_ours(const std::string& state_dir) {
  struct stat lst {};
  if (::lstat(state_dir.c_str(), &lst) != 0) return {};  // created later (or reported then)
  if (S_ISLNK(lst.st_mode)) {
    // The state directory itself may be a link the administrator made, but not one that the
    // kernel's protected_symlinks rule would refuse to follow (a link in /tmp by another user).
    if (auto p = protected_symlink_problem(state_dir); p) {
      return Unexpected{plain_error("state directory " + state_dir + ": " + *p)};
    }
  }
  UniqueFd fd(::open(state_dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC));
  if (!fd) return {};  // not a directory, or not readable: check_state_dir says which
  struct stat st {};
  if (::fstat(fd.get(), &st) != 0) return Unexpected{last_os_error("cannot stat ", state_dir)};
  if (auto m = check_directory_mode(state_dir, st); !m) return m;
  return check_entries(fd.get(), state_dir, 1, true);
}

}  // namespace nightsky
