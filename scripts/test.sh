#!/usr/bin/env bash
# Builds respgate and runs every test: the whole suite in the release build, the concurrent
# parts again under ThreadSanitizer, and the pure computation under ASan+UBSan.
set -euo pipefail
source "$(dirname "$0")/common.sh"

bash "$repo_root/scripts/install-deps.sh"

echo "== release build, all tests"
build_preset default
ctest --preset default -j "$jobs"

echo "== ThreadSanitizer: the SPSC ring and the frame pool, the UVC frame source (its transport thread and the reader)"
build_preset tsan test_spsc_ring test_uvc_frame_source
RESPGATE_RING_ITEMS=1000000 TSAN_OPTIONS="halt_on_error=1" "$repo_root/build/tsan/tests/core/rt/test_spsc_ring"
TSAN_OPTIONS="halt_on_error=1" "$repo_root/build/tsan/tests/drivers/usb/test_uvc_frame_source"

echo "== AddressSanitizer + UndefinedBehaviorSanitizer: the pure computation (core), the phantom, the USB descriptor parser and probe/commit"
asan_tests=(test_ray_table test_couch_detection test_couch_recheck test_region_signals test_region_signal_parts test_sim_phantom test_filters test_tof test_gate test_breathing_cycles test_shallow_and_odd_breathing test_breath_to_breath_variation test_breath_hold test_beam_permit test_uvc_descriptors test_uvc_descriptors_cameras test_usb_configuration_bytes test_uvc_probe_commit)
build_preset asan "${asan_tests[@]}"
(cd "$repo_root/build/asan" && ctest -R "^($(IFS='|'; echo "${asan_tests[*]}"))\$" -j "$jobs" --output-on-failure)
echo "== libFuzzer (clang, ASan+UBSan): the recording reader 30 s, the UVC payload parser and assembler 20 s, the UVC descriptor parser and the probe/commit decoder 10 s each"
cmake -S "$repo_root/tests/fuzz" -B "$repo_root/build/fuzz" -DCMAKE_CXX_COMPILER=/usr/bin/clang++ >/dev/null
cmake --build "$repo_root/build/fuzz" -j "$jobs"
"$repo_root/tests/fuzz/run_fuzz.sh" "$repo_root/build/fuzz" 30 20 10
echo "respgate: all tests passed"
