#!/usr/bin/env bash
# Builds the .deb of this build with `cpack -G DEB` into a temporary directory and checks:
#  1. dpkg-deb -c: exactly the files `cmake --install --prefix /usr` puts (the templates in
#     /etc/respgate), and every path the Deploying steps name;
#  2. dpkg-deb -I: Depends has the shared libraries' packages (dpkg-shlibdeps) and what the
#     maintainer scripts and respgate-site-pki run; conffiles are exactly the two templates;
#  3. no maintainer script enables, starts, restarts or unmasks a unit;
#  4. as root only, in a throwaway root (DPKG_ROOT): the extracted tools run (--help), postinst
#     configure makes the user, the groups and /var/lib/respgate/sessions (owner, mode), and
#     postrm purge keeps the sessions and drops the units' enablement links.
# Not tested: dpkg -i on this machine (it would add a user and units to the host), systemd or
# udev reloading (guarded by /run/systemd/system and /run/udev, and skipped under DPKG_ROOT),
# and prerm's stopping of running units.
set -uo pipefail

while [ $# -gt 0 ]; do
  case "$1" in
    --cpack) cpack_bin=$2; shift 2 ;;
    --cmake) cmake_bin=$2; shift 2 ;;
    --build) build=$2; shift 2 ;;
    --source) source_dir=$2; shift 2 ;;
    --libdir) libdir=$2; shift 2 ;;
    *) echo "unknown argument $1" >&2; exit 2 ;;
  esac
done
# The tools run here start no DDS (--help); should one ever, it stays on loopback.
export CYCLONEDDS_URI="file://$source_dir/config/cyclonedds-loopback.xml"

failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }
ok() { echo "ok:   $*"; }
finish() {
  [ "$failures" -eq 0 ] && echo "deb: all checks passed" || echo "deb: $failures check(s) failed"
  [ "$failures" -eq 0 ]
  exit
}

work=$(mktemp -d "${TMPDIR:-/tmp}/respgate-deb.XXXXXX")
trap 'rm -rf "$work"' EXIT

# --- 1. the files ---------------------------------------------------------------------------
if ! "$cpack_bin" -G DEB --config "$build/CPackConfig.cmake" -B "$work/out" >"$work/cpack.log" 2>&1; then
  sed 's/^/   /' "$work/cpack.log"
  fail "cpack -G DEB failed"
  finish
