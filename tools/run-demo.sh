#!/usr/bin/env bash
# The main job on its embedded default: a simulated ST-16RT2 night (10 h at 2 Hz, with the faults
# a real link shows), recorded as a capture and replayed through the measurement, printing the
# accuracy figures. Installs what is missing and builds first.
set -euo pipefail
cd "$(dirname "$0")/.."
./tools/install-deps.sh
# Release (-O3), without -Werror: that belongs to the test build (tools/run-tests.sh), which may
# have left it on in the same build directory.
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -DNIGHTSKY_WERROR=OFF >/dev/null
cmake --build build -j"$(nproc)"
mkdir -p build/demo
./build/nightsky-sim capture -o build/demo/night.cap --duration-s 36000 --rate-hz 2 \
  --outliers 0.002 --invalid 0.005 --crc 0.002 --timeouts 0.002 --nacks 0.001 --junk 0.01 \
  --max-chunk 40 --telemetry --seed 2026
./build/nightsky-replay build/demo/night.cap "$@"
if [[ -x build/nightsky-report ]]; then
  ./build/nightsky-report build/demo/night.cap -o build/demo/report.html
  echo "morning report: build/demo/report.html"
fi
