#!/usr/bin/env bash
# Installs what is missing, builds, and passes every test.
#
#   ./tools/run-tests.sh         the formatting check, the normal build (warnings as errors) and
#                                every test: the README's test command
#   ./tools/run-tests.sh --all   the same, then the benchmark programs (built, each started once),
#                                the sanitizer build (ASan + UBSan: every test again, but the
#                                Debian-package ones) and the libFuzzer targets for a bounded time
#                                each (clang): what CI runs (.ci/run)
#
# The test builds carry line tables only (-g1: a sanitizer report or a backtrace still names the
# file and line), which saves about a third of the compile time of full debug information;
# `cmake -S . -B build` without these flags gives the usual RelWithDebInfo build.
set -euo pipefail
cd "$(dirname "$0")/.."

all=0
for arg in "$@"; do
  case "$arg" in
  --all) all=1 ;;
  -h | --help)
    sed -n '2,13p' "$0" | sed 's/^# \{0,1\}//'
    exit 0
    ;;
  *)
    echo "run-tests.sh: unknown argument '$arg' (try --help)" >&2
    exit 64
    ;;
  esac
done

./tools/install-deps.sh
JOBS="$(nproc)"
FLAGS=(-DCMAKE_BUILD_TYPE=RelWithDebInfo
  "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O2 -g1 -DNDEBUG"
  "-DCMAKE_C_FLAGS_RELWITHDEBINFO=-O2 -g1 -DNDEBUG")
stamp() { echo "== $1 ($(date -u +%H:%M:%S), ${SECONDS} s so far)"; }

stamp "formatting (.clang-format)"
./tools/check-format.sh

stamp "build (warnings are errors)"
cmake -S . -B build -G Ninja "${FLAGS[@]}" -DNIGHTSKY_WERROR=ON >/dev/null
cmake --build build -j"$JOBS"
# Twice the cores' slots: most end-to-end tests wait on a pty or a daemon at 10-20 Hz and leave
# the cores idle; the tests that compute flat out take two slots each (PROCESSORS 2 in
# tests/CMakeLists.txt), the timing-sensitive ones run alone (RUN_SERIAL); docs/performance.md
# (the test command and the build).
SLOTS=$((2 * JOBS))
stamp "tests"
ctest --test-dir build --output-on-failure -j"$SLOTS"

if [[ "$all" == 1 ]]; then
  stamp "benchmark programs (built and started once, so that they keep building)"
  cmake --build build -j"$JOBS" --target nightsky-benchmarks
  for b in build/bench/nightsky-bench*; do
    "$b" --help >/dev/null
  done

  stamp "sanitizer build (ASan + UBSan)"
  # Optimised (-O2) so that the maths tests stay quick; every test (the programs the end-to-end
  # tests run are the sanitized ones of this build) runs again under the sanitizers, but the
  # Debian-package tests: a package is only ever made from the normal build, whose run above
  # checked it.
  cmake -S . -B build-asan -G Ninja "${FLAGS[@]}" -DNIGHTSKY_SANITIZE=ON \
    -DNIGHTSKY_BUILD_BENCHMARKS=OFF >/dev/null
  cmake --build build-asan -j"$JOBS"
  stamp "every test under sanitizers"
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    ctest --test-dir build-asan --output-on-failure -j"$SLOTS" -E '^(Package\.|package_lifecycle$)'

  stamp "fuzzing the capture parser, the stats document, the control parser, the config (bounded)"
  cmake -S . -B build-fuzz -G Ninja -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
    -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -gline-tables-only -DNDEBUG" \
    "-DCMAKE_C_FLAGS_RELWITHDEBINFO=-O1 -gline-tables-only -DNDEBUG" \
    -DNIGHTSKY_FUZZ=ON -DNIGHTSKY_BUILD_TESTS=OFF -DNIGHTSKY_BUILD_BENCHMARKS=OFF >/dev/null
  cmake --build build-fuzz -j"$JOBS" --target fuzz_capture fuzz_stats fuzz_control fuzz_config
  # One fuzzer a core (each is single-threaded): the capture target's 60 s beside the other three's
  # 20 s each, so every fuzzer gets the whole core it had when they ran one after another.
  ctest --test-dir build-fuzz --output-on-failure -j"$JOBS"
fi
stamp "passed"
