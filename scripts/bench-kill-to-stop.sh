#!/usr/bin/env bash
# Kill-to-stop at production limits (issue 11, item 3; a benchmark, not a CI test): on vcan0
# inside the qemu guest (scripts/vcan-guest.sh, ENDOSERVO_GUEST_CPUS=2 by default here), two
# virtual drives (endoservo-vdrive, one process per node) and the terminal (endoservo-axes jog:
# the push-pull axis at 4 mm/s, the rotation axis enabled at rest) with config/axes.yaml as
# shipped (3 x 50 ms terminal heartbeats = 150 ms consumer time written to the drives' 0x1016),
# all SCHED_FIFO (chrt: drives 70, terminal 60, candump 80). While the push-pull drive moves, the
# terminal is killed with SIGKILL; candump's kernel receive timestamps (candump -L) then give,
# per drive, the time from the terminal's last heartbeat and from the kill to the drive's EMCY
# 0x8130 (its heartbeat consumer fired and it quick-stopped) and, for the moving drive, to its
# first TPDO2 with velocity 0 (standing). Repeats KILLS times (default 20) in one guest boot and
# prints every kill, then p50 / p95 / max of each figure against the bound: 150 ms + one 50 ms
# heartbeat period from the kill, 150 ms + one drive tick (1 ms) from the last heartbeat.
#
#   scripts/bench-kill-to-stop.sh [KILLS]     BUILD_DIR (default build); holds /tmp/es-guest.lock
#
# Needs endoservo-vdrive and endoservo-axes built (cmake --build build --target endoservo-vdrive
# endoservo-axes). The logs of every kill stay in BUILD_DIR/kill-to-stop/.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
build_dir=${BUILD_DIR:-$here/build}

if [ "${1:-}" != --in-guest ]; then
  kills=${1:-20}
  out=$build_dir/kill-to-stop
  rm -rf "$out"
  mkdir -p "$out"
  for exe in endoservo-vdrive endoservo-axes; do
    [ -x "$build_dir/bin/$exe" ] || { echo "bench-kill-to-stop: no $build_dir/bin/$exe (build it first)" >&2; exit 2; }
  done
  export ENDOSERVO_GUEST_CPUS=${ENDOSERVO_GUEST_CPUS:-2}
  # One engineer's guest at a time on the shared machine (the lock all guest users take).
  exec flock /tmp/es-guest.lock "$here/scripts/vcan-guest.sh" --cwd "$out" --timeout $((60 + kills * 30)) -- \
    "$here/scripts/bench-kill-to-stop.sh" --in-guest "$build_dir" "$kills" "$out"
fi

# ---- inside the guest ----
build_dir=$2
kills=$3
out=$4
bin=$build_dir/bin
bus=vcan0
local_dir=/tmp/kill-to-stop  # the guest's tmpfs: candump writes here, not over the 9p share
mkdir -p "$local_dir"
echo "guest: $(nproc) CPU(s), kernel $(uname -r); terminal heartbeat 50 ms x 3 = 150 ms (config/axes.yaml)"

pids=()
stop_all() {
  for p in "${pids[@]}"; do kill -TERM "$p" 2>/dev/null || true; done
  for p in "${pids[@]}"; do wait "$p" 2>/dev/null || true; done
  pids=()
}
trap stop_all EXIT

# The moving drive's TPDO2 (0x281: position, velocity in increments/s) with a velocity not 0.
moving() { grep -qE " 281#[0-9A-F]{8}[0-9A-F]{8}$" "$1" && grep -E " 281#" "$1" | tail -1 | grep -vqE "00000000$"; }

