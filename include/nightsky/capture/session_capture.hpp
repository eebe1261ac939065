// Which file holds a session directory's capture. nightskyd's session directory holds `capture`
// (the night being recorded, or a finished one not yet archived), or `capture.zst` (archived,
// capture_archive.hpp), or, after a crash between the archive's rename and the removal of the
// plain file, both: the same night twice, of which exactly one must be read. The plain file is
// taken then: it is the original (archive_capture never writes it), and the archive beside it
// was renamed into place only once verified equal to it. `capture.zst.tmp` is never complete and
// never read.
#pragma once

#include "nightsky/capture/layer.hpp"

#include <string>

#include "nightsky/capture/capture_record.hpp"
#include "nightsky/core/result.hpp"

namespace nightsky {

inline constexpr const char* kSessionCaptureName = "capture";
inline constexpr const char* kSessionArchiveName = "capture.zst";

/// DIR/capture if it exists, else DIR/capture.zst; an error (ENOENT) naming the directory when
/// neither does.
Expected<std::string, CaptureError> session_capture_file(const std::string& dir);

/// `path` itself, or for a directory its session capture (session_capture_file).
Expected<std::string, CaptureError> resolve_capture_path(const std::string& path);

/// True when `path` is a regular file holding no more than a torn header: empty, or a strict
/// prefix of the v1 magic line (`# nights`). Such a capture recorded nothing; a writer that
/// resumes it writes the header anew (capture_writer.hpp) instead of replaying it.
bool capture_without_header(const std::string& path);

}  // namespace nightsky
