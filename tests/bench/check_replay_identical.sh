#!/usr/bin/env bash
# Do a change's replay CSVs equal the ones before it, byte for byte?
#   check_replay_identical.sh record DIR   phantom sessions into DIR and their CSVs (the baseline)
#   check_replay_identical.sh check DIR    replays DIR's sessions again and compares (cmp)
# Sessions (kept outside the repository: they are large): 160x160 and 200x200 for 60 s,
# 640x480 for 20 s. Uses the tools of build/default (BUILD overrides). Exit 0: all identical.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/../../scripts/common.sh"
build=${BUILD:-$repo_root/build/default}
ctl=$build/daemon/respgatectl/respgatectl
sim=$build/tests/tools/respgate-sim-session
sessions=("160x160:60" "200x200:60" "640x480:20")

mode=${1:?record or check}
dir=${2:?a directory}
mkdir -p "$dir"

replay() {  # replay NAME OUT.csv
  "$ctl" replay "$dir/$1.rgrec" --csv "$2" 2>"$2.log"
}

status=0
for s in "${sessions[@]}"; do
  size=${s%%:*} seconds=${s##*:}
  name="sim-$size-${seconds}s"
  case $mode in
    record)
      [ -f "$dir/$name.rgrec" ] ||
        "$sim" --out "$dir/$name.rgrec" --seconds "$seconds" --width "${size%x*}" --height "${size#*x}"
      replay "$name" "$dir/$name.baseline.csv"
      echo "$name: baseline $(wc -l <"$dir/$name.baseline.csv") lines"
      ;;
    check)
      replay "$name" "$dir/$name.now.csv"
      if cmp -s "$dir/$name.baseline.csv" "$dir/$name.now.csv"; then
        echo "$name: identical"
      else
        echo "$name: DIFFERENT ($(cmp "$dir/$name.baseline.csv" "$dir/$name.now.csv" 2>&1 | head -1))"
        status=1
      fi
      ;;
    *) echo "usage: $0 record|check DIR" >&2; exit 2 ;;
  esac
done
exit $status
