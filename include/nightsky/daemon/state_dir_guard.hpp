// nightskyd's state directory is its own (issue 21): a root-run daemon must not follow a link,
// or write into a file, that another local user planted there. At start-up, before anything is
// created or written, the state directory must be a directory owned by the daemon's user and
// writable by no one else, and each of its entries, and each entry of its session directories,
// must be owned by that user and not a symbolic link, but for `current` (nightskyd's own link,
// which must name a session directory of the state directory by a plain name). Together with
// O_NOFOLLOW on every file nightskyd opens there (session.cpp, capture_writer.hpp), nothing
// under the state directory is reached through a link. The refusal names the entry and says what
// to do; nightskyd then exits 73 (docs/exit-codes.md).
#pragma once

#include "nightsky/daemon/layer.hpp"

#include <string>

#include "nightsky/core/io_error.hpp"

namespace nightsky {

/// Nothing when `state_dir` is missing (nightskyd creates it) or passes the rules above; else an
/// error naming the offending path. Reads only (lstat, readdir, readlink).
IoResult<void> check_state_dir_is_ours(const std::string& state_dir);

}  // namespace nightsky
