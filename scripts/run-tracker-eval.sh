#!/usr/bin/env bash
# The tracker's offline evaluation: installs the packages, builds, then runs the tracker
# (endoservo-track) on a generated sequence, grey and colour, and on the public sequences when
# they are present beside the tree (../shared/data, or $ENDOSERVO_DATA_DIR), printing the
# metrics and writing boxes and precision/success plots.
#
#   scripts/run-tracker-eval.sh                 # output in ./tracker-eval-output
#   OUTPUT_DIR=/tmp/run scripts/run-tracker-eval.sh
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
build_dir=${BUILD_DIR:-$here/build}
out_dir=${OUTPUT_DIR:-$PWD/tracker-eval-output}
data_dir=${ENDOSERVO_DATA_DIR:-$here/../shared/data}

"$here/scripts/install-deps.sh"
BUILD_DIR="$build_dir" "$here/scripts/build.sh"

track="$build_dir/bin/endoservo-track"
mkdir -p "$out_dir"
echo "run-tracker-eval: output in $out_dir"

for mode in grey colour; do
  name="synthetic_$mode"
  flags=()
  [ "$mode" = colour ] && flags+=(--synthetic-colour)
  echo "== $name: generated 640x480 sequence, 40x40 target moving and scaling on noise"
  "$track" --synthetic "${flags[@]}" --synthetic-size 640x480 --synthetic-frames 300 \
    --out "$out_dir/$name/boxes.txt" --plots "$out_dir/$name/plots"
done

if [ -d "$data_dir" ]; then
  for mode in colour grey; do
    flags=()
    [ "$mode" = grey ] && flags+=(--grey)
    echo "== public sequences in $data_dir, $mode"
    "$track" "$data_dir" "${flags[@]}" --out "$out_dir/public_$mode/boxes" \
      --plots "$out_dir/public_$mode/plots"
  done
else
  echo "run-tracker-eval: no public sequences at $data_dir (set ENDOSERVO_DATA_DIR to use them)"
fi
echo "run-tracker-eval: boxes and plots (precision.png, success.png, *.csv) written under $out_dir"
