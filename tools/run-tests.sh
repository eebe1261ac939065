#!/usr/bin/env bash
# Installs what is missing, builds, and passes every test: the normal build (warnings as errors),
# the sanitizer build (ASan + UBSan), and the libFuzzer target for a bounded time (clang).
set -euo pipefail
cd "$(dirname "$0")/.."
./tools/install-deps.sh
JOBS="$(nproc)"

echo "== build (warnings are errors)"
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DNIGHTSKY_WERROR=ON >/dev/null
cmake --build build -j"$JOBS"
echo "== tests"
ctest --test-dir build --output-on-failure -j"$JOBS"

echo "== sanitizer build (ASan + UBSan)"
# Optimised (-O2) so that the maths tests stay quick; tiers 1-3 (every unit, component and replay
# test) run under the sanitizers. The end-to-end tests (real binaries, real time) run above.
cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DNIGHTSKY_SANITIZE=ON \
  -DNIGHTSKY_BUILD_BENCHMARKS=OFF >/dev/null
cmake --build build-asan -j"$JOBS" --target nightsky_unit_tests
echo "== unit, component and replay tests under sanitizers"
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ./build-asan/tests/nightsky_unit_tests --gtest_brief=1

if [[ -f tests/fuzz/CMakeLists.txt ]]; then
  echo "== fuzzing the capture parser and decoder (bounded)"
  cmake -S . -B build-fuzz -G Ninja -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
    -DNIGHTSKY_FUZZ=ON -DNIGHTSKY_BUILD_TESTS=OFF -DNIGHTSKY_BUILD_BENCHMARKS=OFF >/dev/null
  cmake --build build-fuzz -j"$JOBS" --target fuzz_capture
  ctest --test-dir build-fuzz --output-on-failure
fi
