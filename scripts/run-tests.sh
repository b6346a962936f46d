#!/usr/bin/env bash
# The README's test command: installs what is needed, builds, runs every test (unit tests, the
# tests on the public sequences, LCM log-replay tests in their own network namespace, and the
# real-bus CAN tests inside a qemu guest with vcan), then every fuzz target for a few seconds
# (scripts/fuzz.sh, clang; FUZZ_SECONDS, 0 skips it).
#
# SANITIZE=address,undefined builds everything with ASan + UBSan into build-asan and runs the
# whole suite there; SANITIZE=thread builds the threaded parts (messaging, CAN bus, CANopen
# master and drive runner, control loop, LCM handlers) with TSan into build-tsan and runs
# them. Both are slow (several times the normal run): not for every CI run.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
"$here/scripts/install-deps.sh"
sanitize=${SANITIZE:-}
# The lcm-spy jar is part of the tests (a build folder first configured by run-main.sh has it off).
configure=(-DENDOSERVO_LCM_JAVA=ON)
if [ -n "$sanitize" ]; then
  case "$sanitize" in
    thread) export BUILD_DIR=${BUILD_DIR:-$here/build-tsan} ;;
    *) export BUILD_DIR=${BUILD_DIR:-$here/build-asan} ;;
  esac
  configure+=(-DCMAKE_BUILD_TYPE=RelWithDebInfo -DENDOSERVO_SANITIZE="$sanitize")
  export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:detect_stack_use_after_return=1:strict_string_checks=1}
  export LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$here/tests/sanitizers/lsan.supp:print_suppressions=0}
  export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
  export TSAN_OPTIONS=${TSAN_OPTIONS:-halt_on_error=1:second_deadlock_stack=1:suppressions=$here/tests/sanitizers/tsan.supp}
fi
build_dir=${BUILD_DIR:-$here/build}
if [ "$sanitize" = thread ]; then
  # The tests of the parts that run threads; each binary runs whole under TSan.
  tsan_tests=(test_messaging test_messaging_trackd test_can test_canopen test_vdrive test_vdrive_master
              test_axes_vdrive test_e2e_canopen test_e2e_sim)
  BUILD_TARGETS="${tsan_tests[*]}" "$here/scripts/build.sh" "${configure[@]}"
  failed=0
  for t in "${tsan_tests[@]}"; do
    if (cd "$build_dir" && "bin/$t" > "$build_dir/tsan_$t.log" 2>&1); then
      echo "tsan $t: clean"
    else
      echo "tsan $t: FAILED (see $build_dir/tsan_$t.log)"
      grep -m5 -E "WARNING: ThreadSanitizer|FAILED|SUMMARY" "$build_dir/tsan_$t.log" | sed 's/^/  /' || true
      failed=1
    fi
  done
  exit $failed
fi
"$here/scripts/build.sh" "${configure[@]}"
# The real-bus CAN tests run in a qemu guest with vcan (this kernel may have no CAN): fetch and
# build its kernel and initramfs once, before ctest starts tests in parallel.
"$here/scripts/vcan-guest.sh" --prepare
cd "$build_dir"
# Sanitized binaries are several times slower: give each test more time.
timeout=600
[ -n "$sanitize" ] && timeout=3000
exclude=()
if [ -n "$sanitize" ]; then
  # Tests labelled deadline assert real-time behaviour (a heartbeat kept in the emulated guest,
  # commands replayed in step with recorded stamps) that a sanitized build is too slow for;
  # they run in the normal build. Said here so the run is not mistaken for the whole suite.
  echo "run-tests: SANITIZE=$sanitize: leaving out the tests labelled deadline:" \
    "$(ctest -N -L deadline | sed -n 's/^ *Test *#[0-9]*: //p' | grep -vx vcan_guest_prepare | tr '\n' ' ')"
  exclude=(-LE deadline)
fi
ctest --output-on-failure -j "$(nproc)" --timeout "$timeout" "${exclude[@]}"
# Every fuzz target for a few seconds (the clang build of the small libraries included), so a
# decoder change that crashes on garbage is caught here; long runs: scripts/fuzz.sh 600.
fuzz_seconds=${FUZZ_SECONDS:-3}
if [ -z "$sanitize" ] && [ "$fuzz_seconds" != 0 ]; then
  "$here/scripts/fuzz.sh" "$fuzz_seconds"
fi
