#!/bin/bash
# The sessions the Python tests read, made as a site makes them: a phantom session
# (respgate-sim-session) run through respgated --replay with recording on, once
# gating on amplitude and once on phase (its window not the default one), and the offline
# replay CSVs of the same file with the same configurations.
#   make_sessions.sh BUILD_DIR OUT_DIR
# OUT_DIR/amplitude/*.rgrec, OUT_DIR/phase/*.rgrec, OUT_DIR/amplitude.csv, OUT_DIR/phase.csv,
# OUT_DIR/sim.rgrec (frames and truth only, no decisions).
set -euo pipefail
build=$1
out=$2
: "${CYCLONEDDS_URI:?CYCLONEDDS_URI must point at the loopback configuration}"
# A domain of its own, so that parallel tests' daemons do not meet this one.
export RESPGATE_DDS_DOMAIN=$((150 + $$ % 50))
rm -rf "$out"
mkdir -p "$out"
"$build/tests/tools/respgate-sim-session" --out "$out/sim.rgrec" --seconds 40 --width 120 --height 90 2>/dev/null
# Frames recorded in the amplitude session only: the phase session's readers need its decisions.
printf '[daemon]\nrealtime = false\n[recording]\nframes = true\n' >"$out/amplitude.toml"
printf '[daemon]\nrealtime = false\n[recording]\nframes = false\n[gate]\nmode = "phase"\nphase_lower = 0.4\nphase_upper = 0.7\n' \
  >"$out/phase.toml"
# The amplitude session records frames: replayed at the recorded pace (40 s), since a fast
# replay outruns the disk and the daemon then leaves frames unrecorded, as it must for a live
# camera. The phase session records decisions only, which a fast replay waits for.
for mode in amplitude phase; do
  pace=()
  [ "$mode" = phase ] && pace=(--replay-fast)
  "$build/daemon/respgated/respgated" --config "$out/$mode.toml" --replay "$out/sim.rgrec" "${pace[@]}" \
    --arm-at-start --skip-duplicate-check --record-dir "$out/$mode" >"$out/$mode.log" 2>&1 ||
    { echo "make_sessions.sh: respgated ($mode) failed:" >&2; tail -n 20 "$out/$mode.log" >&2; exit 1; }
  "$build/daemon/respgatectl/respgatectl" replay "$out/sim.rgrec" --config "$out/$mode.toml" \
    --csv "$out/$mode.csv" 2>>"$out/$mode.log"
done
ls "$out"/amplitude/*.rgrec "$out"/phase/*.rgrec >/dev/null
