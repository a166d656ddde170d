#!/usr/bin/env bash
# Installs the build with `cmake --install BUILD --prefix PREFIX` and DESTDIR=ROOT (a temporary
# directory; PREFIX is an absolute path that is neither the configured prefix nor /usr) and
# checks the tree:
#  1. exactly the expected files, every one under ROOT/PREFIX (relative destinations) or, for a
#     destination configured absolute, under ROOT/that directory; nothing else anywhere in ROOT
#     (no test tool, no library or header but respgate::wire's, nothing at an absolute path
#     outside the prefix);
#  2. the installed tools run (--help), respgate-site-pki answers a bare call with its usage,
#     and each manual page has the sections --help lacks;
#  3. each unit's ExecStart names PREFIX/BINDIR/<its binary>, which was installed, and the units
#     are otherwise the source units line for line; the snippets, the udev rule, the IDL and the
#     cyclonedds.xml template are the source files byte for byte;
#  4. the installed respgated.toml template is refused by the installed respgated
#     --check-config (exit 78) naming usb.camera_id and nothing else, and accepted (exit 0)
#     once a camera id is filled in: the placeholder is the only thing a site must set for
#     respgated to accept it, and it cannot start on the template by mistake;
#  5. a second install keeps an edited respgated.toml and puts the template beside it as
#     respgated.toml.new.
set -uo pipefail

cmake_bin=cmake
while [ $# -gt 0 ]; do
  case "$1" in
    --cmake) cmake_bin=$2; shift 2 ;;
    --build) build=$2; shift 2 ;;
    --source) source_dir=$2; shift 2 ;;
    --camera-rule) camera_rule=$2; shift 2 ;;
    --bindir) bindir=$2; shift 2 ;;
    --datadir) datadir=$2; shift 2 ;;
    --sysconfdir) sysconfdir=$2; shift 2 ;;
    --unitdir) unitdir=$2; shift 2 ;;
    --sysusersdir) sysusersdir=$2; shift 2 ;;
    --tmpfilesdir) tmpfilesdir=$2; shift 2 ;;
    --udevrulesdir) udevrulesdir=$2; shift 2 ;;
    --libdir) libdir=$2; shift 2 ;;
    --includedir) includedir=$2; shift 2 ;;
    --mandir) mandir=$2; shift 2 ;;
    --build-type) build_type=$2; shift 2 ;;
    *) echo "unknown argument $1" >&2; exit 2 ;;
  esac
done

# The installed tools start no DDS here (--help, --check-config); should one ever, it stays on
# loopback.
export CYCLONEDDS_URI="file://$source_dir/config/cyclonedds-loopback.xml"

failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }
ok() { echo "ok:   $*"; }

work=$(mktemp -d "${TMPDIR:-/tmp}/respgate-install.XXXXXX")
trap 'rm -rf "$work"' EXIT
root=$work/root
prefix=/opt/respgate-install-test

