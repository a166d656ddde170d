#!/usr/bin/env bash
# Bounded libFuzzer runs: the recording reader (seed corpus written by the real writer) for
# SECONDS (default 30), then the UVC payload parser and frame assembler (seeds from uvc_seeds)
# for UVC_SECONDS (default 20), then the UVC descriptor parser (seeds: real cameras' descriptors)
# for DESCRIPTOR_SECONDS (default 10), then the UVC probe/commit decoder and stream choice for
# DESCRIPTOR_SECONDS too, each from its seeds in a scratch corpus. Fails on any crash, sanitizer
# report, broken invariant, slow input (-timeout), or allocation over -malloc_limit_mb; the
# input that did it is kept as BUILD_DIR/crash-* (or leak-*, timeout-*, ...).
#   tests/fuzz/run_fuzz.sh BUILD_DIR [SECONDS] [UVC_SECONDS] [DESCRIPTOR_SECONDS]
set -euo pipefail
build=$(cd "$1" && pwd)
seconds=${2:-30}
uvc_seconds=${3:-20}
descriptor_seconds=${4:-10}
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
work=$(mktemp -d /tmp/respgate_fuzz.XXXXXX)
trap 'rm -rf "$work"' EXIT

# fuzz TARGET SECONDS SEEDS_DIR [libFuzzer options...]: TARGET from SEEDS_DIR in a scratch
# corpus for SECONDS; its log is BUILD_DIR/TARGET.log. Exits the script on a failure.
fuzz() {
  local target=$1 secs=$2 seeds=$3
  shift 3
  local corpus="$work/$target-corpus" log="$build/$target.log"
  mkdir -p "$corpus"
  if ! "$build/$target" "$corpus" "$seeds" -max_total_time="$secs" -max_len=4096 -timeout=10 -rss_limit_mb=1024 \
    -artifact_prefix="$build/" -print_final_stats=1 "$@" >"$log" 2>&1; then
    tail -n 60 "$log" >&2
    echo "$target failed (log: $log)" >&2
    exit 1
  fi
  grep -E '^(#[0-9]+[[:space:]]+DONE|Done |stat::(number_of_executed_units|average_exec_per_sec|new_units_added|peak_rss_mb))' "$log" || true
  echo "$target: $(ls "$corpus" | wc -l) inputs in the corpus after ${secs}s"
}

# Inputs up to 4 KiB (allowed at once: -len_control=0; the seeds are 0.3-0.7 KiB) hold several
# records. The reader's buffer stays near the input's size: 64 MiB for one allocation is far
# more than it needs, and far less than the limits' largest record (128 MiB).
"$build/recording_seeds" "$work/seeds"
fuzz fuzz_recording_reader "$seconds" "$work/seeds" -len_control=0 -malloc_limit_mb=64 -dict="$here/recording.dict"

# The UVC layers: inputs up to 4 KiB are tens of payloads; the assembler's one buffer is at most
# 8 x 4 pixels x 4 bytes here, so nothing near the allocation limit is legitimate.
"$build/uvc_seeds" "$work/uvc_seeds"
fuzz fuzz_uvc_payload "$uvc_seconds" "$work/uvc_seeds" -malloc_limit_mb=16

# The descriptor parser: a configuration descriptor is at most 64 KiB (16-bit wTotalLength); the
# cameras' seeds are 0.3-0.9 KiB. It allocates per format and frame, bounded by its limits.
RESPGATE_SOURCE_DIR="$here/../.." "$build/uvc_descriptor_seeds" "$work/descriptor_seeds"
fuzz fuzz_uvc_descriptors "$descriptor_seconds" "$work/descriptor_seeds" -malloc_limit_mb=16

# The probe/commit decoder and the stream choice: the device's answer is at most 48 bytes, the
# choice walks the descriptors of the seeds; nothing near the allocation limit is legitimate.
"$build/uvc_probe_seeds" "$work/probe_seeds"
fuzz fuzz_uvc_probe_commit "$descriptor_seconds" "$work/probe_seeds" -malloc_limit_mb=16
