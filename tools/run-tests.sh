#!/usr/bin/env bash
# Installs what is missing, builds, and passes every test: the formatting check, the normal build
# (warnings as errors), the sanitizer build (ASan + UBSan: every unit, component, replay and
# end-to-end test again), and the libFuzzer targets for a bounded time each (clang).
set -euo pipefail
cd "$(dirname "$0")/.."
./tools/install-deps.sh
JOBS="$(nproc)"

echo "== formatting (.clang-format)"
./tools/check-format.sh

echo "== build (warnings are errors)"
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DNIGHTSKY_WERROR=ON >/dev/null
cmake --build build -j"$JOBS"
echo "== tests"
ctest --test-dir build --output-on-failure -j"$JOBS"

echo "== sanitizer build (ASan + UBSan)"
# Optimised (-O2) so that the maths tests stay quick; every test (the programs the end-to-end
# tests run are the sanitized ones of this build) runs again under the sanitizers.
cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DNIGHTSKY_SANITIZE=ON \
  -DNIGHTSKY_BUILD_BENCHMARKS=OFF >/dev/null
cmake --build build-asan -j"$JOBS"
echo "== every test under sanitizers"
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --test-dir build-asan --output-on-failure -j"$JOBS"

if [[ -f tests/fuzz/CMakeLists.txt ]]; then
  echo "== fuzzing the capture parser, the stats document, the control parser, the config (bounded)"
  cmake -S . -B build-fuzz -G Ninja -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
    -DNIGHTSKY_FUZZ=ON -DNIGHTSKY_BUILD_TESTS=OFF -DNIGHTSKY_BUILD_BENCHMARKS=OFF >/dev/null
  cmake --build build-fuzz -j"$JOBS" --target fuzz_capture fuzz_stats fuzz_control fuzz_config
  ctest --test-dir build-fuzz --output-on-failure
fi
