#!/usr/bin/env bash
# Regenerates the committed expected figures of the replay tests (tests/data/*.expected.json)
# after an intended change of the estimator: the diff is what a reviewer reads.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD="${1:-build}"
"$BUILD/nightsky-replay" --json tests/data/night-faults.cap > tests/data/night-faults.expected.json
git --no-pager diff --stat tests/data || true
