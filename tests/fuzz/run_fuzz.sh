#!/usr/bin/env bash
# Bounded libFuzzer runs: the recording reader (seed corpus written by the real writer) for
# SECONDS (default 30), then the UVC payload parser and frame assembler (seeds from uvc_seeds)
# for UVC_SECONDS (default 20), then the UVC descriptor parser (seeds: real cameras' descriptors)
# for DESCRIPTOR_SECONDS (default 10), each from its seeds in a scratch corpus. Fails on any crash, sanitizer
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

"$build/recording_seeds" "$work/seeds"
mkdir -p "$work/corpus"
# Inputs up to 4 KiB (allowed at once: -len_control=0; the seeds are 0.3-0.7 KiB) hold several
# records. The reader's buffer stays near the input's size: 64 MiB for one allocation is far
# more than it needs, and far less than the limits' largest record (128 MiB).
log="$build/fuzz.log"
if ! "$build/fuzz_recording_reader" "$work/corpus" "$work/seeds" \
  -max_total_time="$seconds" -max_len=4096 -len_control=0 -timeout=10 -rss_limit_mb=1024 -malloc_limit_mb=64 \
  -dict="$here/recording.dict" -artifact_prefix="$build/" -print_final_stats=1 >"$log" 2>&1; then
  tail -n 60 "$log" >&2
  echo "fuzz_recording_reader failed (log: $log)" >&2
  exit 1
fi
grep -E '^(#[0-9]+[[:space:]]+DONE|Done |stat::(number_of_executed_units|average_exec_per_sec|new_units_added|peak_rss_mb))' "$log" || true
echo "corpus: $(ls "$work/corpus" | wc -l) inputs found in ${seconds}s"

# The UVC layers: inputs up to 4 KiB are tens of payloads; the assembler's one buffer is at most
# 8 x 4 pixels x 4 bytes here, so nothing near the allocation limit is legitimate.
"$build/uvc_seeds" "$work/uvc_seeds"
mkdir -p "$work/uvc_corpus"
uvc_log="$build/fuzz_uvc.log"
if ! "$build/fuzz_uvc_payload" "$work/uvc_corpus" "$work/uvc_seeds" \
  -max_total_time="$uvc_seconds" -max_len=4096 -timeout=10 -rss_limit_mb=1024 -malloc_limit_mb=16 \
  -artifact_prefix="$build/" -print_final_stats=1 >"$uvc_log" 2>&1; then
  tail -n 60 "$uvc_log" >&2
  echo "fuzz_uvc_payload failed (log: $uvc_log)" >&2
  exit 1
fi
grep -E '^(#[0-9]+[[:space:]]+DONE|Done |stat::(number_of_executed_units|average_exec_per_sec|new_units_added|peak_rss_mb))' "$uvc_log" || true
echo "uvc corpus: $(ls "$work/uvc_corpus" | wc -l) inputs found in ${uvc_seconds}s"

# The descriptor parser: a configuration descriptor is at most 64 KiB (16-bit wTotalLength); the
# cameras' seeds are 0.3-0.9 KiB. It allocates per format and frame, bounded by its limits.
RESPGATE_SOURCE_DIR="$here/../.." "$build/uvc_descriptor_seeds" "$work/descriptor_seeds"
mkdir -p "$work/descriptor_corpus"
descriptor_log="$build/fuzz_uvc_descriptors.log"
if ! "$build/fuzz_uvc_descriptors" "$work/descriptor_corpus" "$work/descriptor_seeds" \
  -max_total_time="$descriptor_seconds" -max_len=4096 -timeout=10 -rss_limit_mb=1024 -malloc_limit_mb=16 \
  -artifact_prefix="$build/" -print_final_stats=1 >"$descriptor_log" 2>&1; then
  tail -n 60 "$descriptor_log" >&2
  echo "fuzz_uvc_descriptors failed (log: $descriptor_log)" >&2
  exit 1
fi
grep -E '^(#[0-9]+[[:space:]]+DONE|Done |stat::(number_of_executed_units|average_exec_per_sec|new_units_added|peak_rss_mb))' "$descriptor_log" || true
echo "descriptor corpus: $(ls "$work/descriptor_corpus" | wc -l) inputs found in ${descriptor_seconds}s"
