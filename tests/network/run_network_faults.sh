#!/usr/bin/env bash
# Multi-host fault test. Five hosts, each in a network namespace of its own, joined by veth
# pairs on a bridge that lives in a sixth namespace; addresses from 10.99.0.0/24, which exists
# only inside these namespaces (nothing here touches the machine's own interfaces):
#   d1 10.99.0.11  room1's respgated        l1  10.99.0.12  room1's respgate-linac
#   c1 10.99.0.13  room1's console          mon 10.99.0.14  monitor (every room)
#   d2 10.99.0.15  room2's respgated
# Cyclone on each host: config/site-cyclonedds.xml with the host's interface and the five
# peers filled in, plus, when secured, the identity's security.xml from scripts/site-pki.sh.
# faults.py injects the faults and analyse_faults.py prints the table and decides the result.
#
# Environment: RESPGATE_NET_REPS (repetitions per fault, default 20), RESPGATE_NET_FAULTS
# (comma-separated subset), RESPGATE_NET_SECURE (auto: secured when scripts/site-pki.sh
# exists; 1: required; 0: unsecured), RESPGATE_NET_KEEP=1 keeps the work directory.
# Exit 77 (CTest: skipped) where network namespaces cannot be created.
set -euo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
src=${RESPGATE_SOURCE_DIR:-$(cd "$here/../.." && pwd)}
bin=${RESPGATE_BINARY_DIR:-$src/build/default}
reps=${RESPGATE_NET_REPS:-20}
secure=${RESPGATE_NET_SECURE:-auto}

skip() { echo "test_network_faults: SKIPPED: $*"; exit 77; }
[ "$(id -u)" -eq 0 ] || skip "needs root to create network namespaces (run as root, as CI does)"
for tool in ip nft iptables python3; do
  command -v "$tool" >/dev/null || skip "$tool is missing (scripts/install-deps.sh installs it)"
done
for b in daemon/respgated/respgated daemon/respgate-linac/respgate-linac daemon/respgatectl/respgatectl \
  tests/network/decision-trace; do
  [ -x "$bin/$b" ] || { echo "test_network_faults: $bin/$b is not built" >&2; exit 1; }
done

run="rgn$$x$RANDOM"  # unique per run: parallel runs never share a namespace
probe="$run-probe"
ip netns add "$probe" 2>/dev/null || skip "cannot create network namespaces here (ip netns add failed)"
ip netns del "$probe"

hosts=(d1 l1 c1 mon d2)
declare -A addr=([d1]=10.99.0.11 [l1]=10.99.0.12 [c1]=10.99.0.13 [mon]=10.99.0.14 [d2]=10.99.0.15)
declare -A identity=([d1]=daemon-room1 [l1]=linac-room1 [c1]=console-room1 [mon]=monitor [d2]=daemon-room2)
work=$(mktemp -d /tmp/respgate-net.XXXXXX)
pids=()

