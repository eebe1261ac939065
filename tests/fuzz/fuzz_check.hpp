#pragma once
// The fuzz targets' one way to report a broken invariant: a line naming the target and the
// invariant, then a trap, which libFuzzer reports as a crash and keeps the input for.
#include <cstdio>

#ifndef NIGHTSKY_FUZZ_TARGET
#error "define NIGHTSKY_FUZZ_TARGET (the target's name) before including fuzz_check.hpp"
#endif

namespace nightsky::fuzz {

inline void check(bool ok, const char* what) {
  if (!ok) {
    std::fprintf(stderr, NIGHTSKY_FUZZ_TARGET ": invariant broken: %s\n", what);
    __builtin_trap();
  }
}

}  // namespace nightsky::fuzz
