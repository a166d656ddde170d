#!/usr/bin/env bash
# Checks the files in systemd/ with systemd's own tools, without a running systemd.
#
#   verify_systemd.sh --unit systemd/respgated.service --exec /path/to/respgated \
#       [--sysusers systemd/respgate.sysusers] [--tmpfiles systemd/respgate.tmpfiles] \
#       [--udev systemd/60-respgate-camera.rules [--udev-id vvvv:pppp]]
#   verify_systemd.sh --profile linac --unit systemd/respgate-linac.service --exec /path/to/respgate-linac
#
# --profile daemon (the default) checks the facts of respgated's unit in 3; --profile linac
# those of respgate-linac's (a network client: no devices, no real time, IP deny by default,
# --require-security).
#
# 1. systemd-analyze verify on a copy of the unit whose ExecStart points at --exec
#    (verify insists that the binary exists); any warning about the unit fails.
# 2. systemd-analyze security --offline=yes: prints the exposure score (never fails on
#    the score), fails if the unit cannot be analysed or produces warnings.
# 3. The syscalls respgated depends on (SCHED_FIFO, mlockall, clock_nanosleep) are
#    allowed by the unit's SystemCallFilter=; facts from notes/linux-rt.md hold.
# 4. sysusers/tmpfiles snippets applied to a temporary --root (never the host).
# 5. The udev rule never grants world access, matches the USB device node only (the node
#    DeviceAllow=char-usb_device lets through), gives it the group the unit's
#    SupplementaryGroups= holds, and with --udev-id matches exactly that camera on every
#    line; `udevadm verify` if this systemd has it.
#
# Exit: 0 pass, 1 fail, 77 skip (no systemd-analyze: CTest SKIP_RETURN_CODE).
set -u

unit= exec_bin= sysusers= tmpfiles= udev= udev_id= profile=daemon
while [ $# -gt 0 ]; do
  case "$1" in
    --unit) unit=$2; shift 2 ;;
    --exec) exec_bin=$2; shift 2 ;;
    --sysusers) sysusers=$2; shift 2 ;;
    --tmpfiles) tmpfiles=$2; shift 2 ;;
    --udev) udev=$2; shift 2 ;;
    --udev-id) udev_id=$2; shift 2 ;;
    --profile) profile=$2; shift 2 ;;
    *) echo "usage error: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
[ -n "$unit" ] && [ -n "$exec_bin" ] || { echo "usage error: --unit and --exec are required" >&2; exit 2; }
case "$profile" in daemon|linac) ;; *) echo "usage error: --profile must be daemon or linac" >&2; exit 2 ;; esac

failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }
ok() { echo "ok:   $*"; }
note() { echo "note: $*"; }

if ! command -v systemd-analyze >/dev/null 2>&1; then
  echo "SKIP: systemd-analyze not found"
  exit 77
