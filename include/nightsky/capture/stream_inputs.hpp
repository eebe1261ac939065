// Capture inputs that can be read only once: standard input (`-`), a named FIFO, a pipe such as
// bash's `<(zcat x.cap.gz)` (/dev/fd/N), a character device. A program reads its captures more
// than once (the recorded configuration is looked for first, then the night is replayed, then
// --samples-csv reads it again), which a stream cannot give: the second open of a FIFO waits for
// a new writer for ever, and a pipe is empty the second time. spool_stream_inputs() therefore
// copies each such input, once, into an unlinked temporary file ($TMPDIR, else /tmp), and every
// CaptureReader::open of the same name reads that copy from its start, under the input's own
// name. Regular files and session directories are read in place, as before.
#pragma once

#include "nightsky/capture/layer.hpp"

#include <string>
#include <vector>

#include "nightsky/capture/capture_record.hpp"
#include "nightsky/core/result.hpp"

namespace nightsky {

/// Copies every path of `paths` that names a stream (above) into a temporary file, once (a name
/// given twice is read once). An error names the input (errno kept: ENOENT for a missing one).
Expected<void, CaptureError> spool_stream_inputs(const std::vector<std::string>& paths);

/// The descriptor of `path`'s copy (a temporary file, to be read with pread or reopened), or -1
/// when `path` was not spooled.
int spooled_input_fd(const std::string& path);

}  // namespace nightsky
