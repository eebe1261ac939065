// What nightskyd checks before it creates or resumes a session, and the exit status of each
// failure (docs/exit-codes.md). A failed start must leave the state directory as it was: the
// checks that need nothing of the state directory (socket path, the device opened) come first,
// the control socket is bound before the session is opened, and only then is a session created
// or resumed.
#pragma once

#include "nightsky/daemon/layer.hpp"

#include <optional>
#include <string>

#include "nightsky/core/exit_codes.hpp"
#include "nightsky/core/io_error.hpp"

namespace nightsky {

/// Why nightskyd could not start, and the exit status that says so.
struct StartupError {
  ExitCode code = kExitIoErr;
  std::string message;
};

/// The longest path a Unix socket address holds (sockaddr_un::sun_path less its NUL): 107 on
/// Linux.
std::size_t max_socket_path_bytes();

/// A problem with the control socket path that no retry fixes (empty, or longer than
/// max_socket_path_bytes()), or nullopt. Pure: nothing is created.
std::optional<std::string> socket_path_problem(const std::string& path);

/// The exit status for a device that cannot be opened: 66 when it does not exist (ENOENT,
/// ENOTDIR, ENXIO/ENODEV: no such device behind the node), 74 otherwise (busy, permission, I/O).
ExitCode device_open_exit(int errno_value);

/// The state directory, if it exists, is a directory this process can write (73 otherwise).
/// Pure: a missing one is fine here (prepare_state_dir creates it).
Expected<void, StartupError> check_state_dir(const std::string& state_dir);

/// The state directory, checked without changing it when it exists: it must be a directory
/// that this process can write. A missing one is created (with its parents). 73 on failure.
Expected<void, StartupError> prepare_state_dir(const std::string& state_dir);

}  // namespace nightsky
