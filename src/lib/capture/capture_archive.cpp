#include "nightsky/capture/capture_archive.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zstd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "nightsky/core/unique_fd.hpp"

namespace nightsky {
namespace {

struct CCtxFree {
  void operator()(ZSTD_CCtx* c) const noexcept { ZSTD_freeCCtx(c); }
};
struct DCtxFree {
  void operator()(ZSTD_DCtx* d) const noexcept { ZSTD_freeDCtx(d); }
};

double now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

std::string dir_of(const std::string& path) {
  const std::size_t slash = path.rfind('/');
  if (slash == std::string::npos) return ".";
  if (slash == 0) return "/";
  return path.substr(0, slash);
}

/// read(2) until n bytes or end of file; -1 with errno on error.
ssize_t read_full(int fd, char* buf, std::size_t n) {
  std::size_t got = 0;
  while (got < n) {
    const ssize_t r = ::read(fd, buf + got, n - got);
    if (r < 0) {
      if (errno == EINTR) continue;
      return -1;
    }
    if (r == 0) break;
    got += static_cast<std::size_t>(r);
  }
  return static_cast<ssize_t>(got);
}

/// fsync of a directory, so that a rename or unlink in it is durable.
bool sync_dir(const std::string& dir) {
  UniqueFd d(::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC));
  return d && ::fsync(d.get()) == 0;
}

/// Decompresses `zfd` and compares it with `pfd` (both at offset 0). Errors name `zname`.
Expected<void, CaptureError> compare_streams(int zfd, const std::string& zname, int pfd,
                                             const std::string& pname) {
  const auto fail = [&](std::string message, int err = 0) {
    return Unexpected{CaptureError{zname, 0, err, std::move(message)}};
  };
  std::unique_ptr<ZSTD_DCtx, DCtxFree> d(ZSTD_createDCtx());
  if (!d) return fail("cannot create a zstd decoder");
  std::vector<char> in_buf(ZSTD_DStreamInSize());
  std::vector<char> out_buf(ZSTD_DStreamOutSize());
  std::vector<char> plain_buf(out_buf.size());
  std::uint64_t in_base = 0, out_total = 0;
  std::size_t hint = 1;
  bool any_input = false;
  for (;;) {
    const ssize_t n = read_full(zfd, in_buf.data(), in_buf.size());
    if (n < 0) return fail("cannot read", errno);
    if (n == 0) break;
    any_input = true;
    ZSTD_inBuffer in{in_buf.data(), static_cast<std::size_t>(n), 0};
    while (in.pos < in.size) {
      ZSTD_outBuffer out{out_buf.data(), out_buf.size(), 0};
      hint = ZSTD_decompressStream(d.get(), &out, &in);
      if (ZSTD_isError(hint)) {
        return fail("corrupt zstd data at compressed byte offset " +
                    std::to_string(in_base + in.pos) + " (" + ZSTD_getErrorName(hint) + ")");
      }
      if (out.pos == 0) continue;
      const ssize_t p = read_full(pfd, plain_buf.data(), out.pos);
      if (p < 0) return Unexpected{CaptureError{pname, 0, errno, "cannot read"}};
      const auto got = static_cast<std::size_t>(p);
      const std::size_t common = std::min(got, out.pos);
      if (std::memcmp(plain_buf.data(), out_buf.data(), common) != 0) {
        const auto* a = reinterpret_cast<const unsigned char*>(plain_buf.data());
        const auto* b = reinterpret_cast<const unsigned char*>(out_buf.data());
        std::size_t at = 0;
        while (a[at] == b[at]) ++at;
        return fail("differs from " + pname + " at byte " + std::to_string(out_total + at));
      }
      if (got < out.pos) {
        return fail("decompresses to more bytes than " + pname + " holds (" +
                    std::to_string(out_total + got) + ")");
      }
      out_total += out.pos;
    }
    in_base += static_cast<std::uint64_t>(n);
  }
  if (!any_input) return fail("empty file (no zstd frame)");
  // Flush what the decoder still holds for the last frame (output larger than one buffer).
  while (hint != 0) {
    ZSTD_inBuffer in{in_buf.data(), 0, 0};
    ZSTD_outBuffer out{out_buf.data(), out_buf.size(), 0};
    hint = ZSTD_decompressStream(d.get(), &out, &in);
    if (ZSTD_isError(hint)) {
      return fail("corrupt zstd data at compressed byte offset " + std::to_string(in_base) + " (" +
                  ZSTD_getErrorName(hint) + ")");
    }
    if (out.pos == 0 && hint != 0) {
      return fail("truncated zstd data: ends inside a frame at compressed byte offset " +
                  std::to_string(in_base));
    }
    const ssize_t p = read_full(pfd, plain_buf.data(), out.pos);
    if (p < 0) return Unexpected{CaptureError{pname, 0, errno, "cannot read"}};
    if (static_cast<std::size_t>(p) != out.pos ||
        std::memcmp(plain_buf.data(), out_buf.data(), out.pos) != 0) {
      return fail("differs from " + pname + " after byte " + std::to_string(out_total));
    }
    out_total += out.pos;
  }
  char extra = 0;
  const ssize_t more = read_full(pfd, &extra, 1);
  if (more < 0) return Unexpected{CaptureError{pname, 0, errno, "cannot read"}};
  if (more > 0) {
    return fail("decompresses to " + std::to_string(out_total) + " bytes, fewer than " + pname +
                " holds");
  }
  return {};
}

/// Why a step of archive_capture failed: the message and the errno (0: none).
struct StepFailure {
  std::string message;
  int err = 0;
};

/// Compresses in_fd (plain_bytes long) into out_fd (the .tmp), streaming, with a checksum;
/// the bytes written are added to `written`.
std::optional<StepFailure> compress_into(int in_fd, int out_fd, const std::string& tmp,
                                         std::uint64_t plain_bytes, const ArchiveOptions& options,
                                         std::uint64_t& written) {
  std::unique_ptr<ZSTD_CCtx, CCtxFree> c(ZSTD_createCCtx());
  if (!c) return StepFailure{"cannot create a zstd encoder"};
  const auto set = [&](ZSTD_cParameter p, int v) {
    return !ZSTD_isError(ZSTD_CCtx_setParameter(c.get(), p, v));
  };
  if (!set(ZSTD_c_compressionLevel, options.level) || !set(ZSTD_c_checksumFlag, 1) ||
      ZSTD_isError(ZSTD_CCtx_setPledgedSrcSize(c.get(), plain_bytes))) {
    return StepFailure{"bad zstd parameters (level " + std::to_string(options.level) + ")"};
  }
  std::vector<char> in_buf(std::max<std::size_t>(options.read_bytes, 4096));
  std::vector<char> out_buf(ZSTD_CStreamOutSize());
  const auto write_all = [&](const char* p, std::size_t n) -> bool {
    while (n > 0) {
      const ssize_t w = options.write_fn ? options.write_fn(out_fd, p, n) : ::write(out_fd, p, n);
      if (w < 0) {
        if (errno == EINTR) continue;
        return false;
      }
      if (w == 0) {  // not expected from a regular file; do not spin
        errno = EIO;
        return false;
      }
      p += w;
      n -= static_cast<std::size_t>(w);
      written += static_cast<std::uint64_t>(w);
    }
    return true;
  };
  for (bool last = false; !last;) {
    const ssize_t n = read_full(in_fd, in_buf.data(), in_buf.size());
    if (n < 0) return StepFailure{"cannot read", errno};
    last = n == 0;
    ZSTD_inBuffer in{in_buf.data(), static_cast<std::size_t>(n), 0};
    const ZSTD_EndDirective mode = last ? ZSTD_e_end : ZSTD_e_continue;
    for (;;) {
      ZSTD_outBuffer o{out_buf.data(), out_buf.size(), 0};
      const std::size_t r = ZSTD_compressStream2(c.get(), &o, &in, mode);
      if (ZSTD_isError(r)) {
        // srcSize_wrong: the capture grew or shrank while it was read.
        return StepFailure{std::string("zstd compression failed (") + ZSTD_getErrorName(r) +
                           "; was the capture still being written?)"};
      }
      if (o.pos > 0) {
        if (!write_all(out_buf.data(), o.pos)) return StepFailure{"cannot write " + tmp, errno};
        if (options.step_hook) options.step_hook(ArchiveStep::chunk_written);
      }
      if (last ? r == 0 : in.pos == in.size) break;
    }
  }
  return std::nullopt;
}

/// Reads the .tmp back through a new descriptor and compares it with the capture, read again
/// from its start; the capture must not have changed (size, mtime) since `st`.
std::optional<StepFailure> verify_tmp(const std::string& tmp, int plain_fd, const std::string& path,
                                      const struct stat& st) {
  {
    UniqueFd z(::open(tmp.c_str(), O_RDONLY | O_NOFOLLOW | O_CLOEXEC));
    if (!z) return StepFailure{"cannot reopen " + tmp, errno};
    if (::lseek(plain_fd, 0, SEEK_SET) != 0) return StepFailure{"cannot seek", errno};
    if (auto v = compare_streams(z.get(), tmp, plain_fd, path); !v) {
      return StepFailure{"verification failed: " + v.error().to_string()};
    }
  }
  struct stat st2 {};
  if (::fstat(plain_fd, &st2) != 0) return StepFailure{"cannot stat", errno};
  if (st2.st_size != st.st_size || st2.st_mtim.tv_sec != st.st_mtim.tv_sec ||
      st2.st_mtim.tv_nsec != st.st_mtim.tv_nsec) {
    return StepFailure{"changed while it was archived (still being written?)"};
  }
  return std::nullopt;
}

}  // namespace

