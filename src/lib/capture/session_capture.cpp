#include "nightsky/capture/session_capture.hpp"

#include <sys/stat.h>

#include <fcntl.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <string_view>

#include "nightsky/core/unique_fd.hpp"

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

bool capture_without_header(const std::string& path) {
  UniqueFd fd(::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NOFOLLOW | O_NONBLOCK));
  struct stat st {};
  if (!fd || ::fstat(fd.get(), &st) != 0 || !S_ISREG(st.st_mode)) return false;
  const std::size_t magic_line = kCaptureMagicV1.size() + 1;
  if (static_cast<std::size_t>(st.st_size) >= magic_line) return false;
  std::array<char, 64> head{};
  const ssize_t n = ::pread(fd.get(), head.data(), head.size(), 0);
  if (n < 0 || static_cast<std::size_t>(n) >= magic_line) return false;
  return kCaptureMagicV1.starts_with(std::string_view(head.data(), static_cast<std::size_t>(n)));
}

Expected<std::string, CaptureError> resolve_capture_path(const std::string& path) {
  struct stat st {};
  if (path != "-" && ::stat(path.c_str(), &st) == 0 && S_ISDIR(st.st_mode)) {
    return session_capture_file(path);
  }
  return path;
}

}  // namespace nightsky
