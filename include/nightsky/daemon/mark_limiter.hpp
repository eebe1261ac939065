// How many marks a socket client may add (nightskyctl(1) "mark"; issue 21): each mark is a
// capture record, so a client that floods `mark` would cost the disk (what a flood grew a capture
// by before these limits: docs/performance.md). Two token buckets, one per connection and one
// for all of them, and a budget per session ([daemon] keys, defaults here):
//   - per connection: a burst of mark_burst (10), then mark_rate_hz (1) marks per second;
//   - all connections together: a burst of mark_total_burst (30), then mark_total_rate_hz (5)
//     per second;
//   - a session (a night's capture) holds at most max_marks_per_session (2000) marks, resumed
//     ones included: a mark record is at most ~260 bytes, so marks add at most ~0.5 MB to a
//     night's capture by default.
// A mark over a limit is refused with an error reply naming the limit, and counted (status
// `socket.marks_refused_rate`, `socket.marks_refused_budget`); nothing is written. MarkDesk is
// the `mark` command's admission: the budget, then the limiter, then the text bounded as the
// capture will keep it.
#pragma once

#include "nightsky/daemon/layer.hpp"

#include <chrono>
#include <cstdint>
#include <string>
#include <string_view>
#include <unordered_map>

#include "nightsky/core/result.hpp"

namespace nightsky {

struct MarkLimits {
  double client_burst = 10.0;        ///< [daemon.mark_burst]
  double client_rate_hz = 1.0;       ///< [daemon.mark_rate_hz]
  double total_burst = 30.0;         ///< [daemon.mark_total_burst]
  double total_rate_hz = 5.0;        ///< [daemon.mark_total_rate_hz]
  std::uint64_t per_session = 2000;  ///< [daemon.max_marks_per_session]
};

/// A token bucket: `burst` tokens, refilled at `rate_hz`; starts full.
class TokenBucket {
 public:
  using Time = std::chrono::steady_clock::time_point;
  TokenBucket(double burst, double rate_hz, Time now)
      : burst_(burst), rate_hz_(rate_hz), tokens_(burst), last_(now) {}
  /// Refills to `now`; whether a token is there (not taken).
  bool available(Time now);
  void take() { tokens_ -= 1.0; }
  /// Full again by `now` (an idle client's bucket can be forgotten).
  bool full_at(Time now) const;

 private:
  double burst_, rate_hz_, tokens_;
  Time last_;
};

class MarkLimiter {
 public:
  using Time = TokenBucket::Time;
  enum class Verdict { ok, client_rate, overall_rate };

  MarkLimiter(const MarkLimits& limits, Time now)
      : limits_(limits), overall_(limits.total_burst, limits.total_rate_hz, now) {}
  const MarkLimits& limits() const { return limits_; }
  /// May connection `client` add a mark at `now`? If so, its tokens are taken.
  Verdict admit(std::uint64_t client, Time now);
  std::size_t tracked_clients() const { return clients_.size(); }

 private:
  MarkLimits limits_;
  TokenBucket overall_;
  std::unordered_map<std::uint64_t, TokenBucket> clients_;
};

/// A mark let through: its text as the capture keeps it (bounded_mark_text, mark_log.hpp).
struct MarkAdmitted {
  std::string text;
  bool truncated = false;  ///< cut to kMaxMarkTextBytes
};

/// A mark refused: the error reply's text, and the status counter it counts in.
struct MarkRefused {
  enum class Counter { rate, budget };
  std::string error;
  Counter counter = Counter::rate;
};

/// The `mark` command's admission (nightskyctl(1) "mark"), before anything is written: a session
/// that holds its budget refuses first (taking no token), then the limiter's verdict; each
/// refusal counted. The daemon writes the admitted mark, logs it and replies.
class MarkDesk {
 public:
  using Time = MarkLimiter::Time;
  struct Counts {
    std::uint64_t refused_rate = 0;    ///< status socket.marks_refused_rate
    std::uint64_t refused_budget = 0;  ///< status socket.marks_refused_budget
  };

  MarkDesk(const MarkLimits& limits, Time now) : limiter_(limits, now) {}
  /// A mark from connection `client` at `now` with `text`, the session holding
  /// `marks_in_session` marks (resumed ones included).
  Expected<MarkAdmitted, MarkRefused> admit(std::uint64_t client, std::string_view text,
                                            std::uint64_t marks_in_session, Time now);
  const Counts& counts() const { return counts_; }
  const MarkLimits& limits() const { return limiter_.limits(); }

 private:
  MarkLimiter limiter_;
  Counts counts_;
};

}  // namespace nightsky