std::string_view to_string(ArchiveStep step) noexcept {
  switch (step) {
    case ArchiveStep::started:
      return "started";
    case ArchiveStep::tmp_created:
      return "tmp_created";
    case ArchiveStep::chunk_written:
      return "chunk_written";
    case ArchiveStep::compressed:
      return "compressed";
    case ArchiveStep::tmp_synced:
      return "tmp_synced";
    case ArchiveStep::verified:
      return "verified";
    case ArchiveStep::renamed:
      return "renamed";
    case ArchiveStep::dir_synced:
      return "dir_synced";
    case ArchiveStep::plain_removed:
      return "plain_removed";
  }
  return "?";
}

std::string archive_path_for(const std::string& path) {
  return path + ".zst";
}

Expected<void, CaptureError> verify_archive(const std::string& archive, const std::string& plain) {
  UniqueFd z(::open(archive.c_str(), O_RDONLY | O_NOFOLLOW | O_CLOEXEC));
  if (!z) return Unexpected{CaptureError{archive, 0, errno, "cannot open"}};
  UniqueFd p(::open(plain.c_str(), O_RDONLY | O_NOFOLLOW | O_CLOEXEC));
  if (!p) return Unexpected{CaptureError{plain, 0, errno, "cannot open"}};
  return compare_streams(z.get(), archive, p.get(), plain);
}

