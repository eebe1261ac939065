// A FIFO over one growing array (push at the back, pop at the front, index from the front):
// what the estimator keeps of its rolling window. Unlike std::deque it allocates only when it
// grows past its largest size so far, never while a steady window slides (a deque frees and
// allocates a block every few samples), and its elements stay in one array.
#pragma once

#include "nightsky/core/layer.hpp"

#include <cassert>
#include <cstddef>
#include <vector>

namespace nightsky {

template <class T>
class Ring {
 public:
  bool empty() const noexcept { return size_ == 0; }
  std::size_t size() const noexcept { return size_; }

  const T& operator[](std::size_t i) const noexcept {
    assert(i < size_);
    return buf_[wrap(head_ + i)];
  }
  const T& front() const noexcept { return (*this)[0]; }
  const T& back() const noexcept { return (*this)[size_ - 1]; }

  void push_back(const T& v) {
    if (size_ == buf_.size()) grow();
    buf_[wrap(head_ + size_)] = v;
    ++size_;
  }
  void pop_front() noexcept {
    assert(size_ > 0);
    head_ = wrap(head_ + 1);
    --size_;
  }

 private:
  std::size_t wrap(std::size_t i) const noexcept { return i >= buf_.size() ? i - buf_.size() : i; }
  void grow() {
    // By half again (a window of n samples ends in at most 1.5 n slots).
    std::vector<T> b(buf_.size() < 16 ? 16 : buf_.size() + buf_.size() / 2);
    for (std::size_t i = 0; i < size_; ++i) b[i] = (*this)[i];
    buf_.swap(b);
    head_ = 0;
  }

  std::vector<T> buf_;
  std::size_t head_ = 0;
  std::size_t size_ = 0;
};

}  // namespace nightsky
