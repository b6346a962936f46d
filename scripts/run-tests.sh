#!/usr/bin/env bash
# The README's test command: installs what is needed, builds, runs every test (unit tests, the
# tests on the public sequences, LCM log-replay tests in their own network namespace, and the
# real-bus CAN tests inside a qemu guest with vcan).
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
"$here/scripts/install-deps.sh"
"$here/scripts/build.sh"
# The real-bus CAN tests run in a qemu guest with vcan (this kernel may have no CAN): fetch and
# build its kernel and initramfs once, before ctest starts tests in parallel.
"$here/scripts/vcan-guest.sh" --prepare
build_dir=${BUILD_DIR:-$here/build}
cd "$build_dir"
ctest --output-on-failure -j "$(nproc)" --timeout 600