Expected<ArchiveResult, CaptureError> archive_capture(const std::string& path,
                                                      const ArchiveOptions& options) {
  const auto step = [&](ArchiveStep s) {
    if (options.step_hook) options.step_hook(s);
  };
  step(ArchiveStep::started);
  ArchiveResult res;
  res.archive_path = archive_path_for(path);
  const std::string tmp = res.archive_path + ".tmp";
  const std::string dir = dir_of(path);
  // Every failure is about the capture (which is kept), naming the file at fault.
  const auto fail = [&](std::string message, int err = 0) {
    return Unexpected{CaptureError{path, 0, err, std::move(message)}};
  };

  UniqueFd plain(::open(path.c_str(), O_RDONLY | O_NOFOLLOW | O_CLOEXEC));
  if (!plain) {
    const int err = errno;
    struct stat zst {};
    if (err == ENOENT && ::stat(res.archive_path.c_str(), &zst) == 0) {
      // Done by an earlier call that was interrupted after its last step.
      (void)::unlink(tmp.c_str());
      res.already_archived = true;
      res.compressed_bytes = static_cast<std::uint64_t>(zst.st_size);
      return res;
    }
    return fail("cannot open", err);
  }
  struct stat st {};
  if (::fstat(plain.get(), &st) != 0) return fail("cannot stat", errno);
  if (!S_ISREG(st.st_mode)) return fail("not a regular file");
  res.plain_bytes = static_cast<std::uint64_t>(st.st_size);
  (void)::posix_fadvise(plain.get(), 0, 0, POSIX_FADV_SEQUENTIAL);

  // 1. A stale .tmp (an interrupted attempt) is never complete: remove it.
  if (::unlink(tmp.c_str()) != 0 && errno != ENOENT) {
    return fail("cannot remove the stale " + tmp, errno);
  }
  UniqueFd out(
      ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, st.st_mode & 0666));
  if (!out) return fail("cannot create " + tmp, errno);
  step(ArchiveStep::tmp_created);
  // From here on a failure removes the .tmp: on a full disk it is what holds the space.
  const auto fail_tmp = [&](std::string message, int err = 0) {
    out.reset();
    (void)::unlink(tmp.c_str());
    return fail(std::move(message) + "; the capture is kept", err);
  };

  // 2. Compress, streaming.
  const double t0 = now_s();
  if (auto f = compress_into(plain.get(), out.get(), tmp, res.plain_bytes, options,
                             res.compressed_bytes))
    return fail_tmp(std::move(f->message), f->err);
  step(ArchiveStep::compressed);
  if (::fsync(out.get()) != 0) return fail_tmp("cannot fsync " + tmp, errno);
  res.compress_s = now_s() - t0;
  step(ArchiveStep::tmp_synced);

  // 3. Verify what is on the disk: drop the (now clean) cached pages of the .tmp, read it
  // back through a new descriptor and compare with the capture, read again from its start.
  const double t1 = now_s();
  (void)::posix_fadvise(out.get(), 0, 0, POSIX_FADV_DONTNEED);
  out.reset();
  if (auto f = verify_tmp(tmp, plain.get(), path, st))
    return fail_tmp(std::move(f->message), f->err);
  res.verify_s = now_s() - t1;
  step(ArchiveStep::verified);

  // 4. Into place, durably.
  if (::rename(tmp.c_str(), res.archive_path.c_str()) != 0) {
    return fail_tmp("cannot rename " + tmp + " to " + res.archive_path, errno);
  }
  step(ArchiveStep::renamed);
  if (!sync_dir(dir)) {
    // The archive is complete and verified, but its name may not survive a power loss: keep
    // the capture too (both are the same night) and report.
    return fail("cannot fsync the directory " + dir + " after the rename; the capture is kept",
                errno);
  }
  step(ArchiveStep::dir_synced);

  // 5. Only now the plain capture goes.
  plain.reset();
  if (::unlink(path.c_str()) != 0) {
    return fail("archived to " + res.archive_path + " but cannot remove the capture", errno);
  }
  (void)sync_dir(dir);
  step(ArchiveStep::plain_removed);
  return res;
}

}  // namespace nightsky