# Where a destination lands: relative ones under the prefix.
full() { case "$1" in /*) echo "$1" ;; *) echo "$prefix/$1" ;; esac; }
bin=$(full "$bindir")
units=$(full "$unitdir")
etc=$(full "$sysconfdir")/respgate

install_once() {
  DESTDIR=$root "$cmake_bin" --install "$build" --prefix "$prefix" >"$work/install.log" 2>&1
}

# --- 1. the tree ----------------------------------------------------------------------------
start=$(date +%s%N)
if ! install_once; then
  sed 's/^/   /' "$work/install.log"
  fail "cmake --install failed"
  exit 1
fi
ok "cmake --install --prefix $prefix (DESTDIR=$root) in $((($(date +%s%N) - start) / 1000000)) ms"

# The exported targets' per-configuration file is named after the build type (lower case).
config_suffix=$(echo "${build_type:-noconfig}" | tr '[:upper:]' '[:lower:]')
cmake_pkg=$(full "$libdir")/cmake/respgate
man=$(full "$mandir")
expected=(
  "$bin/respgated" "$bin/respgate-linac" "$bin/respgatectl" "$bin/respgate-calibrate" "$bin/respgate-site-pki"
  "$man/man8/respgated.8.gz" "$man/man8/respgate-linac.8.gz" "$man/man1/respgatectl.1.gz"
  "$man/man1/respgate-calibrate.1.gz"
  "$(full "$libdir")/librespgate_wire.a" "$(full "$includedir")/respgate/respgate.h"
  "$cmake_pkg/respgateConfig.cmake" "$cmake_pkg/respgateConfigVersion.cmake"
  "$cmake_pkg/respgateTargets.cmake" "$cmake_pkg/respgateTargets-$config_suffix.cmake"
  "$(full "$datadir")/respgate/idl/respgate-qos.xml"
  "$units/respgated.service" "$units/respgate-linac.service"
  "$(full "$sysusersdir")/respgate.conf" "$(full "$tmpfilesdir")/respgate.conf"
  "$(full "$udevrulesdir")/60-respgate-camera.rules"
  "$etc/respgated.toml" "$etc/cyclonedds.xml"
)
for idl in "$source_dir"/idl/*.idl; do expected+=("$(full "$datadir")/respgate/idl/$(basename "$idl")"); done
printf '%s\n' "${expected[@]}" | sort >"$work/expected"
(cd "$root" && find . \( -type f -o -type l \) | sed 's|^\.||' | sort) >"$work/installed"
if diff -u "$work/expected" "$work/installed" >"$work/tree.diff"; then
  ok "exactly the ${#expected[@]} expected files installed"
else
  fail "installed files differ from the expected ones (- missing, + unexpected):"
  sed -n '3,$p' "$work/tree.diff" | grep '^[-+]' | sed 's/^/   /'
fi
outside=$(grep -v "^$prefix/" "$work/installed" | grep -v -F -x -f <(grep -v "^$prefix/" "$work/expected"))
[ -z "$outside" ] && ok "nothing outside $prefix but the destinations configured absolute" \
  || fail "installed outside the prefix: $outside"
# cmake's own account of what it installed: every path under ROOT/PREFIX.
grep -E '^-- (Installing|Up-to-date):' "$work/install.log" | sed -E 's/^-- [A-Za-z-]+: //' >"$work/said"
bad=$(grep -v "^$root" "$work/said")
[ -z "$bad" ] && ok "cmake --install wrote only below DESTDIR ($(wc -l <"$work/said") files)" \
  || fail "cmake --install wrote outside DESTDIR: $bad"

# --- 2. the tools run ----------------------------------------------------------------------
for tool in respgated respgate-linac respgatectl respgate-calibrate; do
  if [ -x "$root$bin/$tool" ] && "$root$bin/$tool" --help >/dev/null 2>&1; then
    ok "$bin/$tool runs (--help)"
  else
    fail "$bin/$tool is missing, not executable or fails --help"
  fi
done

"$root$bin/respgate-site-pki" >"$work/pki.out" 2>&1
status=$?
if [ "$status" = 2 ] && grep -q "usage: .*OUTDIR ROOM" "$work/pki.out"; then
  ok "$bin/respgate-site-pki without arguments: its usage, exit 2"
else
  fail "$bin/respgate-site-pki without arguments: exit $status (expected 2 and its usage): $(cat "$work/pki.out")"
fi
for page in "${expected[@]}"; do
  case "$page" in "$man"/man*/*.gz) ;; *) continue ;; esac
  missing=""
  for section in NAME SYNOPSIS DESCRIPTION '"EXIT STATUS"' ENVIRONMENT FILES '"SEE ALSO"'; do
    zcat "$root$page" | grep -q "^\.SH $section\$" || missing="$missing $section"
  done
  [ -z "$missing" ] && ok "$page has NAME .. SEE ALSO, EXIT STATUS, ENVIRONMENT and FILES" \
    || fail "$page lacks the sections$missing"
done

