#include "nightsky/estimator/allan.hpp"

#include <cassert>
#include <cmath>

#include "nightsky/core/units.hpp"

namespace nightsky {

AllanAccumulator::AllanAccumulator(double tau0_s) : tau0_s_(tau0_s) {
  assert(tau0_s > 0.0 && std::isfinite(tau0_s));
}

void AllanAccumulator::add(const Vec3& e_rad) {
  assert(e_rad.allFinite());
  ++n_;
  complete_block(0, e_rad);  // a single sample is a complete block of level 0
}

void AllanAccumulator::complete_block(std::size_t k, const Vec3& block_sum) {
  // Level k holds at most one complete block waiting for its partner (`carry`); the pair forms
  // one block of level k+1, so level k+1 only exists once a block of 2^(k+1) samples completed.
  Vec3 sum = block_sum;
  for (;; ++k) {
    if (k == levels_.size()) levels_.emplace_back();
    Level& level = levels_[k];
    // Scaling by 2^-k is exact: the mean carries no rounding beyond that of the sum.
    const Vec3 mean = sum * std::ldexp(1.0, -static_cast<int>(k));
    if (level.has_prev) {
      const Vec3 d = mean - level.prev_mean;
      level.sum_sq_diff += d.cwiseProduct(d);
      ++level.differences;
    }
    level.prev_mean = mean;
    level.has_prev = true;
    if (!level.has_carry) {
      level.carry = sum;
      level.has_carry = true;
      return;
    }
    sum += level.carry;
    level.has_carry = false;
  }
}

void AllanAccumulator::shift(const Vec3& delta_rad) {
  assert(delta_rad.allFinite());
  for (std::size_t k = 0; k < levels_.size(); ++k) {
    Level& level = levels_[k];
    if (level.has_carry) level.carry += delta_rad * std::ldexp(1.0, static_cast<int>(k));
    if (level.has_prev) level.prev_mean += delta_rad;
  }
}

void AllanAccumulator::break_continuity() {
  for (Level& level : levels_) {
    level.has_carry = false;
    level.has_prev = false;
  }
}

AllanResult AllanAccumulator::result() const {
  AllanResult r;
  for (std::size_t k = 0; k < levels_.size(); ++k) {
    const Level& level = levels_[k];
    if (level.differences < kMinDifferences) continue;
    r.tau_s.push_back(tau0_s_ * std::ldexp(1.0, static_cast<int>(k)));
    r.differences.push_back(level.differences);
    const double twice_d = 2.0 * static_cast<double>(level.differences);
    for (int a = 0; a < 3; ++a)
      r.adev_arcsec[static_cast<std::size_t>(a)].push_back(
          rad_to_arcsec(std::sqrt(level.sum_sq_diff[a] / twice_d)));
  }
  return r;
}

}  // namespace nightsky
