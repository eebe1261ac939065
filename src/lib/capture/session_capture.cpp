#include "nightsky/capture/session_capture.hpp"

#include <sys/stat.h>

#include <cerrno>

namespace nightsky {

namespace {

bool is_file(const std::string& p) {
  struct stat st {};
  return ::stat(p.c_str(), &st) == 0 && S_ISREG(st.st_mode);
}

}  // namespace

Expected<std::string, CaptureError> session_capture_file(const std::string& dir) {
  std::string base = dir;
  while (base.size() > 1 && base.back() == '/') base.pop_back();
  const std::string plain = base + "/" + kSessionCaptureName;
  if (is_file(plain)) return plain;
  const std::string archive = base + "/" + kSessionArchiveName;
  if (is_file(archive)) return archive;
  return Unexpected{CaptureError{dir, 0, ENOENT,
                                 std::string("a directory without a session capture (no ") +
                                     kSessionCaptureName + " or " + kSessionArchiveName + ")"}};
}

Expected<std::string, CaptureError> resolve_capture_path(const std::string& path) {
  struct stat st {};
  if (path != "-" && ::stat(path.c_str(), &st) == 0 && S_ISDIR(st.st_mode)) {
    return session_capture_file(path);
  }
  return path;
}

}  // namespace nightsky
