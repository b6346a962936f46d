#!/usr/bin/env bash
# The multi-host test in the vcan guest: the lab (scripts/multihost.sh) with every netem case,
# then its judgement (multihost_check), which prints each case's figures.
#   run_multihost.sh BIN_DIR OUT_DIR CONTROL_PERIOD_MS
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
bin=$1
out=$2
period_ms=$3
"$here/../../scripts/multihost.sh" "$bin" "$out"
grep -h "master link" "$out/master.log" | tail -1 || true
# The image host's world moved with the drives: it followed the terminal's axis states.
grep -h "world: following\|axis states followed" "$out/image.log" || true
grep -q "world: following" "$out/image.log" || {
  echo "FAIL: the image host's world never followed the drives' axis states (see $out/image.log)"
  exit 1
}
"$bin/multihost_check" "$out" "$period_ms"
