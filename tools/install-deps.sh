#!/usr/bin/env bash
# Installs every Debian 12 package nightsky needs to build, test, run and package (scdoc for the
# man pages; dpkg-dev, whose dpkg-shlibdeps with file computes the package's Depends; groff-base
# and man-db to check that the man pages render; python3-prometheus-client, whose exposition-format
# parser reads the daemon's Prometheus textfile in tests/e2e/prometheus_export_test.cpp; lintian,
# which tests/e2e/package_test.cpp runs on the package; prometheus, for its promtool, which checks
# prometheus/nightsky.rules.yml in tests/package/monitoring_check.py; init-system-helpers, whose
# deb-systemd-helper and deb-systemd-invoke the maintainer scripts call in
# tests/package/lifecycle_test.sh; faketime, whose libfaketime steps the daemon's wall clock with
# the monotonic clock left alone in tests/e2e/daemon_clock_step_test.cpp).
# Idempotent: packages already present are left alone. Needs root (or sudo).
set -euo pipefail

PACKAGES=(
  build-essential cmake ninja-build pkg-config git
  libeigen3-dev liberfa-dev libserialport-dev libspdlog-dev libfmt-dev
  nlohmann-json3-dev libcli11-dev libtomlplusplus-dev libzstd-dev libsystemd-dev pps-tools
  libgtest-dev libgmock-dev libbenchmark-dev
  clang libclang-rt-14-dev clang-format
  systemd chromium
  scdoc dpkg-dev file groff-base man-db
  python3-prometheus-client
  lintian prometheus init-system-helpers
  faketime
)

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if ((${#missing[@]})); then
  SUDO=""
  if [[ $(id -u) -ne 0 ]]; then SUDO="sudo"; fi
  echo "install-deps: installing ${missing[*]}" >&2
  $SUDO env DEBIAN_FRONTEND=noninteractive apt-get update -q
  $SUDO env DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends "${missing[@]}"
fi
