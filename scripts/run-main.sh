#!/usr/bin/env bash
# The README's first command: installs the packages, builds, then runs the main job on its
# embedded default: the phantom simulator and the servo app together (endoservo-servo --sim), the
# wire tip advanced semi-autonomously through the bifurcation into the chosen branch to a target
# (about a minute in real time), ending with a summary (time to target, final error in px,
# largest force, any stop and why), plots and a recorded LCM log of the run.
#
#   scripts/run-main.sh                      # upper branch (task A), output in ./closed-loop-run
#   ROUTE=task_b OUT=/tmp/run scripts/run-main.sh
#   FAST=1 scripts/run-main.sh               # simulated time: a few seconds
# The tracker's offline evaluation on recorded sequences is scripts/run-tracker-eval.sh.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
"$here/scripts/install-deps.sh"
"$here/scripts/build.sh"
SKIP_SETUP=1 exec "$here/scripts/run-closed-loop.sh" "$@"
