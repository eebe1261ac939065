#include "nightsky/joint/epoch_pairing.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>

namespace nightsky {

EpochPairer::EpochPairer(std::size_t trackers, double max_skew_s, EpochSink sink)
    : max_skew_ns_(static_cast<std::int64_t>(std::llround(max_skew_s * 1e9))),
      sink_(std::move(sink)),
      queues_(trackers),
      unpaired_(trackers, 0),
      M_(trackers),
      t_(trackers) {
  assert(trackers >= 2 && max_skew_s >= 0.0);
}

void EpochPairer::add(std::size_t k, UtcNs t, const Mat3& M) {
  queues_[k].push_back({t, M});
  drain();
}

void EpochPairer::drain() {
  for (;;) {
    for (const auto& q : queues_)
      if (q.empty()) return;
    std::int64_t newest = queues_[0].front().t.ns;
    for (const auto& q : queues_) newest = std::max(newest, q.front().t.ns);
    bool dropped = false;
    for (std::size_t k = 0; k < queues_.size(); ++k) {
      if (queues_[k].front().t.ns < newest - max_skew_ns_) {
        queues_[k].pop_front();
        ++unpaired_[k];
        dropped = true;
      }
    }
    if (dropped) continue;  // the heads changed: look again
    for (std::size_t k = 0; k < queues_.size(); ++k) {
      M_[k] = queues_[k].front().M;
      t_[k] = queues_[k].front().t;
      queues_[k].pop_front();
    }
    ++epochs_;
    sink_(M_, t_);
  }
}

void EpochPairer::finish() {
  for (std::size_t k = 0; k < queues_.size(); ++k) {
    unpaired_[k] += queues_[k].size();
    queues_[k].clear();
  }
}

}  // namespace nightsky
