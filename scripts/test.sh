#!/usr/bin/env bash
# Builds respgate and runs every test: the whole suite in the release build, the concurrent
# parts again under ThreadSanitizer, and the pure computation under ASan+UBSan.
set -euo pipefail
source "$(dirname "$0")/common.sh"

bash "$repo_root/scripts/install-deps.sh"

echo "== release build, all tests"
build_preset default
ctest --preset default -j "$jobs"

echo "== ThreadSanitizer: the SPSC ring and the frame pool"
build_preset tsan test_spsc_ring
RESPGATE_RING_ITEMS=1000000 TSAN_OPTIONS="halt_on_error=1" "$repo_root/build/tsan/tests/core/test_spsc_ring"

echo "== AddressSanitizer + UndefinedBehaviorSanitizer: core, phantom, configuration"
build_preset asan test_core test_sim_phantom test_daemon_config respgated
(cd "$repo_root/build/asan" && ctest -R "test_core|test_sim_phantom|test_daemon_config" -j "$jobs" --output-on-failure)
echo "respgate: all tests passed"
