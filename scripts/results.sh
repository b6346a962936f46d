#!/usr/bin/env bash
# Runs the benchmarks and writes their output into docs/results/, one Markdown page per
# benchmark plus docs/results/README.md, each stamped with the date, the commit and the machine
# (cores, load average before and after, CPU model, kernel). The pages of docs/ link there:
# figures are generated, never copied by hand. Commit the pages to publish a run.
#
#   scripts/results.sh                 # the short settings: a few minutes on 2 cores
#   scripts/results.sh --long          # the long settings (tens of minutes; the guest's kill-to-stop too)
#   scripts/results.sh --only servo,axes    # some benchmarks only (names as in the table below)
#   BUILD_DIR=build OUT=docs/results   # the build folder (built here unless SKIP_BUILD=1) and output
#
# The benchmarks and their settings, short / long:
#   accuracy   endoservo-track on the shared sequences: OTB figures, colour and grey (ENDOSERVO_DATA_DIR)
#   tracking   bench_tracking: ASMS, KCF, CSRT per frame        1 repetition / 5
#   ablation   bench_tracking_ablation: every world, each addition switched   (long only)
#   servo      bench_servo: frame -> RPDO latency, loop CPU      3 s per rate / 10 s
#   terminal   bench_terminal: lateness, frame -> RPDO, heartbeat under load, beside cyclictest   60 s / 600 s
#   axes       bench_axes: command -> bus latency, 1 kHz gaps    1 s / 3 s
#   transport  bench_messaging_transport over UDP multicast      640x480 30 fps 5 s / 1024x1024 60 fps 60 s
#   arrival    bench_arrival: the main job many times            2 simulated runs / 50 simulated + 20 real time
#   guidance   bench_guidance: operators who err, with and without haptic guidance   3 anatomies, 2 seeds / 8 anatomies, 3 seeds
#   soak       scripts/soak.sh: a fault a minute                 (long only: 30 min)
#   kill       scripts/bench-kill-to-stop.sh in the vcan guest   (long only: 20 kills)
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
build_dir=${BUILD_DIR:-$here/build}
out=${OUT:-$here/docs/results}
data_dir=${ENDOSERVO_DATA_DIR:-$(cd "$here/.." && pwd)/shared/data}
long=0
only=""
while (($#)); do
  case "$1" in
    --long) long=1; shift ;;
    --only) only=$2; shift 2 ;;
    -h|--help) sed -n '2,/^set -euo/p' "$0" | sed '$d; s/^# \{0,1\}//'; exit 0 ;;
    *) echo "results: unknown argument $1 (see --help)" >&2; exit 2 ;;
  esac
done

all=(accuracy tracking ablation servo terminal axes transport arrival guidance soak kill)
long_only=" ablation soak kill "
selected=()
for name in "${all[@]}"; do
  if [ -n "$only" ]; then
    [[ ",$only," == *",$name,"* ]] && selected+=("$name")
  elif ((long)) || [[ "$long_only" != *" $name "* ]]; then
    selected+=("$name")
  fi
done
((${#selected[@]})) || { echo "results: no benchmark selected (names: ${all[*]})" >&2; exit 2; }

target_of() {
  case "$1" in
    accuracy) echo endoservo-track ;; tracking) echo bench_tracking ;; ablation) echo bench_tracking_ablation ;;
    servo) echo bench_servo ;; terminal) echo bench_terminal ;; axes) echo bench_axes ;; transport) echo bench_messaging_transport ;;
    arrival) echo bench_arrival ;; guidance) echo bench_guidance ;; soak) echo bench_soak ;; kill) echo "endoservo-vdrive endoservo-axes" ;;
  esac
}
if [ -z "${SKIP_BUILD:-}" ]; then
  targets=()
  for name in "${selected[@]}"; do read -r -a t <<< "$(target_of "$name")"; targets+=("${t[@]}"); done
  BUILD_TARGETS="${targets[*]}" "$here/scripts/build.sh"
fi

