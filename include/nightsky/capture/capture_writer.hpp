// Appends capture records (capture-format.md, version 1) as the daemon sends and reads bytes:
// one write(2) per record so that a crash loses at most the line being written (which readers
// then ignore as a torn last line), and sync() for fdatasync at the daemon's interval. The
// capture is the record of the night, so a full or failing disk must not stop acquisition:
// records wait in a bounded in-memory backlog and are retried on every append and sync; only
// backlog overflow loses records, and that is counted. Writing never throws.
#pragma once

#include "nightsky/capture/layer.hpp"

#include <sys/types.h>

#include <cstddef>
#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <string_view>

#include "nightsky/capture/capture_record.hpp"
#include "nightsky/core/result.hpp"
#include "nightsky/core/unique_fd.hpp"

namespace nightsky {

struct CaptureWriterOptions {
  std::size_t max_backlog_bytes = std::size_t{64} << 20;  ///< unwritten bytes kept in memory
  /// The write(2) to use; empty = ::write. A seam for tests (a disk that fills and empties).
  std::function<ssize_t(int fd, const void* buf, std::size_t count)> write_fn;
  /// A new capture's header is written, fdatasync'd (and the directory entry fsync'd) inside
  /// open(), which fails (leaving an empty file) when it cannot be: a session is then not begun
  /// rather than begun with a header held only in memory (nightskyd). false: the header waits in
  /// the backlog like any record.
  bool durable_header = false;
  /// Refuse (ELOOP) a path whose last component is a symbolic link, or a file of another user
  /// (nightskyd's state directory, state_dir_guard.hpp).
  bool no_follow = false;
};

struct CaptureWriterStatus {
  bool ok = true;                 ///< the latest write succeeded and nothing is waiting
  std::size_t backlog_bytes = 0;  ///< bytes waiting to be written
  int last_errno = 0;             ///< errno of the latest failure (kept after recovery), 0: none
  std::uint64_t records = 0;      ///< records accepted (written or waiting)
  std::uint64_t bytes_written = 0;
  std::uint64_t write_errors = 0;     ///< failed write(2) / fdatasync calls
  std::uint64_t dropped_records = 0;  ///< lost because the backlog was full
  std::uint64_t dropped_bytes = 0;
};

class CaptureWriter {
 public:
  /// Opens path for appending. A new (or empty) file gets the v1 header and one `# key: value`
  /// line per metadata entry. An existing capture is resumed: its first line must be the v1
  /// magic, and a torn last line left by a crash is cut off so the next record starts a line.
  /// Fails only when the file cannot be opened or is not a v1 capture, or (durable_header) when
  /// the header cannot be written and synced; otherwise a failed header write is kept in the
  /// backlog like any record.
  static Expected<CaptureWriter, CaptureError> open(const std::string& path,
                                                    const CaptureMetadata& metadata = {},
                                                    CaptureWriterOptions options = {});

  CaptureWriter(CaptureWriter&&) noexcept;
  CaptureWriter& operator=(CaptureWriter&&) noexcept;
  CaptureWriter(const CaptureWriter&) = delete;
  CaptureWriter& operator=(const CaptureWriter&) = delete;
  ~CaptureWriter();  ///< close()

  /// One line: `<t_ns> tx|rx <hex>`, `<t_ns> ev <text>` or `<t_ns> <type> <text>` (other).
  /// Newlines in text become spaces (a record is one line).
  void append(const CaptureRecord& rec) noexcept;
  void append_bytes(std::int64_t t_ns, CaptureRecord::Dir dir,
                    std::span<const std::uint8_t> bytes) noexcept;  ///< dir: tx or rx
  void append_event(std::int64_t t_ns, std::string_view text) noexcept;

  /// Retries the backlog, then fdatasync. false if anything is still unwritten or sync failed.
  bool sync() noexcept;
  /// sync(), then closes. Bytes still in the backlog are lost (and counted as dropped).
  void close() noexcept;

  const CaptureWriterStatus& status() const noexcept { return status_; }
  const std::string& path() const noexcept { return path_; }
  bool resumed() const noexcept { return resumed_; }  ///< appended to an existing capture
  std::size_t torn_bytes_removed() const noexcept { return torn_bytes_removed_; }

 private:
  CaptureWriter() = default;
  void format_line(std::int64_t t_ns, std::string_view type, std::string_view text_or_empty,
                   std::span<const std::uint8_t> hex_bytes, bool is_hex);
  void submit(bool is_record = true) noexcept;                    ///< line_ -> file or backlog
  std::size_t write_some(const char* p, std::size_t n) noexcept;  ///< bytes written; errno set
  bool flush_backlog() noexcept;
  void note_error(int err) noexcept;
  Expected<void, CaptureError> write_header_durably();

  UniqueFd fd_;
  std::string path_;
  CaptureWriterOptions options_;
  CaptureWriterStatus status_;
  std::string line_;     ///< reused formatting buffer
  std::string backlog_;  ///< unwritten bytes, [backlog_off_, size)
  std::size_t backlog_off_ = 0;
  bool resumed_ = false;
  std::size_t torn_bytes_removed_ = 0;
};

}  // namespace nightsky