fi
[ -f "$unit" ] || { fail "unit file $unit not found"; exit 1; }
case "$exec_bin" in
  /*) ;;
  *) fail "--exec must be an absolute path (systemd requires it): $exec_bin"; exit 1 ;;
esac
[ -x "$exec_bin" ] || { fail "--exec $exec_bin is not an executable file (build respgated first)"; exit 1; }

echo "== $(systemd-analyze --version | head -n 1)"
work=$(mktemp -d "${TMPDIR:-/tmp}/respgate-systemd.XXXXXX") || exit 1
trap 'rm -rf "$work"' EXIT

# --- 1. verify ---------------------------------------------------------------------
# Same file name (the name is the unit's identity), ExecStart's binary replaced.
# In unit files '%' starts a specifier and a path with spaces needs quotes.
unit_name=$(basename "$unit")
copy="$work/$unit_name"
bin_escaped=${exec_bin//%/%%}
case "$bin_escaped" in *" "*) bin_escaped="\"$bin_escaped\"" ;; esac
n_exec=$(grep -c '^ExecStart=' "$unit")
if [ "$n_exec" != 1 ]; then
  fail "expected exactly one ExecStart= line in $unit, found $n_exec"
fi
while IFS= read -r line || [ -n "$line" ]; do
  if [[ $line == ExecStart=* ]]; then
    rest=${line#ExecStart=}
    # Keep a leading prefix such as '-', '@', ':', '+', '!' and the arguments.
    prefix=${rest%%/*}
    args=${rest#"$prefix"}
    args=${args#* }
    [ "$args" = "${rest#"$prefix"}" ] && args=
    printf 'ExecStart=%s%s%s\n' "$prefix" "$bin_escaped" "${args:+ $args}"
  else
    printf '%s\n' "$line"
  fi
done <"$unit" >"$copy"
echo "== ExecStart in the copy: $(grep '^ExecStart=' "$copy")"

# --recursive-errors=no: only the unit itself decides the exit status, not units it
# refers to (network-online.target may be missing in a build container).
verify_out=$(cd "$work" && systemd-analyze verify --man=no --recursive-errors=no "$copy" 2>&1)
verify_rc=$?
# Every message about our unit names its file path or the unit name.
about_unit=$(printf '%s\n' "$verify_out" | grep -F -e "$copy" -e "$unit_name" || true)
if [ -n "$verify_out" ]; then
  echo "-- systemd-analyze verify output:"
  printf '%s\n' "$verify_out" | sed 's/^/   /'
fi
if [ $verify_rc -ne 0 ]; then
  fail "systemd-analyze verify exited $verify_rc"
elif [ -n "$about_unit" ]; then
  fail "systemd-analyze verify warned about $unit_name"
else
  ok "systemd-analyze verify: no warnings about $unit_name"
fi

# --- 2. security --------------------------------------------------------------------
sec_err="$work/security.err"
sec_out=$(cd "$work" && systemd-analyze security --offline=yes --no-pager "$copy" 2>"$sec_err")
sec_rc=$?
score_line=$(printf '%s\n' "$sec_out" | grep 'Overall exposure level' || true)
if [ -s "$sec_err" ]; then
  echo "-- systemd-analyze security stderr:"
  sed 's/^/   /' "$sec_err"
fi
if [ $sec_rc -ne 0 ]; then
  # Offline mode needs no manager and no bus, so a failure comes from loading the unit.
  fail "systemd-analyze security --offline=yes exited $sec_rc"
elif [ -z "$score_line" ]; then
  fail "systemd-analyze security printed no exposure score"
elif grep -q -F -e "$copy" -e "$unit_name" "$sec_err"; then
  fail "systemd-analyze security warned about $unit_name"
else
  # Items that still cost exposure, then the score (information, never a failure).
  echo "-- exposure items not fully hardened (by design, see comments in the unit):"
  printf '%s\n' "$sec_out" | grep '✗' | sed 's/^/   /'
  echo "== ${score_line#→ }"
  ok "systemd-analyze security --offline=yes ran"
fi

# --- 3. facts the unit must respect (notes/linux-rt.md) ----------------------------
# Values as systemd sees them: the last assignment wins; comments ignored.
value() { grep -E "^$1=" "$unit" | tail -n 1 | cut -d= -f2-; }
is_true() { case "$1" in yes|true|on|1) return 0 ;; *) return 1 ;; esac; }
[ "$(value Type)" = notify ] && ok "Type=notify" || fail "Type= must be notify"
[ "$(value NotifyAccess)" = main ] && ok "NotifyAccess=main" || fail "NotifyAccess= must be main"
[ -n "$(value WatchdogSec)" ] && ok "WatchdogSec=$(value WatchdogSec)" || fail "WatchdogSec= missing"
[ -z "$(value CapabilityBoundingSet)" ] && grep -q '^CapabilityBoundingSet=$' "$unit" \
  && ok "CapabilityBoundingSet= empty" || fail "CapabilityBoundingSet= must be empty"
grep -q '^Environment=CYCLONEDDS_URI=file://' "$unit" && ok "CYCLONEDDS_URI set" \
  || fail "Environment=CYCLONEDDS_URI=file://... missing (Cyclone would pick the external NIC)"
families=$(value RestrictAddressFamilies)
for af in AF_UNIX AF_INET AF_INET6 AF_NETLINK; do
  [[ " $families " == *" $af "* ]] || fail "RestrictAddressFamilies= lacks $af"
done
if [ "$profile" = linac ]; then
  needed_syscalls="clock_nanosleep clock_gettime futex socket sendmsg recvmsg"
  grep -E '^ExecStart=' "$unit" | grep -q -- '--require-security' && ok "ExecStart has --require-security" \
    || fail "ExecStart= must pass --require-security (production refuses to run unsecured)"
  [ "$(value IPAddressDeny)" = any ] && ok "IPAddressDeny=any" || fail "IPAddressDeny= must be any (allow the daemon's host)"
  [ -n "$(value IPAddressAllow)" ] && ok "IPAddressAllow=$(value IPAddressAllow)" || fail "IPAddressAllow= missing"
  is_true "$(value PrivateDevices)" && ok "PrivateDevices=yes" || fail "PrivateDevices=yes: the permit needs no device"
  is_true "$(value NoNewPrivileges)" && ok "NoNewPrivileges=yes" || fail "NoNewPrivileges=yes missing"
else
  needed_syscalls="sched_setscheduler sched_setattr sched_getscheduler mlockall clock_nanosleep \
            clock_gettime futex socket sendmsg recvmsg ioctl"
  [ -n "$(value LimitRTPRIO)" ] && ok "LimitRTPRIO=$(value LimitRTPRIO)" || fail "LimitRTPRIO= missing"
  [ -n "$(value LimitMEMLOCK)" ] && ok "LimitMEMLOCK=$(value LimitMEMLOCK)" || fail "LimitMEMLOCK= missing"
  [ -z "$(value CPUSchedulingPolicy)" ] && ok "no CPUSchedulingPolicy= (per-thread SCHED_FIFO in code)" \
    || fail "CPUSchedulingPolicy= would make every thread real-time"
  is_true "$(value RestrictRealtime)" && fail "RestrictRealtime=yes forbids SCHED_FIFO" || ok "RestrictRealtime= not set"
  is_true "$(value PrivateDevices)" && fail "PrivateDevices=yes hides /dev/bus/usb from libusb" || ok "PrivateDevices= not set"
  [ "$(value DevicePolicy)" = closed ] && ok "DevicePolicy=closed" || fail "DevicePolicy= must be closed"
  grep -qE '^DeviceAllow=char-usb_device[[:space:]]+rw' "$unit" && ok "DeviceAllow=char-usb_device rw" \
    || fail "DeviceAllow=char-usb_device rw missing"
fi

# The syscalls the program needs must survive every SystemCallFilter= line.
expand_group() {  # prints the syscalls of a group, nested groups expanded
  local g=$1 seen=$2 entry
  case " $seen " in *" $g "*) return ;; esac
  systemd-analyze syscall-filter --no-pager "$g" 2>/dev/null | sed -n '2,$p' |
    sed -e 's/#.*//' -e 's/^[[:space:]]*//' -e 's/[[:space:]]*$//' | grep -v '^$' |
    while read -r entry; do
      case "$entry" in
        @*) expand_group "$entry" "$seen $g" ;;
        *) echo "$entry" ;;
      esac
    done
}
expand_list() { local e; for e in "$@"; do case "$e" in @*) expand_group "$e" "" ;; *) echo "$e" ;; esac; done; }
allowed="$work/allowed" denied="$work/denied"
: >"$allowed"; : >"$denied"
have_allow=0
while IFS= read -r line; do
  list=${line#SystemCallFilter=}
  if [[ $list == "~"* ]]; then
    # shellcheck disable=SC2086
    expand_list ${list#"~"} >>"$denied"
  elif [ -n "$list" ]; then
    have_allow=1
    # shellcheck disable=SC2086
    expand_list $list >>"$allowed"
  fi
done < <(grep -E '^SystemCallFilter=' "$unit")
if [ $have_allow = 1 ] && [ ! -s "$allowed" ]; then
  note "systemd-analyze syscall-filter gave no output: syscall check skipped"
else
  blocked=0
  for sc in $needed_syscalls; do
    if grep -qx "$sc" "$denied" || { [ $have_allow = 1 ] && ! grep -qx "$sc" "$allowed"; }; then
      fail "SystemCallFilter= blocks $sc, which $(basename "$exec_bin") needs"
      blocked=1
    fi
  done
  [ $blocked = 0 ] && ok "SystemCallFilter= allows what it needs: $(echo $needed_syscalls)"
fi

# --- 4. sysusers / tmpfiles into a temporary root -------------------------------------
root="$work/root"
mkdir -p "$root/etc"
abspath() { case "$1" in /*) echo "$1" ;; *) echo "$PWD/$1" ;; esac; }
sysusers_applied=0
if [ -n "$sysusers" ]; then
  sysusers=$(abspath "$sysusers")
  if ! command -v systemd-sysusers >/dev/null 2>&1 ||
     ! systemd-sysusers --help 2>/dev/null | grep -q -- '--dry-run'; then
    note "systemd-sysusers with --dry-run not available: sysusers snippet not checked"
  else
    out=$(systemd-sysusers --dry-run --root="$root" "$sysusers" 2>&1); rc=$?
    printf '%s\n' "$out" | sed 's/^/   /'
    if [ $rc -ne 0 ] || printf '%s\n' "$out" | grep -q -F "$(basename "$sysusers")"; then
      fail "systemd-sysusers --dry-run rejected $(basename "$sysusers") (rc $rc)"
    elif ! printf '%s\n' "$out" | grep -q "Creating user 'respgate'" ||
         ! printf '%s\n' "$out" | grep -q "Creating group 'respgate-camera'"; then
      fail "sysusers snippet does not create user respgate and group respgate-camera"
    else
      ok "systemd-sysusers --dry-run: user respgate, group respgate-camera"
      # Really apply it to the temporary root (only there), so tmpfiles can resolve
      # the user. Needs write access to $root only.
      systemd-sysusers --root="$root" "$sysusers" >/dev/null 2>&1 && sysusers_applied=1
    fi
  fi
fi
if [ -n "$tmpfiles" ]; then
  tmpfiles=$(abspath "$tmpfiles")
  if ! command -v systemd-tmpfiles >/dev/null 2>&1; then
    note "systemd-tmpfiles not found: tmpfiles snippet not checked"
  elif systemd-tmpfiles --help 2>/dev/null | grep -q -- '--dry-run'; then
    out=$(systemd-tmpfiles --dry-run --create --root="$root" "$tmpfiles" 2>&1); rc=$?
    printf '%s\n' "$out" | sed 's/^/   /'
    [ $rc -eq 0 ] && ok "systemd-tmpfiles --dry-run --create" \
      || fail "systemd-tmpfiles --dry-run rejected $(basename "$tmpfiles") (rc $rc)"
  elif [ "$(id -u)" = 0 ] && [ $sysusers_applied = 1 ]; then
    # systemd < 256 has no tmpfiles --dry-run. As root, create for real below the
    # temporary root (users resolved from its etc/passwd) and check the result.
    out=$(systemd-tmpfiles --create --root="$root" "$tmpfiles" 2>&1); rc=$?
    [ -n "$out" ] && printf '%s\n' "$out" | sed 's/^/   /'
    if [ $rc -ne 0 ] || [ -n "$out" ]; then
      fail "systemd-tmpfiles --create --root rejected $(basename "$tmpfiles") (rc $rc)"
    else
      uid=$(awk -F: '$1 == "respgate" { print $3 }' "$root/etc/passwd")
      for d in var/lib/respgate var/lib/respgate/sessions; do
        got=$(stat -c '%u %a' "$root/$d" 2>/dev/null || echo missing)
        [ "$got" = "$uid 750" ] && ok "tmpfiles: /$d respgate 0750" \
          || fail "tmpfiles: /$d is '$got', expected uid $uid (respgate) mode 750"
      done
    fi
  else
    note "systemd-tmpfiles has no --dry-run and creating with owners needs root: tmpfiles snippet not checked"
  fi
fi

# --- 5. udev rule -------------------------------------------------------------------
if [ -n "$udev" ]; then
  rules=$(grep -v '^[[:space:]]*#' "$udev")
  # Any MODE whose "other" digit is not 0 (0666, 0664, 0606 ...) is world access.
  modes=$(printf '%s\n' "$rules" | grep -oE 'MODE:?="?[0-7]+' | grep -oE '[0-7]+$')
  if [ -z "$modes" ]; then
    fail "udev rule sets no MODE"
  elif printf '%s\n' "$modes" | grep -qv '0$'; then
    fail "udev rule grants access to others (MODE with a non-zero last digit)"
  else
    ok "udev rule: no world access"
  fi
  printf '%s\n' "$rules" | grep -q 'GROUP="respgate-camera"' && printf '%s\n' "$rules" | grep -q 'MODE="0660"' \
    && ok 'udev rule: GROUP="respgate-camera", MODE="0660"' || fail 'udev rule lacks GROUP="respgate-camera" MODE="0660"'
  rule_lines=$(printf '%s\n' "$rules" | grep -c 'SUBSYSTEM==')
  node_lines=$(printf '%s\n' "$rules" | grep -c 'SUBSYSTEM=="usb", ENV{DEVTYPE}=="usb_device"')
  [ "$rule_lines" -gt 0 ] && [ "$rule_lines" = "$node_lines" ] \
    && ok "udev rule: every line matches the USB device node (/dev/bus/usb, char-usb_device)" \
    || fail "udev rule: a line matches something other than the usb_device node"
  unit_groups=$(value SupplementaryGroups)
  case " $unit_groups " in
    *" respgate-camera "*) ok "the unit's SupplementaryGroups= holds the rule's group respgate-camera" ;;
    *) fail "the unit's SupplementaryGroups= ($unit_groups) lacks the rule's group respgate-camera" ;;
  esac
  if [ -n "$udev_id" ]; then
    vendor=${udev_id%%:*} product=${udev_id#*:}
    id_lines=$(printf '%s\n' "$rules" | grep -c "ATTR{idVendor}==\"$vendor\", ATTR{idProduct}==\"$product\"")
    [ "$id_lines" = "$rule_lines" ] && ok "udev rule: every line matches camera $udev_id" \
      || fail "udev rule: $id_lines of $rule_lines lines match camera $udev_id"
  fi
  if command -v udevadm >/dev/null 2>&1 && udevadm verify --help >/dev/null 2>&1; then
    out=$(udevadm verify --resolve-names=never "$udev" 2>&1); rc=$?
    printf '%s\n' "$out" | sed 's/^/   /'
    [ $rc -eq 0 ] && ok "udevadm verify" || fail "udevadm verify rejected $(basename "$udev")"
  else
    note "udevadm verify not available (systemd >= 254): udev rule syntax not checked"
  fi
fi

if [ $failures -ne 0 ]; then
  echo "== $failures check(s) failed"
  exit 1
fi
echo "== all checks passed"
exit 0
