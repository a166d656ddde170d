# Shared by the scripts: paths and the loopback-only DDS configuration.
# shellcheck shell=bash
repo_root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
# DDS stays on loopback: every script and test points Cyclone at the project's configuration.
export CYCLONEDDS_URI="file://${repo_root}/config/cyclonedds-loopback.xml"
jobs=$(nproc 2>/dev/null || echo 2)

build_preset() {  # build_preset PRESET [targets...]
  local preset=$1; shift
  cmake --preset "$preset" -S "$repo_root" >/dev/null
  if [ $# -gt 0 ]; then
    cmake --build --preset "$preset" -j "$jobs" --target "$@"
  else
    cmake --build --preset "$preset" -j "$jobs"
  fi
}
