// PPS monitor: how far CLOCK_REALTIME is from the GPS second at each
// pulse-per-second edge, read through the RFC 2783 PPS API (/dev/ppsN, <sys/timepps.h> from
// pps-tools). Optional and read-only: chrony disciplines the clock from the same pulses; this
// only publishes what the kernel timestamped, as an independent check of the time tags.
#pragma once

#include "nightsky/daemon/layer.hpp"

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "nightsky/core/io_error.hpp"
#include "nightsky/core/time.hpp"
#include "nightsky/core/unique_fd.hpp"

namespace nightsky {

/// One assert edge as the kernel timestamped it.
struct PpsSample {
  std::uint64_t sequence = 0;  ///< assert_sequence: increments once per captured edge
  UtcNs assert_time;           ///< CLOCK_REALTIME when the edge was captured
  /// CLOCK_REALTIME minus the true second at the edge, s, in [-0.5, 0.5): the pulse marks a
  /// whole UTC second, so the edge time's fraction of a second is the clock's error (positive:
  /// the system clock is ahead). Valid when the clock is within half a second of UTC.
  double offset_s = 0.0;
  friend bool operator==(const PpsSample&, const PpsSample&) = default;
};

/// The fraction of a second of `edge`, mapped to [-0.5, 0.5) s (see PpsSample::offset_s).
double pps_offset_s(UtcNs edge);

/// Where PPS edges come from: a kernel PPS device, or a fake in tests.
class PpsSource {
 public:
  virtual ~PpsSource() = default;
  /// The most recent assert edge, without waiting; nullopt if none has been captured yet. The
  /// caller compares `sequence` with the previous one to see whether a new edge came.
  virtual IoResult<std::optional<PpsSample>> latest() = 0;
};

/// RFC 2783 on Linux: time_pps_create / time_pps_fetch with a zero timeout on /dev/ppsN.
class KernelPpsSource final : public PpsSource {
 public:
  /// Opens `path` (e.g. /dev/pps0), checks it is a PPS source that captures assert edges and
  /// asks for assert capture (best effort: setting parameters needs write access).
  static IoResult<std::unique_ptr<KernelPpsSource>> open(const std::string& path);
  IoResult<std::optional<PpsSample>> latest() override;
  const std::string& path() const { return path_; }

 private:
  KernelPpsSource() = default;
  std::string path_;
  UniqueFd fd_;  ///< with LinuxPPS the descriptor is the pps_handle_t
};

}  // namespace nightsky
