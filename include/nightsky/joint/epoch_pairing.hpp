// Pairing the accepted samples of several trackers into epochs (docs/method.md section 11): one
// sample of every tracker, their time tags within max_skew_s of each other. Streaming: each
// tracker's samples arrive in time order; a sample that can no longer pair (older than the newest
// head by more than the skew: that tracker's later samples are later still) is dropped and counted.
// Memory: the samples waiting for the slowest tracker, no more.
#pragma once

#include "nightsky/joint/layer.hpp"

#include <cstdint>
#include <deque>
#include <functional>
#include <span>
#include <vector>

#include "nightsky/core/linalg.hpp"
#include "nightsky/core/time.hpp"

namespace nightsky {

class EpochPairer {
 public:
  using EpochSink = std::function<void(std::span<const Mat3> M, std::span<const UtcNs> t)>;

  EpochPairer(std::size_t trackers, double max_skew_s, EpochSink sink);

  /// Tracker k's next accepted sample (time tags non-decreasing per tracker).
  void add(std::size_t k, UtcNs t, const Mat3& M_body_itrs);

  std::uint64_t epochs() const { return epochs_; }
  /// Samples of tracker k that found no partner (so far; those still queued are not counted).
  std::uint64_t unpaired(std::size_t k) const { return unpaired_[k]; }
  std::size_t queued(std::size_t k) const { return queues_[k].size(); }
  /// The samples still queued at the end are unpaired: counts them.
  void finish();

 private:
  struct Sample {
    UtcNs t;
    Mat3 M;
  };
  void drain();

  std::int64_t max_skew_ns_;
  EpochSink sink_;
  std::vector<std::deque<Sample>> queues_;
  std::vector<std::uint64_t> unpaired_;
  std::uint64_t epochs_ = 0;
  std::vector<Mat3> M_;
  std::vector<UtcNs> t_;
};

}  // namespace nightsky
