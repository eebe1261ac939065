#include "nightsky/daemon/session_opener.hpp"

#include <filesystem>

#include <spdlog/spdlog.h>

#include "nightsky/capture/session_capture.hpp"
#include "nightsky/core/date_range.hpp"
#include "nightsky/core/time.hpp"

namespace nightsky {

namespace {

/// Why the system clock cannot name a session (a date outside kSupportedDates), or nullopt.
std::optional<std::string> unsupported_clock_date(const timespec& clock) {
  if (auto problem = unsupported_date(static_cast<std::int64_t>(clock.tv_sec))) {
    return "the system clock reads " + std::to_string(static_cast<long long>(clock.tv_sec)) +
           " s since 1970: " + *problem + "; no session is begun until the clock is set";
  }
  return std::nullopt;
}

}  // namespace

Expected<SessionChoice, StartupError> SessionOpener::choose(bool new_session,
                                                            const timespec& clock) const {
  if (auto bad_clock = unsupported_clock_date(clock)) {
    // A session is named after the clock (and its records time-tagged by it): not after a clock
    // that wrapped (2263 read as 1678). 75: the clock may be set right (chrony) before a retry.
    return Unexpected{StartupError{kExitTempFail, *bad_clock}};
  }
  const UtcNs now{static_cast<std::int64_t>(clock.tv_sec) * kNsPerSecond + clock.tv_nsec};
  auto s = open_session(state_dir_, new_session, now);
  if (!s) return Unexpected{StartupError{kExitCantCreate, s.error().message}};
  std::error_code ec;
  if (s.value().resumed && !std::filesystem::exists(s.value().capture_path(), ec) &&
      std::filesystem::exists(s.value().capture_path() + ".zst", ec)) {
    // An archived session is finished: it is never appended to (a plain capture beside its
    // archive would be a second, different night in one directory).
    spdlog::info("session {} is archived (capture.zst): starting a new one", s.value().path);
    s = open_session(state_dir_, true, now);
    if (!s) return Unexpected{StartupError{kExitCantCreate, s.error().message}};
  }
  SessionChoice choice{s.value(), std::nullopt};
  const std::string cap = choice.dir.capture_path();
  if (choice.dir.resumed && capture_without_header(cap)) {
    // Begun but never written (a crash or a full disk before the header): nothing was recorded,
    // so the session goes on with its header written again.
    spdlog::warn(
        "resume: capture {} has no complete header ({} bytes, nothing recorded): "
        "writing its header again",
        cap, std::filesystem::file_size(cap, ec));
    choice.dir.resumed = false;
  }
  if (choice.dir.resumed && std::filesystem::exists(cap, ec)) choice.resume_capture = cap;
  return choice;
}

Expected<CaptureWriter, StartupError> SessionOpener::open_capture(const SessionDir& session) const {
  const CaptureMetadata meta = {{"device", identity_.device},
                                {"baud", std::to_string(identity_.baud)},
                                {"writer", "nightskyd " + identity_.version}};
  CaptureWriterOptions wopts;
  wopts.durable_header = true;  // a session exists only once its header is on the disk
  wopts.no_follow = true;       // the state directory is the daemon's alone
  auto w = CaptureWriter::open(session.capture_path(), meta, std::move(wopts));
  if (!w) {
    abandon_new_session(state_dir_, session);
    return Unexpected{StartupError{
        kExitCantCreate, "cannot open capture: " + w.error().to_string() +
                             (session.resumed ? std::string{} : " (no session was begun)")}};
  }
  return std::move(w.value());
}

}  // namespace nightsky
