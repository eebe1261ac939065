// Streaming reader of capture files, version 1 (capture-format.md). Built for whole nights
// (~100 MB, ~1.8 M records): 256 KiB read(2) calls into one buffer, and no allocation per record
// once the caller's CaptureRecord has grown (its vector and strings are reused). The common
// record, a well-formed tx/rx line, is parsed in one pass: SIMD hex (32 digits a step with AVX2
// where the CPU has it, else 16 with SSE2) whose first non-hex character is the newline; any
// other line (comments, events, malformed lines, a line at the end of the buffer) goes through
// the general parser, which finds the line with memchr and names what is wrong. Also reads from
// memory (tests, fuzzing) through the same code. zstd-compressed captures (recognised by the
// zstd magic number, whatever the name) are decompressed on the fly, a buffer at a time (or
// ahead, on a thread: CaptureReaderOptions::decompress_thread); `-` is stdin.
#pragma once

#include "nightsky/capture/layer.hpp"

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "nightsky/capture/capture_record.hpp"
#include "nightsky/core/result.hpp"
#include "nightsky/core/unique_fd.hpp"

namespace nightsky {

struct CaptureReaderOptions {
  bool return_other = false;  ///< return unknown record types as Dir::other (else skip)
  /// read(2) size. Larger buys nothing (a night is ~500 reads at this size) and costs page
  /// faults: each page of the buffer is faulted in once, dear on a virtual machine.
  std::size_t buffer_bytes = 256 << 10;
  std::size_t max_line_bytes = 64 << 20;  ///< a longer line is a (fatal) error
  /// A compressed regular file is decompressed ahead of the parser on a thread of its own
  /// (~4 MiB of buffers): a compressed night then replays about as fast as a plain one where a
  /// core is free. Off by default: not for a reader that stops after a few records, nor where
  /// every core already replays a night (campaign workers).
  bool decompress_thread = false;
};

class CaptureReader {
 public:
  /// Opens a file and reads its header: the magic line and the comment block that follows it.
  /// Plain or zstd-compressed (one or more frames; a truncated or corrupt stream is a fatal
  /// error naming the compressed byte offset). path "-" reads standard input (named "<stdin>");
  /// a session directory reads its one capture file (session_capture.hpp: `capture`, else
  /// `capture.zst`, never both).
  static Expected<CaptureReader, CaptureError> open(const std::string& path,
                                                    const CaptureReaderOptions& options = {});
  /// Reads a capture, plain or compressed, from a descriptor (a pipe, a socket, a file) until
  /// end of file; name is used in errors.
  static Expected<CaptureReader, CaptureError> from_fd(UniqueFd fd, std::string name,
                                                       const CaptureReaderOptions& options = {});
  /// Reads a capture held in memory, plain or compressed; data must outlive the reader. name is
  /// used in errors.
  static Expected<CaptureReader, CaptureError> from_memory(
      std::string_view data, std::string name = "<memory>",
      const CaptureReaderOptions& options = {});

  CaptureReader(CaptureReader&&) noexcept;
  CaptureReader& operator=(CaptureReader&&) noexcept;
  CaptureReader(const CaptureReader&) = delete;
  CaptureReader& operator=(const CaptureReader&) = delete;
  ~CaptureReader();

  /// true: rec holds the next tx / rx / ev record (or other, with return_other); false: end of
  /// input. An error names the malformed line; the next call continues after it, except after a
  /// read error or an over-long line (fatal(): every later call returns false).
  Expected<bool, CaptureError> next(CaptureRecord& rec);

  /// `# key: value` comments seen so far (after open: those of the header block).
  const CaptureMetadata& metadata() const noexcept;
  /// The first value for key, if any.
  std::optional<std::string_view> metadata_value(std::string_view key) const noexcept;

  const std::string& path() const noexcept;
  std::size_t line() const noexcept;       ///< last line number consumed
  std::uint64_t records() const noexcept;  ///< records returned
  /// Records of unknown types (skipped; with return_other, returned as Dir::other).
  std::uint64_t skipped_records() const noexcept;
  /// Bytes of input processed so far: of the file as stored, so for a compressed capture the
  /// compressed bytes the decoder has taken (progress against the file's size).
  std::uint64_t bytes_consumed() const noexcept;
  bool compressed() const noexcept;  ///< the input is zstd-compressed
  bool fatal() const noexcept;
  /// The last line had no newline (a crash mid-write): ignored, with warning().
  bool torn_last_line() const noexcept;
  const std::string& warning() const noexcept;  ///< empty when there is none

 private:
  struct Impl;
  explicit CaptureReader(std::unique_ptr<Impl> impl) noexcept;
  std::unique_ptr<Impl> impl_;
};

}  // namespace nightsky
