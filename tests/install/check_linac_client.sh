#!/usr/bin/env bash
# The integrator's path, end to end: installs this build into a temporary prefix, configures and
# builds examples/linac-client against it with find_package(respgate) (CMAKE_PREFIX_PATH, warnings
# as errors), then, as root, runs it in a network namespace of its own (loopback only) against
# the installed respgated: the client must print a decision, and HOLD within a second of the
# daemon being killed (SIGKILL: no last decision, the client's own checks must see it).
set -uo pipefail

while [ $# -gt 0 ]; do
  case "$1" in
    --cmake) cmake_bin=$2; shift 2 ;;
    --build) build=$2; shift 2 ;;
    --source) source_dir=$2; shift 2 ;;
    --bindir) bindir=$2; shift 2 ;;
    *) echo "unknown argument $1" >&2; exit 2 ;;
  esac
done
export CYCLONEDDS_URI="file://$source_dir/config/cyclonedds-loopback.xml"

work=$(mktemp -d "${TMPDIR:-/tmp}/respgate-client.XXXXXX")
trap 'rm -rf "$work"' EXIT
die() { echo "FAIL: $*"; exit 1; }
prefix=$work/prefix

"$cmake_bin" --install "$build" --prefix "$prefix" >"$work/install.log" 2>&1 || die "cmake --install: $(cat "$work/install.log")"
echo "ok:   installed into $prefix"
"$cmake_bin" -S "$source_dir/examples/linac-client" -B "$work/client" -DCMAKE_PREFIX_PATH="$prefix" \
  -DCMAKE_C_FLAGS="-Wall -Wextra -Wpedantic -Werror" >"$work/configure.log" 2>&1 ||
  die "configuring the example against the installed package: $(cat "$work/configure.log")"
grep -q "respgate_DIR:PATH=$prefix/" "$work/client/CMakeCache.txt" ||
  die "find_package(respgate) did not find the installed package: $(grep respgate_DIR "$work/client/CMakeCache.txt")"
echo "ok:   find_package(respgate) found $(grep respgate_DIR "$work/client/CMakeCache.txt" | sed 's/.*=//')"
"$cmake_bin" --build "$work/client" >"$work/client-build.log" 2>&1 || die "building the example: $(cat "$work/client-build.log")"
client=$work/client/respgate-linac-client
[ -x "$client" ] || die "no $client"
echo "ok:   examples/linac-client built against it (-Werror)"
"$client" --room 'no room!' >/dev/null 2>"$work/usage.err"
[ $? = 64 ] && grep -q "is not a room id" "$work/usage.err" || die "a bad --room is not refused with 64: $(cat "$work/usage.err")"
echo "ok:   a bad --room is refused (exit 64): $(cat "$work/usage.err")"

if [ "$(id -u)" -ne 0 ]; then
  echo "SKIP: not root: no network namespace of its own (unshare -n), so the client is not run against respgated"
  exit 77
fi
cat >"$work/respgated.toml" <<'TOML'
[daemon]
room_id = "example"
TOML
cat >"$work/run.sh" <<'RUN'
# In the new network namespace: nothing but loopback.
set -u
ip link set lo up
"$RESPGATED" --config "$WORK/respgated.toml" >"$WORK/daemon.log" 2>&1 &
daemon=$!
"$CLIENT" --room example --deadline-ms 150 --duration-s 20 >"$WORK/client.log" 2>&1 &
client=$!
for _ in $(seq 1 1500); do grep -q '^decision seq=' "$WORK/client.log" && break; sleep 0.01; done
sleep 0.5
lines=$(wc -l <"$WORK/client.log")
kill -KILL $daemon
killed=$(date +%s%N)
wait $daemon 2>/dev/null
for _ in $(seq 1 300); do tail -n +$((lines + 1)) "$WORK/client.log" | grep -q '^HOLD: ' && break; sleep 0.005; done
echo "$lines $((($(date +%s%N) - killed) / 1000000))" >"$WORK/kill.txt"
kill -TERM $client
wait $client
RUN
RESPGATED="$prefix/$bindir/respgated" CLIENT=$client WORK=$work timeout 60 unshare -n bash "$work/run.sh"
show() { echo "--- client:"; sed 's/^/   /' "$work/client.log"; echo "--- daemon (last 15 lines):"; tail -15 "$work/daemon.log" | sed 's/^/   /'; }
[ -s "$work/kill.txt" ] || { show; die "the run did not finish"; }
read -r lines hold_ms <"$work/kill.txt"
head -n "$lines" "$work/client.log" | grep -q '^decision seq=' || { show; die "the client printed no decision before the daemon was killed"; }
echo "ok:   the client printed a decision: $(grep -m1 '^decision seq=' "$work/client.log")"
after=$(tail -n +$((lines + 1)) "$work/client.log" | grep -m1 '^HOLD: ' | grep -v '^HOLD: stopping')
[ -n "$after" ] || { show; die "no HOLD after respgated was killed"; }
[ "$hold_ms" -le 1000 ] || { show; die "HOLD came $hold_ms ms after the kill (more than 1 s)"; }
echo "ok:   after SIGKILL of respgated, within about $hold_ms ms: $after"
echo "linac client: all checks passed"
