// Operator marks (`nightskyctl mark TEXT`), bounded: a night's marks live in the daemon's memory
// and in every stats document, so a client sending marks in a loop must not grow either without
// limit. The newest kMaxMarks are kept; older ones are counted (and their time span kept).
#pragma once

#include "nightsky/pipeline/layer.hpp"

#include <cstdint>
#include <deque>
#include <optional>
#include <string>
#include <string_view>

#include "nightsky/core/time.hpp"

namespace nightsky {

/// Marks kept in memory and in the stats document (a mark every 30 s over 8 hours fits).
inline constexpr std::size_t kMaxMarks = 1000;
/// Bytes of one mark's text, after bounded_mark_text(): with JSON escaping at most doubling it,
/// kMaxMarks marks stay under half of the control socket's default 1 MiB client queue.
inline constexpr std::size_t kMaxMarkTextBytes = 200;

struct Mark {
  UtcNs t;
  std::string text;
};

/// The text as it is kept: invalid UTF-8 bytes as U+FFFD, control characters as spaces, cut to
/// kMaxMarkTextBytes bytes at a character boundary (a cut text ends in "..." within the limit;
/// *cut, if given, says whether it was cut).
std::string bounded_mark_text(std::string_view text, bool* cut = nullptr);

class MarkLog {
 public:
  /// Adds a mark with bounded_mark_text(text); drops the oldest beyond kMaxMarks.
  void add(UtcNs t, std::string_view text);

  const std::deque<Mark>& kept() const { return kept_; }
  std::uint64_t total() const { return total_; }  ///< every mark added
  std::uint64_t dropped() const { return total_ - kept_.size(); }
  std::uint64_t truncated() const { return truncated_; }  ///< texts cut to the limit
  /// Time span of the dropped marks (nullopt when none was dropped).
  std::optional<UtcNs> dropped_first() const { return dropped_first_; }
  std::optional<UtcNs> dropped_last() const { return dropped_last_; }

 private:
  std::deque<Mark> kept_;
  std::uint64_t total_ = 0;
  std::uint64_t truncated_ = 0;
  std::optional<UtcNs> dropped_first_, dropped_last_;
};

}  // namespace nightsky
