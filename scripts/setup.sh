#!/usr/bin/env bash
# Installs, by Debian package name, everything devo builds, tests and benchmarks with.
# Idempotent: when every package is already there it prints nothing and returns at once.
set -euo pipefail

PACKAGES=(
  build-essential cmake ninja-build ccache pkg-config git
  libeigen3-dev libopencv-dev libceres-dev
  libpcl-dev mpi-default-dev liboctomap-dev
  libtorch-dev libgloo-dev python3-torch python3-torchvision
  libcli11-dev libyaml-cpp-dev libspdlog-dev libfmt-dev nlohmann-json3-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libgoogle-perftools-dev libsleef-dev libdnnl-dev
  libplplot-dev plplot-driver-cairo
  clang libclang-rt-14-dev clang-format clang-tidy
  python3-numpy python3-opencv
)

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
[ ${#missing[@]} -eq 0 ] && exit 0

echo "setup: installing ${#missing[@]} Debian packages: ${missing[*]}"
SUDO=""
[ "$(id -u)" -ne 0 ] && SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
echo "setup: done"