cleanup() {
  local rc=$?
  for p in "${pids[@]}"; do kill -CONT "$p" 2>/dev/null || true; kill -TERM "$p" 2>/dev/null || true; done
  sleep 0.5
  for p in "${pids[@]}"; do kill -KILL "$p" 2>/dev/null || true; done
  # faults.py kills the daemons it started; anything left in a namespace goes with it.
  for ns in "${hosts[@]}" br; do
    if ip netns pids "$run-$ns" >/dev/null 2>&1; then
      for p in $(ip netns pids "$run-$ns"); do kill -KILL "$p" 2>/dev/null || true; done
      ip netns del "$run-$ns" 2>/dev/null || true
    fi
  done
  if [ "${RESPGATE_NET_KEEP:-0}" = 1 ]; then echo "test_network_faults: work directory kept: $work"; else rm -rf "$work"; fi
  exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

# ---- namespaces, bridge, veth pairs ----
ip netns add "$run-br"
ip -n "$run-br" link set lo up
ip -n "$run-br" link add br0 type bridge
ip -n "$run-br" link set br0 up
for h in "${hosts[@]}"; do
  ns="$run-$h"
  ip netns add "$ns"
  ip -n "$ns" link set lo up
  ip -n "$ns" link add eth0 type veth peer name "p-$h" netns "$run-br"
  ip -n "$ns" addr add "${addr[$h]}/24" dev eth0
  ip -n "$ns" link set eth0 up
  ip -n "$run-br" link set "p-$h" master br0
  ip -n "$run-br" link set "p-$h" up
done
for h in "${hosts[@]}"; do
  ip netns exec "$run-d1" ping -c 1 -W 2 "${addr[$h]}" >/dev/null || { echo "no connectivity to $h" >&2; exit 1; }
done

# ---- Cyclone configuration per host, from the site template ----
peers=""
for h in "${hosts[@]}"; do peers+="<Peer address=\"${addr[$h]}\" />"; done
pki=""
if [ "$secure" != 0 ] && [ -x "$src/scripts/site-pki.sh" ]; then
  pki="$work/pki"
  "$src/scripts/site-pki.sh" "$pki" room1 room2 >"$work/pki.log" 2>&1 || { cat "$work/pki.log" >&2; exit 1; }
elif [ "$secure" = 1 ]; then
  echo "test_network_faults: RESPGATE_NET_SECURE=1 but scripts/site-pki.sh does not exist" >&2
  exit 1
fi
for h in "${hosts[@]}"; do
  sed -e "s|@IFACE@|eth0|" -e "s|@PEERS@|$peers|" "$src/config/site-cyclonedds.xml" >"$work/site-$h.xml"
  uri="file://$work/site-$h.xml"
  if [ -n "$pki" ]; then
    [ -f "$pki/${identity[$h]}/security.xml" ] || { echo "no identity ${identity[$h]} in $pki" >&2; exit 1; }
    uri+=",file://$pki/${identity[$h]}/security.xml"
  fi
  echo "$uri" >"$work/uri-$h"
done

# The LINAC host's programs run under SCHED_FIFO, as an interlock client is deployed: on this
# shared 2-core machine an ordinary process is at times not scheduled for 100 ms, which would
# be measured as the permit's latency. Without chrt (or where it is refused) they run as they are.
rt() { if chrt -f "$1" true 2>/dev/null; then echo chrt -f "$1"; fi; }
in_ns() {  # in_ns HOST CMD... : runs CMD on that host with its Cyclone configuration
  local h=$1
  shift
  ip netns exec "$run-$h" env CYCLONEDDS_URI="$(cat "$work/uri-$h")" RESPGATE_DDS_DOMAIN=0 "$@"
}

echo "test_network_faults: namespaces $run-{br,${hosts[*]}}, security: $([ -n "$pki" ] && echo "on (site-pki.sh)" || echo "off (no scripts/site-pki.sh)"), LINAC host: $([ -n "$(rt 60)" ] && echo SCHED_FIFO || echo "ordinary scheduling")"

# ---- the hosts that run for the whole test ----
in_ns l1 $(rt 60) "$bin/daemon/respgate-linac/respgate-linac" --room room1 \
  --decision-log "$work/linac-decisions.txt" >"$work/linac.log" 2>&1 &
pids+=($!)
in_ns mon "$bin/tests/network/decision-trace" --room room1 --out "$work/trace-mon-room1.txt" >"$work/trace-mon.log" 2>&1 &
pids+=($!)
in_ns mon "$bin/tests/network/decision-trace" --room room2 --out "$work/trace-mon-room2.txt" >"$work/trace-mon2.log" 2>&1 &
pids+=($!)
mkdir -p "$work/sessions-d2"
python3 "$here/faults.py" write-config --room room2 --out "$work/room2.toml" --record-dir "$work/sessions-d2" --arm-at-start
in_ns d2 "$bin/daemon/respgated/respgated" --config "$work/room2.toml" >"$work/daemon-room2.log" 2>&1 &
pids+=($!)

# ---- the faults (room1's daemon is started, killed and restarted by faults.py) ----
export NET_RUN=$run NET_WORK=$work NET_BIN=$bin NET_REPS=$reps
set +e
python3 "$here/faults.py" run
rc=$?
set -e
[ $rc -eq 0 ] || { echo "test_network_faults: fault driver failed ($rc)"; tail -n 30 "$work"/*.log >&2; exit 1; }
/usr/bin/python3 "$here/analyse_faults.py" "$work"
