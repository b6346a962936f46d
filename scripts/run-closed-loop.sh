#!/usr/bin/env bash
# The main job: the simulator and the servo app together in one process (endoservo-servo
# --sim). The phantom of the paper renders 1024x1024 fluoroscopy-like frames; the slave's two
# axes are virtual CiA 402 drives on an in-process CAN bus (this kernel has no CAN), driven by
# the real CANopen master; the tracker follows the wire tip, the visual servo advances it
# semi-autonomously (the simulated operator holds the dead-man) through the bifurcation into
# the chosen branch to a target, under the safety supervisor. Real time: about a minute.
# Environment: BUILD_DIR (build folder), SKIP_SETUP=1 (no install, no build), OUT (output
# folder), FAST=1 (simulated time), ROUTE (task_a or task_b).
#
# Prints a summary (time to target, final error in px, largest force, any stop and why) and
# writes, in ${OUT:-closed-loop-run}/: summary.txt, plots.png with samples.csv, marks.csv and
# plots.gp beside it (tip error, force, axis velocities over time, stops and bifurcations
# marked) and run.lcmlog (every message of the run, LCM log format: lcm-logplayer replays it,
# lcm-spy decodes it with the project's jar, see docs/messaging.md).
#
#   scripts/run-closed-loop.sh                       # upper branch (task A)
#   ROUTE=task_b scripts/run-closed-loop.sh          # lower branch (task B)
#   FAST=1 scripts/run-closed-loop.sh                # simulated time (same CANopen stack): seconds
#   scripts/run-closed-loop.sh --set servo.limits.max_push_mm_s=5    # any config override
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
if [ -z "${SKIP_SETUP:-}" ]; then
  "$here/scripts/install-deps.sh" main
  configure=()
  command -v javac >/dev/null || configure+=(-DENDOSERVO_LCM_JAVA=OFF)  # the lcm-spy jar needs a JDK
  BUILD_TARGETS=endoservo-servo "$here/scripts/build.sh" "${configure[@]}"
fi
build_dir=${BUILD_DIR:-$here/build}
app="$build_dir/bin/endoservo-servo"
[ -x "$app" ] || { echo "run-closed-loop: $app is missing: the build did not produce it" >&2; exit 1; }
out=${OUT:-$PWD/closed-loop-run}
args=(--sim --route "${ROUTE:-task_a}" --out "$out")
if [ -n "${FAST:-}" ]; then args+=(--sim-time); fi
# The log goes through LCM's file:// provider, so no multicast route is needed; --lcm (live
# publishing as well) would need one: run it under scripts/netns-run.sh on a machine without.
exec "$app" "${args[@]}" "$@"
