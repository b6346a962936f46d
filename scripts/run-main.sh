#!/usr/bin/env bash
# The first command: installs the packages the main job needs, builds the one program it runs
# (endoservo-servo), then runs the main job: the phantom simulator and the servo app together
# (endoservo-servo --sim), the wire tip advanced through the bifurcation into the chosen branch
# to a target (about a minute in real time), ending with a summary, plots and an LCM log of
# the run (see README.md, "What you see"). The tests and benchmarks are built by
# scripts/run-tests.sh.
#
#   scripts/run-main.sh                      # upper branch (task A), output in ./closed-loop-run
#   ROUTE=task_b OUT=/tmp/run scripts/run-main.sh
#   FAST=1 scripts/run-main.sh               # simulated time: a few seconds
#   BUILD_DIR=/tmp/b scripts/run-main.sh     # another build folder
# Arguments go to endoservo-servo (e.g. --set sim.phantom=sidewall_aneurysm).
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
"$here/scripts/install-deps.sh" main
configure=()
# The lcm-spy jar needs a JDK, which only the test command installs.
command -v javac >/dev/null || configure+=(-DENDOSERVO_LCM_JAVA=OFF)
BUILD_TARGETS=endoservo-servo "$here/scripts/build.sh" "${configure[@]}"
SKIP_SETUP=1 exec "$here/scripts/run-closed-loop.sh" "$@"
