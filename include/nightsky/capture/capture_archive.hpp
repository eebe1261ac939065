// Compressed archives of finished capture files: `capture` becomes `capture.zst` (zstd, read
// back transparently by CaptureReader), a night's ~120 MB of hex text in a fraction of the space.
// The capture is the record of the night, so the plain file is removed only once a verified
// archive is durably in its place:
//   1. a `capture.zst.tmp` left by an interrupted attempt is removed;
//   2. the capture is compressed, streaming (zstd level 1 by default), into `capture.zst.tmp`
//      with zstd's content checksum and size; the file is fsynced;
//   3. the temporary file is read back (from the disk, its cached pages dropped), decompressed
//      and compared byte for byte with the capture;
//   4. it is renamed to `capture.zst` (atomic) and the directory is fsynced;
//   5. only then the capture is unlinked (and the directory fsynced again).
// A kill or power loss at any moment therefore leaves the plain capture, or a complete verified
// `capture.zst`, or both (the same night twice: a reader must take one of them, and calling
// archive_capture again finishes the job), plus perhaps a `.tmp`, which the next call removes.
// A failure (disk full, I/O error, the capture changing meanwhile) removes the `.tmp` and
// leaves the capture untouched.
#pragma once

#include "nightsky/capture/layer.hpp"

#include <sys/types.h>

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <string_view>

#include "nightsky/capture/capture_record.hpp"
#include "nightsky/core/result.hpp"

namespace nightsky {

/// The points archive_capture passes, in order (test seam: ArchiveOptions::step_hook).
enum class ArchiveStep : std::uint8_t {
  started,        ///< nothing done yet
  tmp_created,    ///< a stale `.tmp` removed, a new empty `.tmp` created
  chunk_written,  ///< some compressed bytes written to the `.tmp` (once per chunk)
  compressed,     ///< the whole capture compressed into the `.tmp`
  tmp_synced,     ///< the `.tmp` fsynced
  verified,       ///< the `.tmp` decompresses to the capture, byte for byte
  renamed,        ///< `.tmp` renamed to `.zst`
  dir_synced,     ///< the rename is durable
  plain_removed,  ///< the capture unlinked and the directory fsynced
};

/// "started", "tmp_created", ...
std::string_view to_string(ArchiveStep step) noexcept;

struct ArchiveOptions {
  /// zstd level. On capture text (hex of noisy quaternions) level 1 beats zstd's default 3 on
  /// every count: better ratio, faster compression, faster replay (docs/performance.md).
  int level = 1;
  std::size_t read_bytes = std::size_t{1} << 20;  ///< read(2) size for the capture
  /// The write(2) used for the `.tmp`; empty = ::write. A seam for tests (a disk that fills).
  std::function<ssize_t(int fd, const void* buf, std::size_t count)> write_fn;
  /// Called at each step; a seam for tests (a kill at a chosen point).
  std::function<void(ArchiveStep)> step_hook;
};

struct ArchiveResult {
  std::string archive_path;       ///< `<path>.zst`
  bool already_archived = false;  ///< the capture was gone and its `.zst` there: nothing done
  std::uint64_t plain_bytes = 0;
  std::uint64_t compressed_bytes = 0;
  double compress_s = 0.0;  ///< wall time of step 2 (compression, writing and fsync)
  double verify_s = 0.0;    ///< wall time of step 3
};

/// `path` + ".zst".
std::string archive_path_for(const std::string& path);

/// Compresses the finished capture `path` into `path.zst` and removes `path` (steps above).
/// Blocking (a whole night's compression and verification, plus the disk), no shared state: run
/// it on a background thread. The capture must no longer be written to; a change of its size or
/// modification time while it is archived fails the call (capture kept). Errors name the
/// capture and, where one is at fault, the other file; the capture is then left as it was.
Expected<ArchiveResult, CaptureError> archive_capture(const std::string& path,
                                                      const ArchiveOptions& options = {});

/// Whether the zstd file `archive` decompresses exactly to the file `plain`: complete frames,
/// checksums right, same bytes and length. The error names the first difference.
Expected<void, CaptureError> verify_archive(const std::string& archive, const std::string& plain);

}  // namespace nightsky
