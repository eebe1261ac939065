// The capture's event vocabulary: the payload of every `ev` record
// (docs/capture-format-extensions.md), as types with their one writer and one reader. nightskyd
// writes these records and feeds them to the pipeline; replay parses the same text back. Whether
// replay equals live depends on these texts, so they are spelled here and nowhere else.
//
// Each payload is one JSON object with an "event" key naming its kind. Readers ignore keys they
// do not know (later writers may add some) and keep kinds they do not know as UnknownEvent.
#pragma once

#include "nightsky/capture/layer.hpp"

#include <cstdint>
#include <string>
#include <string_view>
#include <variant>

#include "nightsky/core/result.hpp"

namespace nightsky {

/// The kernel's clock-discipline state when the daemon read it (adjtimex), in SI units.
struct ClockState {
  /// No TIME_ERROR return, maxerror < 16 s and STA_UNSYNC clear (see clock_state_from_timex).
  bool synchronised = false;
  double esterror_s = 0.0;     ///< estimated error (timex.esterror, us -> s)
  double maxerror_s = 0.0;     ///< maximum error bound (timex.maxerror, us -> s)
  double offset_s = 0.0;       ///< last PLL/FLL offset (timex.offset, us or ns per STA_NANO)
  double frequency_ppm = 0.0;  ///< frequency correction (timex.freq, ppm with 16-bit fraction)
  int status_bits = 0;         ///< timex.status (STA_*)
  int state = 0;               ///< adjtimex return: TIME_OK 0, INS 1, DEL 2, OOP 3, WAIT 4, ERROR 5

  friend bool operator==(const ClockState&, const ClockState&) = default;
};

/// "TIME_OK", "TIME_INS", "TIME_DEL", "TIME_OOP", "TIME_WAIT", "TIME_ERROR" or "unknown".
std::string_view clock_state_name(int state);

/// {"event":"session","state":"start"|"resume"|"end",...}: a daemon session began, was resumed
/// by a restarted daemon, or ended.
struct SessionEvent {
  enum class State : std::uint8_t { start, resume, end };
  State state = State::start;
  std::string version;  ///< nightsky version of the writer (start, resume)
  std::string device;   ///< acquisition.device (start, resume)
  long long pid = 0;    ///< the daemon's pid (start, resume; 0: not written)
  /// The session's id, its directory name (e.g. "2026-12-13T12-34-56Z"); empty: not written.
  /// Captures with the same id are one night (a campaign groups them).
  std::string id;
};

/// {"event":"link","state":"open"|"closed",...}: the serial port was opened or closed. A close
/// ends the stream: the pipeline resets the link (pending request -> timeout) exactly there.
struct LinkEvent {
  enum class State : std::uint8_t { open, closed };
  State state = State::open;
  std::string device;  ///< open: the configured path
  std::string node;    ///< open: the resolved device node
  std::string reason;  ///< closed: why (device lost, stop, resume, session end)
};

/// {"event":"clock",...}: the clock-discipline state from now on (every key of ClockState).
struct ClockEvent {
  ClockState clock;
};

/// {"event":"clock_step","step_s":...,"expected_ns":...}: CLOCK_REALTIME stepped against the
/// monotonic clock by step_s (positive: forward) just before this record; `expected_ns` is what
/// it would have read without the step. Time tags after it are in a new time base: the pipeline
/// begins a new clock segment (docs/method.md, "Clock steps").
struct ClockStepEvent {
  double step_s = 0.0;
  std::int64_t expected_ns = 0;
};

/// {"event":"mark","text":...}: an operator's annotation (nightskyctl mark).
struct MarkEvent {
  std::string text;
};

/// {"event":"config","version":...,"toml":...}: the writer's effective configuration (every key,
/// after defaults, file and flags, as TOML) when a session starts or resumes, so that a replay
/// months later uses what the live night used (docs/capture-format-extensions.md).
struct ConfigEvent {
  std::string version;  ///< nightsky version of the writer
  std::string toml;     ///< the configuration, nightsky.toml syntax
};

/// An event of a kind this version does not know: kept (and skipped) for forward compatibility.
struct UnknownEvent {
  std::string kind;
};

using CaptureEvent = std::variant<SessionEvent, LinkEvent, ClockEvent, ClockStepEvent, MarkEvent,
                                  ConfigEvent, UnknownEvent>;

/// The `ev` record's payload: one line of JSON. Numbers read back bit for bit.
std::string format_event(const CaptureEvent& event);

/// Reads a payload back. An error (a message naming what is wrong) for text that is not a JSON
/// object with a string "event", or a clock event with a missing or mistyped key; other kinds
/// take defaults for missing keys.
Expected<CaptureEvent, std::string> parse_event(std::string_view text);

std::string_view to_string(SessionEvent::State s);
std::string_view to_string(LinkEvent::State s);

}  // namespace nightsky
