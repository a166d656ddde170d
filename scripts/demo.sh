#!/usr/bin/env bash
# Runs respgated on its embedded default, the simulated breathing phantom, and shows what it
# does with `respgatectl monitor`: per-region signals, breathing rate, gate state and hold
# reasons, frame rate, latency. Builds first if needed. Ends on Ctrl-C or after --duration.
#   scripts/demo.sh [--duration SECONDS]
set -euo pipefail
source "$(dirname "$0")/common.sh"

duration=0
while [ $# -gt 0 ]; do
  case "$1" in
    --duration) duration=$2; shift 2 ;;
    --duration=*) duration=${1#*=}; shift ;;
    -h|--help) sed -n '2,6p' "$0"; exit 0 ;;
    *) echo "demo: unknown argument '$1' (try --help)" >&2; exit 2 ;;
  esac
done

bash "$repo_root/scripts/install-deps.sh"
build_preset default respgated respgatectl >/dev/null
bin="$repo_root/build/default/daemon"
log=$(mktemp /tmp/respgated-demo.XXXXXX.log)

# The built-in configuration, armed at start so the simulated beam can be seen gating; the
# session is recorded (signals and decisions) under build/sessions.
sessions="$repo_root/build/sessions"
"$bin/respgated/respgated" --arm-at-start --record-dir "$sessions" >"$log" 2>&1 &
daemon=$!
stop() {
  kill -TERM "$daemon" 2>/dev/null || true
  wait "$daemon" 2>/dev/null || true
  echo; echo "respgated log ($log):"; tail -n 5 "$log"
  newest=$(ls -t "$sessions"/*.rgrec 2>/dev/null | head -n 1)
  if [ -n "$newest" ]; then
    echo "session recorded (signals and decisions) to $newest"
    echo "plot it with: /usr/bin/python3 scripts/plot_session.py $newest"
    echo "(with recording.frames = true the file also replays: respgatectl replay FILE --csv OUT)"
  fi
}
trap stop EXIT
trap 'exit 0' INT TERM

echo "respgated started (pid $daemon): simulated phantom, built-in configuration, armed for the demo."
echo "The gate learns the end-exhale baseline for 12 s, then the beam follows the window. Ctrl-C ends."
echo "DDS Security is OFF: a loopback demo (a site runs secured, README \"Deploying on a network\")."
monitor_args=(monitor)
[ "$duration" != 0 ] && monitor_args+=(--duration "$duration")
"$bin/respgatectl/respgatectl" "${monitor_args[@]}" || true
