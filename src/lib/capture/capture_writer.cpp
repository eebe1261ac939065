#include "nightsky/capture/capture_writer.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <charconv>
#include <cstring>
#include <new>

namespace nightsky {
namespace {

constexpr char kHexDigits[] = "0123456789abcdef";

void append_one_line(std::string& out, std::string_view text) {
  // A record or comment is one line: newlines inside would start a malformed line.
  for (char c : text) out.push_back(c == '\n' ? ' ' : c);
}

/// Offset of the last '\n' in [0, size), or -1.
off_t find_last_newline(int fd, off_t size) {
  std::array<char, 65536> block{};
  off_t hi = size;
  while (hi > 0) {
    const off_t lo =
        hi > static_cast<off_t>(block.size()) ? hi - static_cast<off_t>(block.size()) : 0;
    const auto len = static_cast<std::size_t>(hi - lo);
    const ssize_t n = ::pread(fd, block.data(), len, lo);
    if (n != static_cast<ssize_t>(len)) return -1;
    for (std::size_t i = len; i-- > 0;) {
      if (block[i] == '\n') return lo + static_cast<off_t>(i);
    }
    hi = lo;
  }
  return -1;
}

}  // namespace

Expected<CaptureWriter, CaptureError> CaptureWriter::open(const std::string& path,
                                                          const CaptureMetadata& metadata,
                                                          CaptureWriterOptions options) {
  CaptureWriter w;
  w.path_ = path;
  w.options_ = std::move(options);
  const int nofollow = w.options_.no_follow ? O_NOFOLLOW | O_NONBLOCK : 0;
  w.fd_.reset(::open(path.c_str(), O_RDWR | O_CREAT | O_APPEND | O_CLOEXEC | nofollow, 0644));
  if (!w.fd_) {
    return Unexpected{CaptureError{path, 0, errno,
                                   errno == ELOOP && nofollow != 0
                                       ? "is a symbolic link: refused, not opened for appending"
                                       : "cannot open for appending"}};
  }

  struct stat st {};
  if (::fstat(w.fd_.get(), &st) != 0)
    return Unexpected{CaptureError{path, 0, errno, "cannot stat"}};
  if (w.options_.no_follow && (!S_ISREG(st.st_mode) || st.st_uid != ::geteuid())) {
    return Unexpected{
        CaptureError{path, 0, 0, "is not a regular file of this user: refused, not appended to"}};
  }
  bool fresh = true;
  if (S_ISREG(st.st_mode) && st.st_size > 0) {
    constexpr std::size_t kMagicLine = kCaptureMagicV1.size() + 1;
    std::array<char, kMagicLine> head{};
    const ssize_t n = ::pread(w.fd_.get(), head.data(), head.size(), 0);
    if (n < 0) return Unexpected{CaptureError{path, 0, errno, "cannot read"}};
    const std::string_view got(head.data(), static_cast<std::size_t>(n));
    if (got.size() == kMagicLine && got.substr(0, kCaptureMagicV1.size()) == kCaptureMagicV1 &&
        got.back() == '\n') {
      fresh = false;
      const off_t nl = find_last_newline(w.fd_.get(), st.st_size);
      if (nl + 1 < st.st_size) {
        // A crash mid-write left a partial last line; the next record must start a new line.
        if (nl < 0 || ::ftruncate(w.fd_.get(), nl + 1) != 0) {
          return Unexpected{CaptureError{path, 0, errno, "cannot cut off the torn last line"}};
        }
        w.torn_bytes_removed_ = static_cast<std::size_t>(st.st_size - (nl + 1));
      }
    } else if (got.size() < kMagicLine && kCaptureMagicV1.starts_with(got)) {
      // Only a torn header: nothing was recorded, start again.
      if (::ftruncate(w.fd_.get(), 0) != 0) {
        return Unexpected{CaptureError{path, 0, errno, "cannot truncate the torn header"}};
      }
      w.torn_bytes_removed_ = got.size();
    } else {
      return Unexpected{CaptureError{path, 1, 0,
                                     "existing file is not a nightsky capture v1 (first line is "
                                     "not '" +
                                         std::string(kCaptureMagicV1) + "'); not appending"}};
    }
  }
  w.resumed_ = !fresh;
  if (fresh) {
    w.line_.assign(kCaptureMagicV1);
    w.line_ += '\n';
    for (const auto& [key, value] : metadata) {
      w.line_ += "# ";
      append_one_line(w.line_, key);
      w.line_ += ": ";
      append_one_line(w.line_, value);
      w.line_ += '\n';
    }
    if (w.options_.durable_header) {
      if (auto h = w.write_header_durably(); !h) return Unexpected{h.error()};
    } else {
      w.submit(/*is_record=*/false);
    }
  }
  return w;
}

Expected<void, CaptureError> CaptureWriter::write_header_durably() {
  const std::size_t n = line_.size();
  const std::size_t w = write_some(line_.data(), n);
  const int write_err = errno;
  if (w != n || ::fdatasync(fd_.get()) != 0) {
    const int err = w != n ? write_err : errno;
    // Nothing half-written stays behind: the file is empty again (a resume writes it anew).
    [[maybe_unused]] const int cut = ::ftruncate(fd_.get(), 0);
    status_.bytes_written = 0;
    return Unexpected{CaptureError{
        path_, 0, err,
        w != n ? "cannot write the capture header" : "cannot sync the capture header"}};
  }
  // The file's name too: a crash now leaves the capture with its header, not no capture.
  const auto slash = path_.rfind('/');
  const std::string dir = slash == std::string::npos ? std::string(".") : path_.substr(0, slash);
  UniqueFd d(::open(dir.empty() ? "/" : dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC));
  if (d && ::fsync(d.get()) != 0 && errno != EINVAL) {
    return Unexpected{CaptureError{path_, 0, errno, "cannot sync the directory holding it"}};
  }
  return {};
}

CaptureWriter::CaptureWriter(CaptureWriter&& o) noexcept {
  *this = std::move(o);
}

CaptureWriter& CaptureWriter::operator=(CaptureWriter&& o) noexcept {
  if (this != &o) {
    close();
    fd_ = std::move(o.fd_);
    path_ = std::move(o.path_);
    options_ = std::move(o.options_);
    status_ = o.status_;
    line_ = std::move(o.line_);
    backlog_ = std::move(o.backlog_);
    backlog_off_ = o.backlog_off_;
    resumed_ = o.resumed_;
    torn_bytes_removed_ = o.torn_bytes_removed_;
  }
  return *this;
}

CaptureWriter::~CaptureWriter() {
  close();
}

void CaptureWriter::format_line(std::int64_t t_ns, std::string_view type, std::string_view text,
                                std::span<const std::uint8_t> hex_bytes, bool is_hex) {
  line_.clear();
  std::array<char, 24> num{};
  const auto res = std::to_chars(num.data(), num.data() + num.size(), t_ns);
  line_.append(num.data(), res.ptr);
  line_ += ' ';
  line_ += type;
  if (is_hex) {
    line_ += ' ';
    const std::size_t at = line_.size();
    line_.resize(at + 2 * hex_bytes.size());
    char* out = line_.data() + at;
    for (std::uint8_t b : hex_bytes) {
      *out++ = kHexDigits[b >> 4];
      *out++ = kHexDigits[b & 0x0F];
    }
  } else if (!text.empty()) {
    line_ += ' ';
    append_one_line(line_, text);
  }
  line_ += '\n';
}

void CaptureWriter::append(const CaptureRecord& rec) noexcept {
  switch (rec.dir) {
    case CaptureRecord::Dir::tx:
    case CaptureRecord::Dir::rx:
      append_bytes(rec.t_ns, rec.dir, rec.bytes);
      return;
    case CaptureRecord::Dir::ev:
      append_event(rec.t_ns, rec.text);
      return;
    case CaptureRecord::Dir::other:
      break;
  }
  if (!fd_) return;
  try {
    std::string type = rec.type.empty() ? std::string("other") : rec.type;
    for (char& c : type) {
      if (c == ' ' || c == '\n') c = '_';
    }
    format_line(rec.t_ns, type, rec.text, {}, false);
  } catch (const std::bad_alloc&) {
    ++status_.dropped_records;
    note_error(ENOMEM);
    return;
  }
  submit();
}

void CaptureWriter::append_bytes(std::int64_t t_ns, CaptureRecord::Dir dir,
                                 std::span<const std::uint8_t> bytes) noexcept {
  // An empty read or write carries nothing, and `<t_ns> tx ` with no hex is not a valid line.
  if (!fd_ || bytes.empty()) return;
  try {
    format_line(t_ns, dir == CaptureRecord::Dir::tx ? "tx" : "rx", {}, bytes, true);
  } catch (const std::bad_alloc&) {
    ++status_.dropped_records;
    status_.dropped_bytes += 2 * bytes.size();
    note_error(ENOMEM);
    return;
  }
  submit();
}

void CaptureWriter::append_event(std::int64_t t_ns, std::string_view text) noexcept {
  if (!fd_) return;
  try {
    format_line(t_ns, "ev", text, {}, false);
  } catch (const std::bad_alloc&) {
    ++status_.dropped_records;
    note_error(ENOMEM);
    return;
  }
  submit();
}

std::size_t CaptureWriter::write_some(const char* p, std::size_t n) noexcept {
  std::size_t done = 0;
  while (done < n) {
    const ssize_t w = options_.write_fn ? options_.write_fn(fd_.get(), p + done, n - done)
                                        : ::write(fd_.get(), p + done, n - done);
    if (w < 0) {
      if (errno == EINTR) continue;
      break;
    }
    if (w == 0) {  // not expected of a file; treat as an I/O error rather than spin
      errno = EIO;
      break;
    }
    done += static_cast<std::size_t>(w);
  }
  status_.bytes_written += done;
  return done;
}

void CaptureWriter::note_error(int err) noexcept {
  ++status_.write_errors;
  status_.last_errno = err;
  status_.ok = false;
}

bool CaptureWriter::flush_backlog() noexcept {
  if (backlog_off_ == backlog_.size()) return true;
  const std::size_t left = backlog_.size() - backlog_off_;
  const std::size_t w = write_some(backlog_.data() + backlog_off_, left);
  backlog_off_ += w;
  if (w == left) {
    backlog_.clear();
    backlog_off_ = 0;
    status_.backlog_bytes = 0;
    status_.ok = true;
    return true;
  }
  note_error(errno);
  if (backlog_off_ > backlog_.size() / 2) {  // keep the buffer from creeping
    backlog_.erase(0, backlog_off_);
    backlog_off_ = 0;
  }
  status_.backlog_bytes = backlog_.size() - backlog_off_;
  return false;
}

void CaptureWriter::submit(bool is_record) noexcept {
  const std::size_t n = line_.size();
  const std::uint64_t counted = is_record ? 1 : 0;
  status_.records += counted;
  if (!flush_backlog()) {
    // Still failing: queue behind the older bytes (order is the file's invariant), or drop.
    if (status_.backlog_bytes + n > options_.max_backlog_bytes) {
      status_.records -= counted;
      ++status_.dropped_records;
      status_.dropped_bytes += n;
      return;
    }
    try {
      backlog_.append(line_);
    } catch (const std::bad_alloc&) {
      status_.records -= counted;
      ++status_.dropped_records;
      status_.dropped_bytes += n;
      return;
    }
    status_.backlog_bytes = backlog_.size() - backlog_off_;
    return;
  }
  const std::size_t w = write_some(line_.data(), n);
  if (w == n) {
    status_.ok = true;
    return;
  }
  note_error(errno);
  if (w == 0 && n > options_.max_backlog_bytes) {
    status_.records -= counted;
    ++status_.dropped_records;
    status_.dropped_bytes += n;
    return;
  }
  // A partly written line must be completed whatever the bound, or the file gets a torn line
  // in its middle.
  try {
    backlog_.assign(line_, w);
  } catch (const std::bad_alloc&) {
    ++status_.dropped_records;
    status_.dropped_bytes += n - w;
    return;
  }
  backlog_off_ = 0;
  status_.backlog_bytes = backlog_.size();
}

bool CaptureWriter::sync() noexcept {
  if (!fd_) return false;
  const bool flushed = flush_backlog();
  if (::fdatasync(fd_.get()) != 0 && errno != EINVAL && errno != EROFS) {
    // EINVAL/EROFS: the target (a pipe, a character device) has nothing to sync.
    note_error(errno);
    return false;
  }
  return flushed;
}

void CaptureWriter::close() noexcept {
  if (!fd_) return;
  sync();
  if (status_.backlog_bytes > 0) {
    const auto lines = std::count(backlog_.begin() + static_cast<std::ptrdiff_t>(backlog_off_),
                                  backlog_.end(), '\n');
    status_.dropped_records += static_cast<std::uint64_t>(lines);
    status_.dropped_bytes += status_.backlog_bytes;
    backlog_.clear();
    backlog_off_ = 0;
    status_.backlog_bytes = 0;
  }
  fd_.reset();
}

}  // namespace nightsky
