#!/usr/bin/env bash
# Builds outside the presets, as a site would: a plain configure leaves warnings as warnings
# (RESPGATE_WERROR OFF), every preset turns them into errors, and the scene stage (whose
# body geometry once raised GCC 12's false -Wrestrict at -O3) builds at Release (-O3) with
# -Werror. Only that stage is built: the whole tree in every build type is for a developer's
# machine (README: Building and installing), not for the suite's time.
#   check_build_types.sh --source DIR [--cmake CMAKE]
set -uo pipefail

cmake_bin=cmake
while [ $# -gt 0 ]; do
  case "$1" in
    --source) source_dir=$2; shift 2 ;;
    --cmake) cmake_bin=$2; shift 2 ;;
    *) echo "check_build_types.sh: unknown argument $1" >&2; exit 64 ;;
  esac
done
: "${source_dir:?--source DIR is required}"

failures=0
ok() { echo "ok: $*"; }
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }

scratch=$(mktemp -d /tmp/respgate-build-types-XXXXXX)
trap 'rm -rf "$scratch"' EXIT

# 1. A plain configure: warnings are not errors.
if "$cmake_bin" -S "$source_dir" -B "$scratch/plain" -DCMAKE_BUILD_TYPE=Release >"$scratch/plain.log" 2>&1; then
  grep -q '^RESPGATE_WERROR:BOOL=OFF$' "$scratch/plain/CMakeCache.txt" && ok "a plain configure has RESPGATE_WERROR OFF" \
    || fail "a plain configure does not have RESPGATE_WERROR OFF"
else
  fail "cmake -DCMAKE_BUILD_TYPE=Release does not configure:"; tail -20 "$scratch/plain.log"
fi

# 2. Every configure preset sets RESPGATE_WERROR ON (the others inherit it from "default").
presets="$source_dir/CMakePresets.json"
if python3 - "$presets" <<'PY'; then ok "every configure preset has RESPGATE_WERROR ON"; else fail "a preset lacks RESPGATE_WERROR ON"; fi
import json, sys
presets = {p["name"]: p for p in json.load(open(sys.argv[1]))["configurePresets"]}
def werror(p):
    value = p.get("cacheVariables", {}).get("RESPGATE_WERROR")
    if value is not None:
        return value
    parent = p.get("inherits")
    return werror(presets[parent]) if parent else None
bad = [n for n, p in presets.items() if werror(p) != "ON"]
print("presets without RESPGATE_WERROR ON:", bad or "none")
sys.exit(1 if bad else 0)
PY

# 3. Release (-O3) with -Werror: the scene stage builds clean.
if "$cmake_bin" -S "$source_dir" -B "$scratch/o3" -DCMAKE_BUILD_TYPE=Release -DRESPGATE_WERROR=ON >"$scratch/o3.log" 2>&1 &&
  "$cmake_bin" --build "$scratch/o3" --target respgate_scene -j 2 >>"$scratch/o3.log" 2>&1; then
  grep -q -- '-O3' "$scratch/o3/core/CMakeFiles/respgate_scene.dir/flags.make" && ok "respgate_scene builds at -O3 with -Werror" \
    || fail "the Release build of respgate_scene is not at -O3"
else
  fail "respgate_scene does not build at Release with -Werror:"; grep -E "error|warning" "$scratch/o3.log" | head -20
fi

[ "$failures" -eq 0 ] && echo "build types: all checks passed" || { echo "build types: $failures check(s) failed"; exit 1; }
