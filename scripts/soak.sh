#!/usr/bin/env bash
# The soak (a benchmark, not a CI test): the main job in real time with a random fault of the
# fault matrix every minute, for MINUTES minutes (default 30), in one bench_soak process (see
# tests/benchmarks/soak/bench_soak.cpp for the faults and what each must end in). Prints one
# line per fault, then the counts by kind (state and reason as expected, the operator told:
# y/n), errors and the RSS at the start, the end and its largest, every period's lateness
# beside cyclictest's floor measured at the same time (rt-tests; --no-floor without it); then
# whether the process crashed (killed by a signal) or not. Exit status: bench_soak's (0 = every fault as expected).
#   scripts/soak.sh [MINUTES]        BUILD_DIR (default build), SOAK_SEED (default 1),
#                                    SOAK_SLOT_S (default 60), extra args to bench_soak after --.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
minutes=${1:-30}
[ $# -gt 0 ] && shift
[ "${1:-}" = -- ] && shift
build_dir=${BUILD_DIR:-$here/build}
slot_s=${SOAK_SLOT_S:-60}
slots=$(awk -v m="$minutes" -v s="$slot_s" 'BEGIN { n = int(m * 60 / s); print (n < 1 ? 1 : n) }')
cmake --build "$build_dir" --target bench_soak > /dev/null
set +e
"$build_dir/bin/bench_soak" --slots "$slots" --slot-s "$slot_s" --seed "${SOAK_SEED:-1}" "$@"
rc=$?
set -e
if [ "$rc" -gt 128 ]; then
  echo "soak: CRASHED (bench_soak killed by signal $((rc - 128)))"
else
  echo "soak: crashes 0 (bench_soak exited with status $rc)"
fi
exit "$rc"
