#!/bin/bash
# The Debian package's life on a machine, with the real dpkg and the package's real maintainer
# scripts: install -> enable an instance -> upgrade (a second version) -> remove -> purge, and
# the files each step leaves (docs: README.md "On a roof", cmake/debian/).
#
# Where: a copy-on-write view of this machine (overlayfs over /, the changes in a tmpfs) in a
# private mount namespace, entered with chroot. The package's Depends are this machine's
# installed packages; nothing of it reaches the machine, and everything goes when the namespace's
# last process exits (even on a crash). Root is needed (mounts, chroot); skipped otherwise.
#
# systemd is not PID 1 here, so no unit really starts. The scripts are made to believe it runs
# (/run/systemd/system exists in the view, as on a booted system). deb-systemd-invoke is the
# real one behind a wrapper that records each call; so is systemctl, which answers the unit-file
# questions (is-enabled, enable) offline, from the files, and for the manager's verbs
# (daemon-reload, start, stop, restart; there is no manager to ask) only records the call and
# succeeds, and is-active says inactive. The test checks what was asked (restart on upgrade, stop
# on remove, daemon-reload), not that a daemon restarted.
#
# usage: lifecycle_test.sh CPACK BUILD_DIR VERSION
set -euo pipefail

skip() {
  echo "SKIP: $*"
  exit 77
}

if [[ -z "${NIGHTSKY_LIFECYCLE_SCRATCH:-}" ]]; then
  cpack=$1 build=$2 version=$3
  [[ $(id -u) -eq 0 ]] || skip "needs root (mounts and chroot)"
  for tool in unshare chroot mount dpkg dpkg-deb; do
    command -v "$tool" >/dev/null || skip "$tool not installed"
  done
  scratch=$(mktemp -d /tmp/nightsky-lifecycle.XXXXXXXX)
  trap 'rm -rf "$scratch"' EXIT
  # The two packages: this build's version, and a later one to upgrade to.
  for v in 1 2; do
    args=()
    [[ $v == 2 ]] && args=(-R "${version}+lifecycle2")
    if ! "$cpack" -G DEB --config "$build/CPackConfig.cmake" -B "$scratch/v$v" "${args[@]}" \
      >"$scratch/cpack$v.log" 2>&1; then
      cat "$scratch/cpack$v.log"
      exit 1
    fi
  done
  set +e
  NIGHTSKY_LIFECYCLE_SCRATCH=$scratch unshare --mount --propagation private "$0" "$@"
  rc=$?
  set -e
  exit $rc
fi

# ---- In the private mount namespace.
version=$3
scratch=$NIGHTSKY_LIFECYCLE_SCRATCH
v1=$(ls "$scratch"/v1/nightsky_*.deb)
v2=$(ls "$scratch"/v2/nightsky_*.deb)
ov=$scratch/ov
mkdir -p "$ov"
mount -t tmpfs -o size=2g tmpfs "$ov"
mkdir "$ov/upper" "$ov/work" "$ov/root"
mount -t overlay overlay -o "lowerdir=/,upperdir=$ov/upper,workdir=$ov/work" "$ov/root" ||
  skip "no overlayfs here"
R=$ov/root
mount --bind /dev "$R/dev"
mount -t proc proc "$R/proc"
mount -t tmpfs tmpfs "$R/run"
mount -t tmpfs tmpfs "$R/tmp"
mkdir -p "$R/run/systemd/system"
cp "$v1" "$R/tmp/v1.deb"
cp "$v2" "$R/tmp/v2.deb"
# man-db's trigger would rebuild the whole index at each step: off in the view. A machine's
# policy-rc.d (containers and build hosts have one that forbids every start and stop, which
# deb-systemd-invoke obeys) goes too: the view is the ordinary machine the package is for.
rm -f "$R/var/lib/man-db/auto-update" "$R/usr/sbin/policy-rc.d"

# Recording wrappers around the real programs.
calls=/var/log/nightsky-lifecycle-calls
for prog in /usr/bin/systemctl /usr/bin/deb-systemd-invoke; do
  mv "$R$prog" "$R$prog.real"
  cat >"$R$prog" <<EOF
#!/bin/sh
echo "${prog##*/} \$*" >>$calls
EOF
  if [[ $prog == */systemctl ]]; then
    cat >>"$R$prog" <<'WRAPPER'
for arg in "$@"; do
  case $arg in
    daemon-reload | start | stop | restart | try-restart | reload) exit 0 ;;
    is-active) exit 3 ;;
  esac
done
SYSTEMD_OFFLINE=1 exec /usr/bin/systemctl.real "$@"
WRAPPER
  else
    echo "exec $prog.real \"\$@\"" >>"$R$prog"
  fi
  chmod 755 "$R$prog"
done