fi
deb=$(ls "$work"/out/*.deb 2>/dev/null | head -1)
[ -n "$deb" ] || { fail "cpack made no .deb: $(ls "$work/out")"; finish; }
ok "cpack -G DEB made $(basename "$deb")"

dpkg-deb -c "$deb" | awk '$1 !~ /^d/ {print $6}' | sed 's|^\./|/|' | sort >"$work/packaged"
DESTDIR="$work/installed" "$cmake_bin" --install "$build" --prefix /usr >"$work/install.log" 2>&1 ||
  fail "cmake --install --prefix /usr failed: $(cat "$work/install.log")"
(cd "$work/installed" && find . \( -type f -o -type l \) | sed 's|^\.||' | sort) >"$work/expected"
if diff -u "$work/expected" "$work/packaged" >"$work/files.diff"; then
  ok "the .deb holds exactly the $(wc -l <"$work/expected") files cmake --install --prefix /usr puts"
else
  fail "the .deb's files differ from cmake --install's (- missing from the .deb, + only in it):"
  sed -n '3,$p' "$work/files.diff" | grep '^[-+]' | sed 's/^/   /'
fi
named=(/usr/bin/respgated /usr/bin/respgatectl /usr/bin/respgate-linac /usr/bin/respgate-calibrate
  /usr/bin/respgate-site-pki /etc/respgate/respgated.toml /etc/respgate/cyclonedds.xml
  /usr/lib/systemd/system/respgated.service /usr/lib/systemd/system/respgate-linac.service
  /usr/lib/sysusers.d/respgate.conf /usr/lib/tmpfiles.d/respgate.conf /usr/lib/udev/rules.d/60-respgate-camera.rules
  /usr/share/respgate/idl/respgate.idl /usr/share/respgate/idl/respgate-qos.xml /usr/include/respgate/respgate.h
  "/usr/$libdir/librespgate_wire.a" "/usr/$libdir/cmake/respgate/respgateConfig.cmake"
  /usr/share/man/man8/respgated.8.gz /usr/share/man/man8/respgate-linac.8.gz /usr/share/man/man1/respgatectl.1.gz
  /usr/share/man/man1/respgate-calibrate.1.gz)
missing=""
for path in "${named[@]}"; do grep -q -x -F "$path" "$work/packaged" || missing="$missing $path"; done
[ -z "$missing" ] && ok "all ${#named[@]} paths the Deploying steps and docs name are in it" \
  || fail "missing from the .deb:$missing"

# --- 2. control: Depends, conffiles -----------------------------------------------------------
depends=$(dpkg-deb -f "$deb" Depends)
missing=""
for package in libc6 libstdc++6 libddsc0debian libusb-1.0-0 libsystemd0 systemd openssl; do
  echo "$depends" | tr ',' '\n' | sed 's/^ *//; s/ .*//' | grep -q -x -F "$package" || missing="$missing $package"
done
[ -z "$missing" ] && ok "Depends: $depends" || fail "Depends lacks$missing: $depends"
dpkg-deb -I "$deb" conffiles >"$work/conffiles" 2>&1
if diff <(printf '%s\n' /etc/respgate/respgated.toml /etc/respgate/cyclonedds.xml) <(sort -r "$work/conffiles") >/dev/null; then
  ok "conffiles: the two site templates ($(tr '\n' ' ' <"$work/conffiles"))"
else
  fail "conffiles are not exactly /etc/respgate/respgated.toml and cyclonedds.xml: $(cat "$work/conffiles")"
fi

# --- 3. the maintainer scripts enable and start nothing --------------------------------------------
dpkg-deb -e "$deb" "$work/control"
scripts=$(cd "$work/control" && ls preinst postinst prerm postrm 2>/dev/null | tr '\n' ' ')
[ -n "$scripts" ] && ok "maintainer scripts: $scripts" || fail "no maintainer scripts in the .deb"
starts='(systemctl|deb-systemd-helper|deb-systemd-invoke)[^#]*[[:space:]](enable|start|restart|try-restart|reload-or-restart|try-reload-or-restart|preset|unmask|isolate)([[:space:]]|$)|invoke-rc\.d|update-rc\.d|(^|[[:space:];&|])service[[:space:]]'
for script in $scripts; do
  found=$(grep -v -E '^[[:space:]]*#' "$work/control/$script" | grep -E "$starts")
  [ -z "$found" ] && ok "$script enables and starts nothing" || fail "$script enables or starts a unit: $found"
  [ -x "$work/control/$script" ] || fail "$script is not executable"
done

# --- 4. extracted into a throwaway root --------------------------------------------------------
if [ "$(id -u)" -ne 0 ]; then
  echo "SKIP: not root: the tools from the extracted .deb and postinst/postrm under DPKG_ROOT are not run"
  finish
fi
root=$work/root
dpkg-deb -x "$deb" "$root"
for tool in respgated respgatectl respgate-linac respgate-calibrate; do
  "$root/usr/bin/$tool" --help >/dev/null 2>&1 && ok "/usr/bin/$tool from the .deb runs (--help)" \
    || fail "/usr/bin/$tool from the .deb fails --help"
done
# postinst as dpkg runs it on a first install, into the throwaway root only (DPKG_ROOT).
if DPKG_ROOT=$root sh "$work/control/postinst" configure "" >"$work/postinst.log" 2>&1; then
  ok "postinst configure (DPKG_ROOT) succeeded"
else
  fail "postinst configure failed: $(cat "$work/postinst.log")"
fi
uid=$(awk -F: '$1 == "respgate" {print $3}' "$root/etc/passwd" 2>/dev/null)
shell=$(awk -F: '$1 == "respgate" {print $7}' "$root/etc/passwd" 2>/dev/null)
[ -n "$uid" ] && [ "$uid" -lt 1000 ] && case "$shell" in */nologin) true ;; *) false ;; esac &&
  ok "the system user respgate (uid $uid, shell $shell)" || fail "no system user respgate with nologin: $(cat "$root/etc/passwd" 2>&1)"
grep -q '^respgate-camera:' "$root/etc/group" 2>/dev/null && ok "the group respgate-camera" || fail "no group respgate-camera"
for dir in /var/lib/respgate /var/lib/respgate/sessions; do
  have=$(stat -c '%a %u' "$root$dir" 2>/dev/null)
  [ "$have" = "750 $uid" ] && ok "$dir: mode 750, owner respgate" || fail "$dir: '$have', expected '750 $uid'"
done
[ -z "$(find "$root/etc/systemd" -name '*.service' 2>/dev/null)" ] && ok "postinst enabled no unit" \
  || fail "postinst enabled units: $(find "$root/etc/systemd" -name '*.service')"
# A site had enabled the units and recorded a session; then the package is purged.
mkdir -p "$root/etc/systemd/system/multi-user.target.wants"
for unit in respgated.service respgate-linac.service; do
  ln -s "/usr/lib/systemd/system/$unit" "$root/etc/systemd/system/multi-user.target.wants/$unit"
done
echo session >"$root/var/lib/respgate/sessions/s1.rgsession"
DPKG_ROOT=$root sh "$work/control/prerm" remove >"$work/prerm.log" 2>&1 || fail "prerm remove failed: $(cat "$work/prerm.log")"
DPKG_ROOT=$root sh "$work/control/postrm" purge >"$work/postrm.log" 2>&1 || fail "postrm purge failed: $(cat "$work/postrm.log")"
[ -f "$root/var/lib/respgate/sessions/s1.rgsession" ] && ok "postrm purge kept the recorded session ($(cat "$work/postrm.log"))" \
  || fail "postrm purge deleted the recorded sessions"
[ -z "$(find "$root/etc/systemd" -name '*.service' 2>/dev/null)" ] && ok "postrm purge dropped the units' enablement links" \
  || fail "postrm purge left: $(find "$root/etc/systemd" -name '*.service')"
grep -q '^respgate:' "$root/etc/passwd" && ok "postrm purge kept the user respgate" || fail "postrm purge removed the user"
finish
