#include "nightsky/daemon/startup.hpp"

#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <filesystem>
#include <system_error>

#include "nightsky/core/errno_text.hpp"
#include "nightsky/daemon/state_dir_guard.hpp"

namespace nightsky {

std::size_t max_socket_path_bytes() {
  return sizeof(sockaddr_un::sun_path) - 1;
}

std::optional<std::string> socket_path_problem(const std::string& path) {
  if (path.empty()) return std::string("the control socket path is empty");
  if (path.size() > max_socket_path_bytes()) {
    return "control socket path " + path + " is " + std::to_string(path.size()) +
           " bytes long; a Unix socket path holds at most " +
           std::to_string(max_socket_path_bytes()) + " (give a shorter --socket or daemon.socket)";
  }
  return std::nullopt;
}

ExitCode device_open_exit(int errno_value) {
  switch (errno_value) {
    case ENOENT:
    case ENOTDIR:
    case ENXIO:
    case ENODEV:
      return kExitNoInput;
    default:
      return kExitIoErr;
  }
}

Expected<void, StartupError> check_state_dir(const std::string& state_dir) {
  struct stat st {};
  if (::stat(state_dir.c_str(), &st) != 0) return {};  // created later
  if (!S_ISDIR(st.st_mode)) {
    return Unexpected{
        StartupError{kExitCantCreate, "state directory " + state_dir + " is not a directory"}};
  }
  if (::access(state_dir.c_str(), W_OK | X_OK) != 0) {
    return Unexpected{StartupError{
        kExitCantCreate, last_os_error("state directory is not writable: ", state_dir).message}};
  }
  if (auto ours = check_state_dir_is_ours(state_dir); !ours) {
    return Unexpected{StartupError{kExitCantCreate, ours.error().message}};
  }
  return {};
}

Expected<void, StartupError> prepare_state_dir(const std::string& state_dir) {
  struct stat st {};
  if (::stat(state_dir.c_str(), &st) == 0) {
    if (auto c = check_state_dir(state_dir); !c) return c;
  } else {
    std::error_code ec;
    std::filesystem::create_directories(state_dir, ec);
    if (ec) {
      return Unexpected{
          StartupError{kExitCantCreate,
                       os_error(ec.value(), "cannot create state directory " + state_dir).message}};
    }
    // Writable by nightskyd's user alone, whatever the umask (state_dir_guard.hpp).
    if (::stat(state_dir.c_str(), &st) == 0 && (st.st_mode & (S_IWGRP | S_IWOTH)) != 0) {
      ::chmod(state_dir.c_str(), st.st_mode & 07755);
    }
  }
  if (::access(state_dir.c_str(), W_OK | X_OK) != 0) {
    return Unexpected{StartupError{
        kExitCantCreate, last_os_error("state directory is not writable: ", state_dir).message}};
  }
  return {};
}

}  // namespace nightsky
