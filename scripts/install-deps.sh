#!/usr/bin/env bash
# Installs every package endoservo needs to build, run and test, from Debian 12 only.
# Run as root (or with sudo). Skips apt when everything is already installed.
set -euo pipefail
packages=(
  build-essential cmake ninja-build pkg-config git
  libvisp-dev libopencv-dev libopencv-contrib-dev libeigen3-dev
  liblcm-dev liblcm-bin liblcm-java libjchart2d-java default-jdk-headless
  libyaml-cpp-dev libcli11-dev libspdlog-dev libfmt-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  can-utils iproute2 qemu-system-x86 busybox-static xz-utils
  xvfb xdotool x11-apps libevdev-dev
  clang libclang-rt-14-dev libomp-dev  # scripts/fuzz.sh: libFuzzer with ASan/UBSan (ViSP adds -fopenmp)
)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "install-deps: installing ${missing[*]}"
  SUDO=""
  [ "$(id -u)" -eq 0 ] || SUDO=sudo
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${missing[@]}"
else
  echo "install-deps: all packages present"
fi