in_root() { chroot "$R" "$@"; }
failures=0
check() {  # check DESCRIPTION COMMAND...
  local what=$1
  shift
  if "$@"; then
    echo "ok   $what"
  else
    echo "FAIL $what"
    failures=$((failures + 1))
  fi
}
calls_were() { cat "$R$calls" 2>/dev/null || true; }
called() { calls_were | grep -qxF -- "$1"; }
not_called() { ! calls_were | grep -qF -- "$1"; }
status_is() { [[ "$(in_root dpkg-query -W -f='${Status} ${Version}' nightsky 2>/dev/null)" == "$1" ]]; }
step() {
  echo "== $*"
  : >"$R$calls"
}
link=/etc/systemd/system/multi-user.target.wants/nightsky@ttyUSB0.service
unit=/lib/systemd/system/nightsky@.service
dangling_before=$(in_root find /etc -xtype l | sort)

step "install $version"
in_root dpkg -i /tmp/v1.deb
check "installed, version $version" status_is "install ok installed $version"
check "nightskyd in /usr/sbin" test -x "$R/usr/sbin/nightskyd"
check "no nightskyd in /usr/bin" test ! -e "$R/usr/bin/nightskyd"
check "the packaged nightskyd runs" \
  test "$(in_root /usr/sbin/nightskyd --version)" = "nightskyd $version"
check "the unit in Debian's unit directory, starting /usr/sbin/nightskyd" \
  grep -q '^ExecStart=/usr/sbin/nightskyd ' "$R$unit"
check "the configuration" test -f "$R/etc/nightsky/nightsky.toml"
check "the dashboard and the rules" \
  test -f "$R/usr/share/nightsky/grafana/nightsky.json" -a \
  -f "$R/usr/share/nightsky/prometheus/nightsky.rules.yml"
check "changelog and copyright" \
  test -f "$R/usr/share/doc/nightsky/changelog.gz" -a -f "$R/usr/share/doc/nightsky/copyright"
check "the nightsky system user, home /var/lib/nightsky" \
  test "$(in_root getent passwd nightsky | cut -d: -f6)" = /var/lib/nightsky
check "systemd reloaded" called "systemctl --system daemon-reload"
check "nothing started (the package enables no instance)" not_called "start"

step "enable nightsky@ttyUSB0, an instance nightsky@ttyUSB1 running without being enabled"
in_root systemctl enable nightsky@ttyUSB0.service
check "enabled: $link -> $unit" test "$(readlink "$R$link")" = "$unit"
# What RuntimeDirectory=nightsky/%i leaves while an instance runs.
mkdir -p "$R/run/nightsky/ttyUSB1"
echo "# edited by the lifecycle test" >>"$R/etc/nightsky/nightsky.toml"

step "upgrade to ${version}+lifecycle2"
in_root dpkg -i /tmp/v2.deb
check "installed, version ${version}+lifecycle2" \
  status_is "install ok installed ${version}+lifecycle2"
check "still enabled" test "$(readlink "$R$link")" = "$unit"
check "the edited configuration kept" \
  grep -qxF "# edited by the lifecycle test" "$R/etc/nightsky/nightsky.toml"
check "no instance stopped by the upgrade" not_called "stop"
check "both instances restarted after the upgrade" \
  called "deb-systemd-invoke restart nightsky@ttyUSB0.service nightsky@ttyUSB1.service"
# deb-systemd-invoke restarts what is enabled or active; only the manager knows what is active.
check "systemctl asked to restart the enabled one" \
  called "systemctl --quiet --system restart nightsky@ttyUSB0.service"
check "systemd reloaded" called "systemctl --system daemon-reload"

step "remove"
in_root dpkg -r nightsky
check "removed, configuration files kept" status_is "deinstall ok config-files ${version}+lifecycle2"
check "the instances stopped" \
  called "deb-systemd-invoke stop nightsky@ttyUSB0.service nightsky@ttyUSB1.service"
check "systemctl asked to stop them" \
  called "systemctl stop nightsky@ttyUSB0.service nightsky@ttyUSB1.service"
check "systemd reloaded" called "systemctl --system daemon-reload"
check "programs and unit gone" test ! -e "$R/usr/sbin/nightskyd" -a ! -e "$R$unit"
check "the configuration kept" test -f "$R/etc/nightsky/nightsky.toml"
check "the enablement kept until purge (as deb-systemd-helper does)" test -L "$R$link"
rmdir "$R/run/nightsky/ttyUSB1"  # systemd removes it when the instance stops

step "purge"
in_root dpkg -P nightsky
check "purged" test -z "$(in_root dpkg-query -W -f='${Status}' nightsky 2>/dev/null | grep -v '^unknown ok not-installed$' || true)"
check "the enablement link gone" test ! -e "$R$link" -a ! -L "$R$link"
check "nothing of nightsky under /etc/systemd" \
  test -z "$(in_root find /etc/systemd -name '*nightsky*')"
check "no deb-systemd-helper state left" \
  test -z "$(in_root find /var/lib/systemd -name '*nightsky*')"
check "the configuration gone" test ! -e "$R/etc/nightsky"
check "no new dangling link under /etc" \
  test "$(in_root find /etc -xtype l | sort)" = "$dangling_before"
check "the nightsky user kept (by design: it owns the captures in /var/lib/nightsky)" \
  in_root getent passwd nightsky

if ((failures)); then
  echo "$failures checks failed"
  exit 1
fi
echo "all checks passed"
