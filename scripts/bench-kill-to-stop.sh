#!/usr/bin/env bash
# Kill-to-stop at production limits (a benchmark, not a CI test): on vcan0
# inside the qemu guest (scripts/vcan-guest.sh, two emulated CPUs by default here, KILL_TO_STOP_CPUS), two
# virtual drives (endoservo-vdrive, one process per node) and the terminal (endoservo-axes jog:
# the push-pull axis at 4 mm/s, the rotation axis enabled at rest) with config/axes.yaml as
# shipped (3 x 50 ms terminal heartbeats = 150 ms consumer time written to the drives' 0x1016),
# all SCHED_FIFO in the guest (chrt: terminal 80, drives 70, candump 60: the drives stand for
# hardware of their own, and on the guest's two emulated CPUs their 1 kHz ticks must not starve
# the terminal's heartbeat, which is what would otherwise be measured; candump's timestamps are
# the kernel's, taken when a frame is sent, whatever candump's priority). qemu runs at normal
# priority on the host: at SCHED_FIFO its two vCPU threads would take both host cores and starve
# the machine (this script's own timeout included); so on a loaded host the guest's CPUs lose
# time to the host's other processes, which the figures then show. While the push-pull drive moves, the
# terminal is killed with SIGKILL; candump's kernel receive timestamps (candump -L) then give,
# per drive, the time from the terminal's last heartbeat and from the kill to the drive's EMCY
# 0x8130 (its heartbeat consumer fired and it quick-stopped) and, for the moving drive, to its
# first TPDO2 with velocity 0 (standing). Repeats KILLS times (default 20) in one guest boot and
# prints every kill, then p50 / p95 / max of each figure against the bound: 150 ms + one 50 ms
# heartbeat period from the kill, 150 ms + one drive tick (1 ms) from the last heartbeat.
#
#   scripts/bench-kill-to-stop.sh [KILLS]     BUILD_DIR (default build); holds /tmp/es-guest.lock;
#                                             KILL_TO_STOP_NICE (default -5): the guest's host
#                                             niceness (a larger share of a loaded host, still
#                                             fair scheduling; never SCHED_FIFO, see above)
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
  # Two emulated CPUs (vcan-guest.sh --cpus).
  cpus=${KILL_TO_STOP_CPUS:-2}
  guest_args=()
  guest_args=(--cpus "$cpus")
  # One such guest at a time on the machine (the lock every timing-sensitive guest user takes).
  echo "host: $(nproc) CPUs, load $(cut -d' ' -f1-3 /proc/loadavg) (the guest's vCPUs are host threads at nice ${KILL_TO_STOP_NICE:--5})"
  exec flock /tmp/es-guest.lock nice -n "${KILL_TO_STOP_NICE:--5}" "$here/scripts/vcan-guest.sh" "${guest_args[@]}" --cwd "$out" --timeout $((120 + kills * 60)) -- \
    "$here/scripts/bench-kill-to-stop.sh" --in-guest "$build_dir" "$kills" "$out"
fi

# ---- inside the guest ----
build_dir=$2
kills=$3
out=$4
bin=$build_dir/bin
bus=vcan0
# The drives' tick: 2 ms (the real-bus tests' guest setting) instead of 1 ms: at 1 ms the two
# drive processes alone kept the emulated CPUs busy; the heartbeat consumer is checked every
# tick, so the bound from the last heartbeat is 150 ms + 2 ms.
tick_us=${KILL_TO_STOP_TICK_US:-2000}
# The guest's tmpfs: every process logs here, not over the 9p share (a write to the share is a
# round trip through qemu that can hold a writer for longer than a heartbeat period on a loaded
# host); copied into $out after each kill.
local_dir=/tmp/kill-to-stop
mkdir -p "$local_dir"
# The programs and their libraries copied into the guest's RAM: run from the host's root over
# 9p, the terminal's first pass through a code path pages it in from the host, a round trip
# through qemu that held it (alone: the drives were in their loops already) for more than the
# 150 ms, so that the drives stopped before the kill. On the terminal the binary is on a local
# disk and endoservo-servo locks its memory.
mkdir -p "$local_dir/bin" "$local_dir/lib"
for exe in endoservo-vdrive endoservo-axes; do
  cp "$bin/$exe" "$local_dir/bin/"
  ldd "$bin/$exe" | awk '$3 ~ /^\// { print $3 }' | xargs -r cp -t "$local_dir/lib/"
