#include "nightsky/capture/stream_inputs.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstdlib>
#include <map>
#include <mutex>

#include "nightsky/core/unique_fd.hpp"

namespace nightsky {

namespace {

struct Spool {
  std::mutex mu;
  std::map<std::string, UniqueFd> files;  ///< input name -> its copy
};

Spool& spool() {
  static Spool s;
  return s;
}

std::string display(const std::string& path) {
  return path == "-" ? std::string("<stdin>") : path;
}

/// An unlinked temporary file for reading and writing.
int temp_file() {
  const char* t = std::getenv("TMPDIR");
  const std::string dir = (t != nullptr && *t != '\0') ? t : "/tmp";
  int fd = ::open(dir.c_str(), O_RDWR | O_TMPFILE | O_CLOEXEC, 0600);
  if (fd >= 0 || (errno != EOPNOTSUPP && errno != EISDIR && errno != ENOENT)) return fd;
  std::string tmpl = dir + "/nightsky-input-XXXXXX";
  fd = ::mkostemp(tmpl.data(), O_CLOEXEC);
  if (fd >= 0) ::unlink(tmpl.c_str());
  return fd;
}

bool is_stream(const std::string& path) {
  if (path == "-") return true;
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return false;  // the reader reports it
  return S_ISFIFO(st.st_mode) || S_ISCHR(st.st_mode) || S_ISSOCK(st.st_mode);
}

}  // namespace

Expected<void, CaptureError> spool_stream_inputs(const std::vector<std::string>& paths) {
  Spool& s = spool();
  std::lock_guard lock(s.mu);
  for (const auto& path : paths) {
    if (s.files.count(path) != 0 || !is_stream(path)) continue;
    UniqueFd in(path == "-" ? ::fcntl(STDIN_FILENO, F_DUPFD_CLOEXEC, 0)
                            : ::open(path.c_str(), O_RDONLY | O_CLOEXEC));
    if (!in) return Unexpected{CaptureError{display(path), 0, errno, "cannot open"}};
    UniqueFd out(temp_file());
    if (!out) {
      return Unexpected{
          CaptureError{display(path), 0, errno, "cannot make a temporary copy of the stream"}};
    }
    std::array<char, 1 << 16> buf{};
    for (;;) {
      const ssize_t n = ::read(in.get(), buf.data(), buf.size());
      if (n == 0) break;
      if (n < 0) {
        if (errno == EINTR) continue;
        return Unexpected{CaptureError{display(path), 0, errno, "cannot read"}};
      }
      for (ssize_t done = 0; done < n;) {
        const ssize_t w = ::write(out.get(), buf.data() + done, static_cast<std::size_t>(n - done));
        if (w < 0) {
          if (errno == EINTR) continue;
          return Unexpected{
              CaptureError{display(path), 0, errno, "cannot copy the stream to a temporary file"}};
        }
        done += w;
      }
    }
    s.files.emplace(path, std::move(out));
  }
  return {};
}

int spooled_input_fd(const std::string& path) {
  Spool& s = spool();
  std::lock_guard lock(s.mu);
  const auto it = s.files.find(path);
  return it == s.files.end() ? -1 : it->second.get();
}

}  // namespace nightsky
