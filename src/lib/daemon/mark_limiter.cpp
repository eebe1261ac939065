#include "nightsky/daemon/mark_limiter.hpp"

#include <algorithm>

#include <fmt/format.h>

#include "nightsky/pipeline/mark_log.hpp"

namespace nightsky {

bool TokenBucket::available(Time now) {
  if (now > last_) {
    const double dt = std::chrono::duration<double>(now - last_).count();
    tokens_ = std::min(burst_, tokens_ + dt * rate_hz_);
    last_ = now;
  }
  return tokens_ >= 1.0;
}

bool TokenBucket::full_at(Time now) const {
  const double dt = now > last_ ? std::chrono::duration<double>(now - last_).count() : 0.0;
  return tokens_ + dt * rate_hz_ >= burst_;
}

MarkLimiter::Verdict MarkLimiter::admit(std::uint64_t client, Time now) {
  if (clients_.size() > 256) {
    // Connections come and go: a bucket that is full again says nothing and is forgotten.
    std::erase_if(clients_, [&](const auto& kv) { return kv.second.full_at(now); });
  }
  auto it = clients_.find(client);
  if (it == clients_.end())
    it = clients_.emplace(client, TokenBucket(limits_.client_burst, limits_.client_rate_hz, now))
             .first;
  if (!it->second.available(now)) return Verdict::client_rate;
  if (!overall_.available(now)) return Verdict::overall_rate;
  it->second.take();
  overall_.take();
  return Verdict::ok;
}

Expected<MarkAdmitted, MarkRefused> MarkDesk::admit(std::uint64_t client, std::string_view text,
                                                    std::uint64_t marks_in_session, Time now) {
  const MarkLimits& lim = limiter_.limits();
  if (marks_in_session >= lim.per_session) {
    ++counts_.refused_budget;
    return Unexpected{MarkRefused{"mark refused: this session holds " +
                                      std::to_string(lim.per_session) +
                                      " marks, daemon.max_marks_per_session (nightskyctl(1))",
                                  MarkRefused::Counter::budget}};
  }
  switch (limiter_.admit(client, now)) {
    case MarkLimiter::Verdict::ok:
      break;
    case MarkLimiter::Verdict::client_rate:
      ++counts_.refused_rate;
      return Unexpected{MarkRefused{
          fmt::format("mark refused: more than {:g} marks at once or {:g} per second from this "
                      "connection (daemon.mark_burst, daemon.mark_rate_hz; nightskyctl(1))",
                      lim.client_burst, lim.client_rate_hz),
          MarkRefused::Counter::rate}};
    case MarkLimiter::Verdict::overall_rate:
      ++counts_.refused_rate;
      return Unexpected{MarkRefused{
          fmt::format("mark refused: more than {:g} marks at once or {:g} per second from all "
                      "clients (daemon.mark_total_burst, daemon.mark_total_rate_hz; "
                      "nightskyctl(1))",
                      lim.total_burst, lim.total_rate_hz),
          MarkRefused::Counter::rate}};
  }
  // Bounded before it reaches the capture: what is kept is what a replay will read.
  MarkAdmitted ok;
  ok.text = bounded_mark_text(text, &ok.truncated);
  return ok;
}

}  // namespace nightsky
