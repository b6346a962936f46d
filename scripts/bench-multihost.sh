#!/usr/bin/env bash
# The master link across the lab's hosts (a benchmark; the same run is the ctest test
# multihost_netem): the four hosts of scripts/multihost.sh in the vcan guest, an auto run to a
# target across them (the tracked tip's distance to it, the arrival), netem on the master's
# link at each setting (delay 0, 50, 150, 300 ms with jitter, loss 1 % and
# 5 %), then per setting the one-way delay the terminal measured (p50 / max), the master ->
# RPDO delay of the setting's dead-man press (the master's stamp to the first moving RPDO on
# the terminal's vcan0, candump's kernel timestamp: every host shares the guest's clock), the
# link warnings, and the stop with its timing; and the round trip the master measured from the
# terminal's echo. The guest is emulated (TCG, two CPUs): its stalls are in the figures.
#
#   scripts/bench-multihost.sh            BUILD_DIR (default build); the logs stay in
#                                         BUILD_DIR/bench-multihost/
#
# Needs endoservo-servo, endoservo-sim, endoservo-vdrive and multihost_check built.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
build_dir=$(cd "${BUILD_DIR:-$here/build}" && pwd)
out=$build_dir/bench-multihost
mkdir -p "$out"
exec "$here/scripts/vcan-guest.sh" --cwd "$build_dir" --share "$build_dir" --timeout 280 --cpus 2 --memory 1536 -- \
  "$here/tests/multihost/run_multihost.sh" "$build_dir/bin" "$out" 20
