// nightskyd's log format. Under systemd, stderr is a stream to the journal, which stamps every
// line with its own time and reads a priority from a leading "<N>" (sd-daemon(3): SD_ERR "<3>",
// SD_WARNING "<4>", SD_INFO "<6>", SD_DEBUG "<7>"). So when $JOURNAL_STREAM names stderr
// (systemd.exec(5): "DEV:INO" in decimal, the device and inode of the stream the service manager
// connected; a child that inherits the variable but not the descriptor must not believe it),
// lines are "<N>message" with no timestamp of our own, and `journalctl -p warning` finds the
// warnings. Otherwise (a terminal, a file, a test) they are plain timestamped lines.
#pragma once

#include "nightsky/daemon/layer.hpp"

#include <sys/types.h>

#include <memory>
#include <string>

#include <spdlog/spdlog.h>

namespace nightsky {

/// True when `journal_stream` (the value of $JOURNAL_STREAM, may be null) is "DEV:INO" naming
/// exactly `dev` and `ino`. Anything malformed is false.
bool journal_stream_names(const char* journal_stream, dev_t dev, ino_t ino);

/// journal_stream_names($JOURNAL_STREAM, fstat(2) of stderr).
bool stderr_is_journal();

/// The syslog priority (0..7) journald reads from a "<N>" prefix, for an spdlog level:
/// critical 2, err 3, warn 4, info 6, debug and trace 7.
int journal_priority(spdlog::level::level_enum level);

/// The spdlog pattern: "%*%v" (the "<N>" flag, then the message) for the journal, the
/// timestamped "[date time] [name] [level] message" otherwise.
std::string log_pattern(bool journal);

/// A formatter for `pattern` with the "%*" flag (journal_priority as "<N>") registered.
std::unique_ptr<spdlog::formatter> make_log_formatter(bool journal);

/// Makes the default logger a stderr logger named `name` in the format above (journal when
/// stderr_is_journal()). Returns whether the journal format was chosen.
bool setup_daemon_logging(const std::string& name, spdlog::level::level_enum level);

}  // namespace nightsky
