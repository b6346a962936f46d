#!/usr/bin/env bash
# Fuzzes every target of tests/fuzz with libFuzzer for SECONDS each (default 10), after building
# with clang (ASan + UBSan + libFuzzer) into its own folder, only the fuzz targets and the
# libraries they need. Prints one line per target:
#   fuzz TARGET execs=N crashes=M
# and exits 1 if any target crashed. New coverage-increasing inputs go to the work corpus in
# the build folder (the seeds in tests/fuzz/corpus/ stay as they are); a crashing input is
# written to BUILD/crashes/TARGET/ -- copy it into tests/fuzz/corpus/TARGET/ once fixed, so the
# normal build replays it as a regression input (ctest -L fuzz).
#   scripts/fuzz.sh [SECONDS]      FUZZ_TARGETS="config can_frames" to run a subset,
#                                  FUZZ_BUILD_DIR (default build-fuzz), FUZZ_RUNS=N to stop
#                                  each target after N executions instead of a time.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
seconds=${1:-10}
build_dir=${FUZZ_BUILD_DIR:-$here/build-fuzz}
all_targets=(lcm_messages frame_codec can_frames canopen_master canopen_drive config box_files sequence dicom)
read -r -a targets <<< "${FUZZ_TARGETS:-${all_targets[*]}}"

launcher=()
command -v ccache > /dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
# -O1: the usual fuzzing trade-off (fast enough, quick to build, precise reports).
mkdir -p "$build_dir"
cmake -S "$here" -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_FLAGS_DEBUG="-O1 -g" \
  -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ -DENDOSERVO_FUZZ=ON "${launcher[@]}" > "$build_dir/configure.log" 2>&1 ||
  { cat "$build_dir/configure.log"; exit 2; }
cmake --build "$build_dir" -j "$(nproc)" --target "${targets[@]/#/fuzz_}" > "$build_dir/build.log" 2>&1 ||
  { tail -50 "$build_dir/build.log"; exit 2; }

limit=(-max_total_time="$seconds")
[ -n "${FUZZ_RUNS:-}" ] && limit=(-runs="$FUZZ_RUNS")
failed=0
for t in "${targets[@]}"; do
  work="$build_dir/corpus/$t"
  crashes="$build_dir/crashes/$t"
  mkdir -p "$work" "$crashes"
  log="$build_dir/fuzz_$t.log"
  set +e
  # detect_leaks=0: libFuzzer's leak check runs per input and yaml-cpp/OpenCV keep caches
  # that look like leaks to it; the ASan build of the test suite checks leaks instead.
  # max_malloc_fill_size=0, quarantine_size_mb=32: ASan's 0xbe fill of every allocation and its
  # 256 MB quarantine (every allocation on a fresh page, a page fault each) took a quarter of
  # the time of the targets that build a drive or a master per input; a use after free is
  # still caught within the last 32 MB freed.
  ASAN_OPTIONS=detect_leaks=0:allocator_may_return_null=1:max_malloc_fill_size=0:quarantine_size_mb=32 UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 \
    "$build_dir/bin/fuzz_$t" "${limit[@]}" -timeout=20 -rss_limit_mb=2048 -max_len=65536 \
    -print_final_stats=1 -artifact_prefix="$crashes/" "$work" "$here/tests/fuzz/corpus/$t" > "$log" 2>&1
  rc=$?
  set -e
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  n_crashes=$(find "$crashes" -type f | wc -l)
  echo "fuzz $t execs=${execs:-0} crashes=$n_crashes"
  if [ "$rc" -ne 0 ] || [ "$n_crashes" -ne 0 ]; then
    failed=1
    grep -m3 -E "ERROR|runtime error|terminate|Test unit written" "$log" | sed 's/^/  /' || true
  fi
done
exit $failed
