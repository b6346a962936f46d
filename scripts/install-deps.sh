#!/usr/bin/env bash
# Installs the packages endoservo needs, from Debian 12 only. Run as root (or with sudo); skips
# apt when everything is already installed.
#
#   scripts/install-deps.sh          # everything: build, main job, every test, fuzzing
#   scripts/install-deps.sh main     # what scripts/run-main.sh needs: the build and the main job
set -euo pipefail
# Configuring and building (a plain configure also finds the test frameworks) and the main job
# (gnuplot draws its plots, in DejaVu Sans). GDCM reads C-arm cine runs from DICOM files
# (libs/dicom); libopencv-dev already pulls it in, it is named here because the build needs it.
main_packages=(
  build-essential cmake ninja-build pkg-config git
  libvisp-dev libopencv-dev libopencv-contrib-dev libeigen3-dev
  liblcm-dev liblcm-bin libyaml-cpp-dev libcli11-dev libspdlog-dev libfmt-dev libevdev-dev libgdcm-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  gnuplot-nox fonts-dejavu-core
)
# The tests beyond that: the lcm-spy jar (Java), the real-bus tests' qemu guest and CAN tools,
# cyclictest (rt-tests: the machine's own timing floor beside bench_terminal), the live view's
# X11 tests, the fuzz targets (libFuzzer from clang, with ASan/UBSan; ViSP adds -fopenmp).
test_packages=(
  liblcm-java libjchart2d-java default-jdk-headless
  can-utils iproute2 qemu-system-x86 busybox-static xz-utils rt-tests
  xvfb xdotool x11-apps
  clang libclang-rt-14-dev libomp-dev
)
# The main set leaves Debian's recommended packages out (documentation, extra tools: a third
# of the download); the whole set keeps them, as the tests' machines always had them.
apt_options=()
case "${1:-all}" in
  main) packages=("${main_packages[@]}"); apt_options=(--no-install-recommends) ;;
  all) packages=("${main_packages[@]}" "${test_packages[@]}") ;;
  *) echo "install-deps: unknown set '$1' (main or all)" >&2; exit 2 ;;
esac
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "install-deps: installing ${missing[*]}"
  SUDO=""
  [ "$(id -u)" -eq 0 ] || SUDO=sudo
  $SUDO apt-get update -qq
  # force-unsafe-io: dpkg unpacks without an fsync per file (as Debian's container images do),
  # several times faster on a busy disk; a power cut during the install is then the only risk.
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq -o Dpkg::Options::=--force-unsafe-io \
    "${apt_options[@]}" "${missing[@]}"
else
  echo "install-deps: all packages present"
fi
