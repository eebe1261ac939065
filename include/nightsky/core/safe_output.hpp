// Files nightsky writes outside its own state directory (nightsky-report -o, nightsky-replay
// --samples-csv, nightsky-sim capture -o / --truth, nightskyd's [export] prometheus_textfile),
// written by one rule, so that nothing a user owns is replaced by accident:
//   - "-" is standard output;
//   - a symlink is followed to its target (also a dangling one: the target is created); the link
//     stays, its target is replaced; but a link the kernel's fs.protected_symlinks rule would not
//     let this user follow (one in a sticky world-writable directory such as /tmp, owned neither
//     by the user nor by the directory's owner) is refused, whether or not the sysctl is on: a
//     root-run program would otherwise replace any file a local user points it at;
//   - a FIFO, socket, character or block device or directory is refused before anything is
//     opened or written (no open() that could block on a FIFO or reach a device);
//   - a regular file (or a new one) is written to a temporary file in the target's directory,
//     fsync'd and renamed over the target: a reader sees the old file or the new one, and a
//     failure (disk full, kill) leaves the old file as it was.
// Every failure is an IoError naming the path; the programs exit with kExitCantCreate (73).
#pragma once

#include "nightsky/core/layer.hpp"

#include <optional>
#include <string>
#include <string_view>

#include "nightsky/core/io_error.hpp"
#include "nightsky/core/unique_fd.hpp"

namespace nightsky {

struct OutputTarget {
  std::string given;       ///< as the user named it
  std::string path;        ///< the file replaced or created (symlinks followed); empty: stdout
  bool to_stdout = false;  ///< given == "-"
  bool exists = false;     ///< `path` is an existing regular file (replaced)
  unsigned mode = 0;       ///< its permission bits, when it exists
};

/// Why the kernel's fs.protected_symlinks rule would refuse to let this process (its effective
/// uid) follow the symlink `link`: it is in a sticky world-writable directory and owned neither
/// by the follower nor by the directory's owner. nullopt when `link` is no such link.
std::optional<std::string> protected_symlink_problem(const std::string& link);

/// Where output named `given` goes; an error (naming `given`, and the link's target) for a
/// FIFO, socket, device or directory, a symlink loop, a link protected_symlink_problem refuses,
/// or a missing directory. Opens nothing.
IoResult<OutputTarget> resolve_output(std::string_view given);

struct OutputOptions {
  /// Permission bits of the file written. nullopt: a replaced file keeps its mode, a new one
  /// gets 0666 & ~umask (as any program's output does).
  std::optional<unsigned> mode;
};

/// One output being written: resolve_output(), then a temporary file beside the target (or
/// standard output), committed by rename. Destroyed uncommitted, the temporary file is removed.
class AtomicOutput {
 public:
  static IoResult<AtomicOutput> open(std::string_view given, OutputOptions options = {});
  AtomicOutput(AtomicOutput&& o) noexcept;
  AtomicOutput& operator=(AtomicOutput&& o) noexcept;
  AtomicOutput(const AtomicOutput&) = delete;
  AtomicOutput& operator=(const AtomicOutput&) = delete;
  ~AtomicOutput();

  const OutputTarget& target() const { return target_; }
  /// The descriptor to write to (the temporary file, or a duplicate of standard output).
  int fd() const { return fd_.get(); }
  /// The temporary file's path (empty for standard output).
  const std::string& temp_path() const { return tmp_; }

  /// Writes all of `bytes` (retrying short writes and EINTR).
  IoResult<void> write(std::string_view bytes);
  /// fsync, the mode, a last check that the target is still a regular file (or absent), rename
  /// over it, fsync of its directory. For standard output: nothing to do but report success.
  IoResult<void> commit();
  /// Removes the temporary file (also what the destructor does when not committed).
  void abandon();

 private:
  AtomicOutput() = default;
  OutputTarget target_;
  OutputOptions options_;
  UniqueFd fd_;
  std::string tmp_;
  bool done_ = false;
};

/// The whole of `content` as the output named `given`, by AtomicOutput.
IoResult<void> write_output(std::string_view given, std::string_view content,
                            OutputOptions options = {});

}  // namespace nightsky
