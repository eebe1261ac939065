#include "nightsky/daemon/mark_limiter.hpp"

#include <algorithm>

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

}  // namespace nightsky