: > "$out/kills.txt"
for ((i = 1; i <= kills; i++)); do
  log=$local_dir/candump-$i.log
  chrt -f 80 candump -L -r 4194304 "$bus,0:0,#FFFFFFFF" > "$log" 2> "$out/candump-$i.err" &
  pids+=($!)
  sleep 0.3
  for node in 1 2; do
    chrt -f 70 "$bin/endoservo-vdrive" --bus "$bus" --node "$node" --status-file "$out/node$node-$i.status" \
      > "$out/node$node-$i.log" 2>&1 &
    pids+=($!)
  done
  chrt -f 60 "$bin/endoservo-axes" --bus "$bus" jog --axis push_pull --velocity 4 --time 30 \
    > "$out/terminal-$i.log" 2>&1 &
  terminal=$!
  ok=0
  for ((w = 0; w < 400; w++)); do  # 20 s to bring the drives up and reach the jog velocity
    if moving "$log"; then ok=1; break; fi
    kill -0 "$terminal" 2>/dev/null || break
    sleep 0.05
  done
  if ((ok == 0)); then
    echo "kill $i: the terminal never moved the push-pull drive (see $out/terminal-$i.log)"
    kill -KILL "$terminal" 2>/dev/null || true
    wait "$terminal" 2>/dev/null || true
    stop_all
    continue
  fi
  sleep "0.$((RANDOM % 400 + 100))"  # 0.1-0.5 s into the motion, at a random heartbeat phase
  kill -KILL "$terminal"
  kill_s=$(date +%s.%N)
  wait "$terminal" 2>/dev/null || true
  # Until both drives have reported the lost terminal (EMCY 0x8130), at most 5 s.
  for ((w = 0; w < 100; w++)); do
    [ "$(grep -cE " 08[12]#3081" "$log")" -ge 2 ] && break
    sleep 0.05
  done
  sleep 0.3  # the moving drive's quick-stop ramp and its last TPDO2
  stop_all
  cp "$log" "$out/"
  # Kernel timestamps of: the terminal's last heartbeat (0x77F), each drive's EMCY 0x8130, the
  # moving drive's first TPDO2 with velocity 0 after its EMCY.
  awk -v kill_s="$kill_s" -v i="$i" '
    { t = substr($1, 2, length($1) - 2) + 0; split($3, f, "#"); id = f[1]; d = f[2] }
    id == "77F" { hb = t }
    (id == "081" || id == "082") && substr(d, 1, 4) == "3081" && !(id in emcy) { emcy[id] = t }
    id == "281" && ("081" in emcy) && stand == "" && substr(d, 9, 8) == "00000000" { stand = t }
    END {
      if (hb == "" || !("081" in emcy) || !("082" in emcy) || stand == "") {
        printf "kill %d: INCOMPLETE (heartbeat %s, EMCY 1 %s, EMCY 2 %s, standstill %s)\n", i, hb, emcy["081"], emcy["082"], stand
        exit
      }
      printf "kill %d: kill %.1f ms after the last heartbeat; EMCY 0x8130 node 1 %.1f ms, node 2 %.1f ms after the last heartbeat; from the kill: EMCY node 1 %.1f ms, node 2 %.1f ms, node 1 standing %.1f ms\n",
        i, (kill_s - hb) * 1e3, (emcy["081"] - hb) * 1e3, (emcy["082"] - hb) * 1e3,
        (emcy["081"] - kill_s) * 1e3, (emcy["082"] - kill_s) * 1e3, (stand - kill_s) * 1e3
      printf "data %f %f %f %f %f %f\n", (emcy["081"] - hb) * 1e3, (emcy["082"] - hb) * 1e3,
        (emcy["081"] - kill_s) * 1e3, (emcy["082"] - kill_s) * 1e3, (stand - kill_s) * 1e3, (stand - hb) * 1e3
    }' "$log" | tee -a "$out/kills.txt" | grep -v "^data"
  rm -f "$log"
done

# The distribution over the kills.
awk '
  function pct(a, n, p,   k) { k = int(p * (n - 1) + 0.5) + 1; return a[k] }
  function row(name, col, bound,   n, a, j, k, v) {
    n = 0
    for (j = 1; j <= rows; j++) a[++n] = val[j, col]
    for (j = 2; j <= n; j++) { v = a[j]; for (k = j - 1; k >= 1 && a[k] > v; k--) a[k + 1] = a[k]; a[k + 1] = v }
    over = 0
    for (j = 1; j <= n; j++) if (a[j] > bound) over++
    printf "%-48s p50 %6.1f  p95 %6.1f  max %6.1f ms  (bound %.0f ms: %d of %d over)\n", name, pct(a, n, 0.5), pct(a, n, 0.95), a[n], bound, over, n
  }
  /^data/ { rows++; for (c = 2; c <= 7; c++) val[rows, c - 1] = $c }
  END {
    if (rows == 0) { print "no complete kill"; exit 1 }
    printf "\n%d kills with SIGKILL at production limits (150 ms consumer time):\n", rows
    row("last heartbeat -> EMCY 0x8130, node 1", 1, 151)
    row("last heartbeat -> EMCY 0x8130, node 2", 2, 151)
    row("kill -> EMCY 0x8130 (quick stop), node 1", 3, 200)
    row("kill -> EMCY 0x8130 (quick stop), node 2", 4, 200)
    row("kill -> node 1 standing (TPDO2 velocity 0)", 5, 200)
    row("last heartbeat -> node 1 standing", 6, 200)
  }' "$out/kills.txt"