done
bin=$local_dir/bin
export LD_LIBRARY_PATH=$local_dir/lib
echo "guest: $(nproc) CPU(s), kernel $(uname -r); terminal heartbeat 50 ms x 3 = 150 ms (config/axes.yaml); drive tick $((tick_us / 1000)) ms"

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
  chrt -f 60 candump -L -r 4194304 "$bus,0:0,#FFFFFFFF" > "$log" 2> "$out/candump-$i.err" &
  pids+=($!)
  sleep 0.3
  for node in 1 2; do
    chrt -f 70 "$bin/endoservo-vdrive" --bus "$bus" --node "$node" --tick-us "$tick_us" --status-file "$local_dir/node$node-$i.status" \
      > "$local_dir/node$node-$i.log" 2>&1 &
    pids+=($!)
  done
  chrt -f 80 "$bin/endoservo-axes" --bus "$bus" jog --axis push_pull --velocity 4 --time 30 \
    > "$local_dir/terminal-$i.log" 2>&1 &
  terminal=$!
  ok=0
  for ((w = 0; w < 400; w++)); do  # 20 s to bring the drives up and reach the jog velocity
    if moving "$log"; then ok=1; break; fi
    kill -0 "$terminal" 2>/dev/null || break
    sleep 0.05
  done
  if ((ok == 0)); then
    echo "kill $i: NOT MEASURED: the terminal never moved the push-pull drive$(grep -m1 -o 'safety stop: .*' "$local_dir/terminal-$i.log" | sed 's/^/ (/; s/$/)/')" | tee -a "$out/kills.txt"
    kill -KILL "$terminal" 2>/dev/null || true
    wait "$terminal" 2>/dev/null || true
    stop_all
    cp "$local_dir"/*-"$i".* "$log" "$out/" 2>/dev/null || true
    continue
  fi
  sleep "0.$((RANDOM % 400 + 100))"  # 0.1-0.5 s into the motion, at a random heartbeat phase
  # The kill's time from bash itself ($EPOCHREALTIME, CLOCK_REALTIME like candump's kernel
  # timestamps) just before the builtin kill: a $(date) after it forks and execs, which in the
  # emulated guest took a few hundred ms and made the drives look as if they had stopped
  # before the kill.
  kill_s=$EPOCHREALTIME
  if ! kill -KILL "$terminal" 2>/dev/null; then
    echo "kill $i: NOT MEASURED: the terminal had stopped by itself before the kill$(grep -m1 -o 'safety stop: .*' "$local_dir/terminal-$i.log" | sed 's/^/ (/; s/$/)/')" | tee -a "$out/kills.txt"
    stop_all
    cp "$local_dir"/*-"$i".* "$log" "$out/" 2>/dev/null || true
    continue
  fi
  wait "$terminal" 2>/dev/null || true
  # Until both drives have reported the lost terminal (EMCY 0x8130), at most 5 s.
  for ((w = 0; w < 100; w++)); do
    [ "$(grep -cE " 08[12]#3081" "$log")" -ge 2 ] && break
    sleep 0.05
  done
  sleep 0.3  # the moving drive's quick-stop ramp and its last TPDO2
  stop_all
  cp "$local_dir"/*-"$i".* "$log" "$out/" 2>/dev/null || true
  # Kernel timestamps of: the terminal's last heartbeat (0x77F), each drive's EMCY 0x8130, the
  # moving drive's first TPDO2 with velocity 0 after its EMCY.
  awk -v kill_s="$kill_s" -v i="$i" '
    { t = substr($1, 2, length($1) - 2) + 0; split($3, f, "#"); id = f[1]; d = f[2]
      # The bus is never silent for more than 10 ms while the terminal runs (RPDOs at 100 Hz,
      # TPDOs): a longer gap is the guest standing still (its vCPUs not run by the host).
      if (started && t - prev > gap && !("081" in emcy)) gap = t - prev
      prev = t }
    id == "281" && substr(d, 9, 8) != "00000000" { started = 1 }
    id == "77F" { hb = t }
    (id == "77F" || id == "201" || id == "202") && t <= kill_s { last_terminal = t }
    (id == "081" || id == "082") && substr(d, 1, 4) == "3081" && !(id in emcy) { emcy[id] = t }
    id == "281" && ("081" in emcy) && stand == "" && substr(d, 9, 8) == "00000000" { stand = t }
    END {
      if (("081" in emcy) && emcy["081"] < kill_s || ("082" in emcy) && emcy["082"] < kill_s) {
        printf "kill %d: NOT MEASURED: a drive lost the terminal %.1f ms before the kill; the bus was silent for %.0f ms before (the guest stood still)\n", i, (kill_s - (emcy["081"] < emcy["082"] ? emcy["081"] : emcy["082"])) * 1e3, gap * 1e3
        exit
      }
      # The terminal commands at 100 Hz: silent for longer than 2 periods at the kill, it was
      # already standing still (its vCPU not run), and the kill measures nothing.
      if (kill_s - last_terminal > 0.020) {
        printf "kill %d: NOT MEASURED: the terminal had sent nothing for %.1f ms at the kill (its vCPU stood still)\n", i, (kill_s - last_terminal) * 1e3
        exit
      }
      if (hb == "" || !("081" in emcy) || !("082" in emcy) || stand == "") {
        printf "kill %d: INCOMPLETE (heartbeat %s, EMCY 1 %s, EMCY 2 %s, standstill %s)\n", i, hb, emcy["081"], emcy["082"], stand
        exit
      }
      printf "kill %d: longest bus silence in the motion before %.0f ms; kill %.1f ms after the last heartbeat; EMCY 0x8130 node 1 %.1f ms, node 2 %.1f ms after the last heartbeat; from the kill: EMCY node 1 %.1f ms, node 2 %.1f ms, node 1 standing %.1f ms\n",
        i, gap * 1e3, (kill_s - hb) * 1e3, (emcy["081"] - hb) * 1e3, (emcy["082"] - hb) * 1e3,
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
  /NOT MEASURED/ { lost++ }
  END {
    printf "\n%d kills measured, %d not (the drives had already stopped: the guest stood still before the kill)\n", rows, lost
    if (rows == 0) exit 1
    printf "%d kills with SIGKILL at production limits (150 ms consumer time):\n", rows
    row("last heartbeat -> EMCY 0x8130, node 1", 1, 152)
    row("last heartbeat -> EMCY 0x8130, node 2", 2, 152)
    row("kill -> EMCY 0x8130 (quick stop), node 1", 3, 200)
    row("kill -> EMCY 0x8130 (quick stop), node 2", 4, 200)
    row("kill -> node 1 standing (TPDO2 velocity 0)", 5, 200)
    row("last heartbeat -> node 1 standing", 6, 200)
  }' "$out/kills.txt"