# --- 3. units and the files installed as they are -------------------------------------------
for pair in respgated.service:respgated respgate-linac.service:respgate-linac; do
  unit=${pair%%:*}
  binary=${pair##*:}
  f=$root$units/$unit
  [ -f "$f" ] || { fail "$unit not installed"; continue; }
  exec_line=$(grep '^ExecStart=' "$f")
  exec_bin=${exec_line#ExecStart=}
  exec_bin=${exec_bin%% *}
  if [ "$exec_bin" = "$bin/$binary" ] && [ -x "$root$exec_bin" ]; then
    ok "$unit: ExecStart runs $exec_bin (installed)"
  else
    fail "$unit: ExecStart= names \"$exec_bin\", expected $bin/$binary ($exec_line)"
  fi
  source_exec=$(grep '^ExecStart=' "$source_dir/systemd/$unit")
  if diff <(grep -v '^ExecStart=' "$source_dir/systemd/$unit") <(grep -v '^ExecStart=' "$f") >/dev/null &&
    [ "$exec_line" = "ExecStart=$bin/${source_exec#ExecStart=/usr/bin/}" ]; then
    ok "$unit: otherwise the source unit, ExecStart's arguments included"
  else
    fail "$unit: differs from systemd/$unit beyond ExecStart's binary"
  fi
done
same() {  # same SOURCE INSTALLED WHAT
  if cmp -s "$1" "$2"; then ok "$3 is $(basename "$1") byte for byte"; else fail "$3 differs from $1"; fi
}
same "$source_dir/systemd/respgate.sysusers" "$root$(full "$sysusersdir")/respgate.conf" "the sysusers.d snippet"
same "$source_dir/systemd/respgate.tmpfiles" "$root$(full "$tmpfilesdir")/respgate.conf" "the tmpfiles.d snippet"
same "$camera_rule" "$root$(full "$udevrulesdir")/60-respgate-camera.rules" "the udev rule"
same "$source_dir/config/site-cyclonedds.xml" "$root$etc/cyclonedds.xml" "etc/respgate/cyclonedds.xml"
same "$source_dir/config/site-respgated.toml" "$root$etc/respgated.toml" "etc/respgate/respgated.toml"
for idl in "$source_dir"/idl/*.idl "$source_dir/idl/respgate-qos.xml"; do
  same "$idl" "$root$(full "$datadir")/respgate/idl/$(basename "$idl")" "the installed $(basename "$idl")"
done

# --- 4. the configuration template ------------------------------------------------------------
respgated=$root$bin/respgated
"$respgated" --check-config --config "$root$etc/respgated.toml" >"$work/check.out" 2>"$work/check.err"
status=$?
errors=$(grep -c "^$root$etc/respgated.toml: " "$work/check.err")
if [ "$status" = 78 ] && [ "$errors" = 1 ] && grep -q "^$root$etc/respgated.toml: usb.camera_id: " "$work/check.err"; then
  ok "the template is refused (exit 78), naming usb.camera_id only: $(head -1 "$work/check.err" | sed "s|^$root||")"
else
  fail "the template: exit $status (expected 78), $errors errors (expected 1, usb.camera_id):"
  sed 's/^/   /' "$work/check.out" "$work/check.err"
fi
sed 's/^camera_id = "vvvv:pppp"$/camera_id = "8086:0b5b"/' "$root$etc/respgated.toml" >"$work/filled.toml"
if cmp -s "$root$etc/respgated.toml" "$work/filled.toml"; then
  fail "the template has no line camera_id = \"vvvv:pppp\" to fill in"
elif "$respgated" --check-config --config "$work/filled.toml" >"$work/check.out" 2>&1; then
  ok "with the camera id filled in it is accepted: $(cat "$work/check.out")"
else
  fail "the template with a camera id is still refused:"
  sed 's/^/   /' "$work/check.out"
fi
grep -q '^kind = "uvc"$' "$root$etc/respgated.toml" && ok "the template reads the USB camera (source.kind = \"uvc\")" \
  || fail "the template's source.kind is not \"uvc\""

# --- 5. a reinstall keeps the site's edits ------------------------------------------------
sed -i 's/^camera_id = "vvvv:pppp"$/camera_id = "8086:0b5b"/' "$root$etc/respgated.toml"
cp "$root$etc/respgated.toml" "$work/edited.toml"
if ! install_once; then
  sed 's/^/   /' "$work/install.log"
  fail "the second cmake --install failed"
elif cmp -s "$work/edited.toml" "$root$etc/respgated.toml" &&
  cmp -s "$source_dir/config/site-respgated.toml" "$root$etc/respgated.toml.new" &&
  [ ! -e "$root$etc/cyclonedds.xml.new" ]; then
  ok "a reinstall kept the edited respgated.toml, the template beside it as respgated.toml.new (the unedited cyclonedds.xml updated in place)"
else
  fail "a reinstall replaced the edited respgated.toml, or did not install respgated.toml.new"
fi

[ "$failures" -eq 0 ] && echo "install tree: all checks passed" || echo "install tree: $failures check(s) failed"
[ "$failures" -eq 0 ]
