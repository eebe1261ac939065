#include "nightsky/daemon/pps_monitor.hpp"

#include <fcntl.h>
#include <sys/timepps.h>

#include <cerrno>

#include "nightsky/core/errno_text.hpp"

namespace nightsky {

double pps_offset_s(UtcNs edge) {
  std::int64_t frac = edge.ns % kNsPerSecond;
  if (frac < 0) frac += kNsPerSecond;                  // [0, 1 s) also before 1970
  if (frac >= kNsPerSecond / 2) frac -= kNsPerSecond;  // [-0.5 s, 0.5 s)
  return static_cast<double>(frac) * 1e-9;
}

IoResult<std::unique_ptr<KernelPpsSource>> KernelPpsSource::open(const std::string& path) {
  std::unique_ptr<KernelPpsSource> src(new KernelPpsSource());
  src->path_ = path;
  // Read-write so that time_pps_setparams may select assert capture; read-only still fetches.
  int fd = ::open(path.c_str(), O_RDWR | O_CLOEXEC);
  if (fd < 0 && (errno == EACCES || errno == EPERM))
    fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return Unexpected{last_os_error("cannot open PPS device ", path)};
  src->fd_.reset(fd);

  pps_handle_t handle{};
  if (::time_pps_create(fd, &handle) != 0) {
    return Unexpected{last_os_error(path, " is not a PPS device (time_pps_create)")};
  }
  int caps = 0;
  if (::time_pps_getcap(handle, &caps) != 0)
    return Unexpected{last_os_error("time_pps_getcap on ", path)};
  if ((caps & PPS_CAPTUREASSERT) == 0) {
    return Unexpected{plain_error("PPS device " + path + " cannot capture assert edges")};
  }
  pps_params_t params{};
  if (::time_pps_getparams(handle, &params) == 0 && (params.mode & PPS_CAPTUREASSERT) == 0) {
    params.mode |= PPS_CAPTUREASSERT;
    // Fails without write access; the kernel's default for most drivers is assert capture.
    (void)::time_pps_setparams(handle, &params);
  }
  return src;
}

IoResult<std::optional<PpsSample>> KernelPpsSource::latest() {
  pps_info_t info{};
  const timespec no_wait{0, 0};  // return the last edge now instead of waiting for the next
  if (::time_pps_fetch(fd_.get(), PPS_TSFMT_TSPEC, &info, &no_wait) != 0) {
    return Unexpected{last_os_error("time_pps_fetch on ", path_)};
  }
  if (info.assert_sequence == 0) return std::optional<PpsSample>{};
  PpsSample s;
  s.sequence = info.assert_sequence;
  s.assert_time = UtcNs{static_cast<std::int64_t>(info.assert_timestamp.tv_sec) * kNsPerSecond +
                        static_cast<std::int64_t>(info.assert_timestamp.tv_nsec)};
  s.offset_s = pps_offset_s(s.assert_time);
  return std::optional<PpsSample>{s};
}

}  // namespace nightsky
