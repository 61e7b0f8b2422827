#!/usr/bin/env bash
# Installs the Debian 12 packages that Axcam's build, tests, cross targets,
# fuzzing and benchmarks need. Run as root (or with sudo available).
#   tools/install-deps.sh          everything `make demo`, `make test`, `make fuzz` and
#                                  `make bench` need (OpenCV: image files in the host
#                                  tool, and the peer the benchmarks measure against)
set -euo pipefail

packages=(
  build-essential make pkg-config libcmocka-dev
  gcc-arm-none-eabi binutils-arm-none-eabi libnewlib-arm-none-eabi
  gcc-aarch64-linux-gnu libc6-dev-arm64-cross libcmocka-dev:arm64
  qemu-user-static qemu-system-arm
  clang-14 libclang-rt-14-dev
  g++ libceres-dev nlohmann-json3-dev libopencv-dev libgpiod-dev linux-libc-dev python3
)
# The rig benchmark's peer only (tools/bench/rig_vs_mrcal.py).
bench_packages=(mrcal python3-mrcal)
case "${1:-}" in
  "") ;;
  --bench) packages+=("${bench_packages[@]}") ;;
  *) echo "usage: tools/install-deps.sh [--bench]" >&2; exit 2 ;;
esac

as_root() { if [ "$(id -u)" -eq 0 ]; then "$@"; else sudo "$@"; fi; }

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ "${#missing[@]}" -eq 0 ]; then
  echo "install-deps: all packages present"
  exit 0
fi
echo "install-deps: installing ${missing[*]}"
dpkg --print-foreign-architectures | grep -qx arm64 || as_root dpkg --add-architecture arm64
export DEBIAN_FRONTEND=noninteractive
as_root apt-get -o DPkg::Lock::Timeout=900 update -q
as_root apt-get -o DPkg::Lock::Timeout=900 install -y -q --no-install-recommends "${missing[@]}"
