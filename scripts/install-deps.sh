#!/usr/bin/env bash
# Installs the Debian 12 packages respgate needs to build, test and run, and nothing else.
# Idempotent: packages already present are not touched. Uses sudo when not root.
set -euo pipefail

packages=(
  build-essential cmake pkg-config       # toolchain
  libeigen3-dev                          # core/: linear algebra (plane fits, PCA)
  libusb-1.0-0-dev                       # drivers/: real ToF cameras over USB
  cyclonedds-dev cyclonedds-tools        # ipc/: DDS C API and idlc
  libspdlog-dev                          # daemon/: asynchronous logging
  catch2                                 # tests/: Catch2 v2
  libtomlplusplus-dev                    # daemon/: TOML configuration
  libcli11-dev                           # daemon/: command line
  libopencv-core-dev libopencv-imgproc-dev libopencv-calib3d-dev # respgate-calibrate optical: checkerboard, calibrateCamera
  libsystemd-dev                         # daemon/: sd_notify, watchdog
  zlib1g-dev                             # core/recording: CRC-32 of the session format
  nlohmann-json3-dev                     # core/recording: JSON session header and records
  python3 python3-numpy                  # tests/: independent writer of the recording format
  python3-matplotlib                     # scripts/: plots of sessions and replays
  clang libclang-rt-14-dev               # tests/: libFuzzer target of the recording reader
  clang-format                           # tests/: the source format check (.clang-format)
  util-linux                             # tests/: prlimit (a disk that fills mid-session)
  systemd                                # tests/: systemd-analyze verify of the unit
  openssl                                # scripts/site-pki.sh: the site's DDS Security PKI
  help2man                               # man/: the tools' manual pages from their --help
  dpkg-dev                               # cpack -G DEB: dpkg-shlibdeps computes the package's Depends
  libssl-dev                             # daemon/: SHA-256 (libcrypto) of the effective configuration
  iproute2 nftables iptables iputils-ping # tests/network: namespaces, veth, bridge; loss, partitions, NFQUEUE delay
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0

echo "install-deps: installing ${missing[*]}"
sudo=""
[ "$(id -u)" -eq 0 ] || sudo="sudo"
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -qq
$sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