# The command of each benchmark, short or long.
command_of() {
  local bin=$build_dir/bin
  case "$1" in
    accuracy) echo "$bin/endoservo-track $data_dir && echo && echo grey: && $bin/endoservo-track $data_dir --grey" ;;
    tracking) if ((long)); then echo "$bin/bench_tracking"; else echo "$bin/bench_tracking --benchmark_repetitions=1 --benchmark_min_time=0.05"; fi ;;
    ablation) echo "$bin/bench_tracking_ablation" ;;
    servo) echo "$bin/bench_servo $( ((long)) && echo 10 || echo 3)" ;;
    terminal) echo "$here/scripts/netns-run.sh $bin/bench_terminal $( ((long)) && echo 600 || echo 60)" ;;
    axes) echo "$bin/bench_axes --seconds $( ((long)) && echo 3 || echo 1)" ;;
    transport) if ((long)); then echo "$here/scripts/netns-run.sh $bin/bench_messaging_transport --size 1024x1024 --fps 60 --duration-s 60";
               else echo "$here/scripts/netns-run.sh $bin/bench_messaging_transport --size 640x480 --fps 30 --duration-s 5"; fi ;;
    arrival) if ((long)); then echo "$bin/bench_arrival --sim-runs 50 --realtime-runs 20"; else echo "$bin/bench_arrival --sim-runs 2 --realtime-runs 0"; fi ;;
    guidance) if ((long)); then echo "$bin/bench_guidance --anatomies 8 --seeds 3"; else echo "$bin/bench_guidance --anatomies 3 --seeds 2"; fi ;;
    soak) echo "env BUILD_DIR=$build_dir $here/scripts/soak.sh 30" ;;
    kill) echo "env BUILD_DIR=$build_dir $here/scripts/bench-kill-to-stop.sh 20" ;;
  esac
}

load() { cut -d' ' -f1-3 /proc/loadavg; }
commit=$(git -C "$here" rev-parse --short=12 HEAD 2>/dev/null || echo unknown)
git -C "$here" diff --quiet HEAD 2>/dev/null || commit="$commit (with uncommitted changes)"
cpu=$(sed -n 's/^model name[[:space:]]*: //p' /proc/cpuinfo | head -1)
machine="$(nproc) cores ($cpu), $(free -g | awk '/^Mem:/ { print $2 " GiB" }'), kernel $(uname -r)"
settings=$( ((long)) && echo long || echo short)
mkdir -p "$out"

failed=0
for name in "${selected[@]}"; do
  cmd=$(command_of "$name")
  page=$out/$name.md
  echo "results: $name: $cmd"
  date_utc=$(date -u '+%Y-%m-%d %H:%M UTC')
  load_before=$(load)
  start=$(date +%s)
  rc=0
  log=$(mktemp)
  bash -c "$cmd" >"$log" 2>&1 || rc=$?
  {
    echo "# $name"
    echo
    echo "| | |"
    echo "|---|---|"
    echo "| date | $date_utc |"
    echo "| commit | $commit |"
    echo "| machine | $machine |"
    echo "| load average (1, 5, 15 min) | before $load_before, after $(load) |"
    echo "| settings | $settings |"
    shown=${cmd//$here\//}
    echo "| command | \`${shown//$data_dir/\$ENDOSERVO_DATA_DIR}\` |"
    echo "| took | $(( $(date +%s) - start )) s, exit status $rc |"
    echo
    echo "What the benchmark measures and how to read its output: [docs/benchmarks.md](../benchmarks.md)."
    echo
    echo '```'
    cat "$log"
    echo '```'
  } >"$page"
  rm -f "$log"
  ((rc == 0)) || { echo "results: $name exited with $rc (its output is in $page)" >&2; failed=1; }
done

# The index lists every page in the folder, the latest run of each.
{
  echo "# Benchmark results"
  echo
  echo "Written by \`scripts/results.sh\`; each page carries its date, commit and machine. Run it"
  echo "again to refresh them (\`--long\` for the long settings); history is in \`git log -- docs/results\`."
  echo
  echo "| benchmark | date | commit | settings |"
  echo "|---|---|---|---|"
  for page in "$out"/*.md; do
    name=$(basename "$page" .md)
    [ "$name" = README ] && continue
    d=$(sed -n 's/^| date | \(.*\) |$/\1/p' "$page")
    c=$(sed -n 's/^| commit | \(.*\) |$/\1/p' "$page")
    s=$(sed -n 's/^| settings | \(.*\) |$/\1/p' "$page")
    echo "| [$name]($name.md) | $d | $c | $s |"
  done
} >"$out/README.md"
echo "results: pages in $out"
exit $failed
