#!/usr/bin/env bash
# The robot as a lab deploys it: four hosts on one Ethernet segment, each a network namespace
# joined by a veth pair to a bridge, talking LCM over udpm with ttl=1 across it:
#
#   es-master    10.21.0.1  the master console: the simulator's scripted master
#                           (endoservo-sim --publish-master, tests/multihost/master_script.yaml)
#   es-terminal  10.21.0.2  the terminal: endoservo-servo, with the drives (endoservo-vdrive, two
#                           virtual CiA 402 nodes) on its own CAN bus, vcan0, which no other host
#                           sees; candump records the RPDOs with the kernel's timestamps
#   es-image     10.21.0.3  the image source: the simulator's frames and its load cell, its
#                           wire moved by the drives' measured positions, which the terminal
#                           publishes (AXIS_STATE), as a C-arm sees the wire the robot moved
#                           (endoservo-sim --follow-axis-state)
#   es-logger    10.21.0.4  lcm-logger, recording what crosses the segment
#
# netem on the master's link (es-master's eth0) runs the link's cases in one run: first an
# auto run to a target (the operator's marks on the image host's frames, a dead-man held), then
# a dead-man release and press each (the master's script times them): delay 0, 50 ms, 150 ms,
# then 300 ms while teleop runs, loss 1 % and 5 %. Afterwards build/bin/multihost_check judges the
# recording case by case and prints each case's figures.
#
#   scripts/multihost.sh BIN_DIR OUT_DIR
#
# Needs root, a kernel with veth, bridge, vcan and sch_netem (the vcan guest has them:
# scripts/vcan-guest.sh; this machine's kernel has no CAN and no netem), iproute2, can-utils,
# lcm-logger. A missing piece fails the run naming it: nothing is skipped.
set -euo pipefail

bin=$(cd "${1:?usage: multihost.sh BIN_DIR OUT_DIR}" && pwd)
out=${2:?usage: multihost.sh BIN_DIR OUT_DIR}
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
source_dir=$(cd "$here/.." && pwd)
script_file=$source_dir/tests/multihost/master_script.yaml
mkdir -p "$out"
out=$(cd "$out" && pwd)
rm -f "$out"/*.log "$out"/*.lcmlog "$out"/cases.txt

die() {
  echo "multihost: $*" >&2
  exit 1
}
[ "$(id -u)" -eq 0 ] || die "needs root (network namespaces, veth, netem): run it in the vcan guest"
for tool in ip tc candump lcm-logger; do
  command -v "$tool" >/dev/null || die "$tool is missing (scripts/install-deps.sh)"
done
for exe in endoservo-servo endoservo-sim endoservo-vdrive; do
  [ -x "$bin/$exe" ] || die "$bin/$exe is not built"
done

hosts=(master terminal image logger)
pids=()
cleanup() {
  local pid
  for pid in "${pids[@]}"; do kill -INT "$pid" 2>/dev/null || true; done
  sleep 1
  for pid in "${pids[@]}"; do kill -KILL "$pid" 2>/dev/null || true; done
  for h in "${hosts[@]}"; do ip netns del "es-$h" 2>/dev/null || true; done
  ip link del es-lab 2>/dev/null || true
  [ -z "${fifos:-}" ] || rm -rf "$fifos"
}
trap cleanup EXIT

# ---- the segment: a bridge, one namespace per host on a veth pair ----------------------------
ip link add es-lab type bridge || die "cannot create a bridge (no bridge module in this kernel?)"
# No IGMP querier on this segment: without snooping the bridge floods multicast to every port,
# as a plain switch does.
ip link set es-lab type bridge mcast_snooping 0
ip link set es-lab up
index=1
for h in "${hosts[@]}"; do
  ns=es-$h
  ip netns add "$ns" || die "cannot create the network namespace $ns"
  ip link add "lab-$h" type veth peer name eth0 netns "$ns" ||
    die "cannot create a veth pair for $h (no veth module in this kernel?)"
  ip link set "lab-$h" master es-lab up
  ip -n "$ns" link set lo up
  ip -n "$ns" addr add "10.21.0.$index/24" dev eth0
  ip -n "$ns" link set eth0 up
  # LCM's multicast group leaves by eth0, onto the segment; ttl=1 keeps it there.
  ip -n "$ns" route add 224.0.0.0/4 dev eth0
  index=$((index + 1))
done
ip -n es-terminal link add dev vcan0 type vcan || die "cannot create vcan0 on the terminal (no vcan module?)"
ip -n es-terminal link set vcan0 up
# The master's link: netem from the start, so a case only changes it (a kernel without netem
# fails here, saying so).
if ! err=$(tc -n es-master qdisc add dev eth0 root netem delay 0ms 2>&1); then
  die "netem is not available on the master's link: $err (this kernel has no sch_netem; the netem cases run in the vcan guest)"
fi
# Socket buffers for a receiver that the emulation leaves unscheduled for a while.
sysctl -qw net.core.rmem_max=8388608 2>/dev/null || true
export LCM_DEFAULT_URL="udpm://239.255.76.67:7667?ttl=1&recv_buf_size=4194304"

run_on() {  # run_on HOST PRIORITY LOGFILE CMD...: in the background, on that host
  local h=$1 priority=$2 log=$3
  shift 3
  if ((priority > 0)); then
    ip netns exec "es-$h" chrt -f "$priority" "$@" >"$out/$log" 2>&1 &
  else
    ip netns exec "es-$h" "$@" >"$out/$log" 2>&1 &
  fi
  pids+=($!)
}
# The robot's scheduling, as the hardware tests run it in the guest (tests/hardware): the
# kernel's softirq threads (the segment, the CAN bus) above every process, the virtual drives,
# then the terminal, the master console, the observers; the image source's renderer at normal
# priority, so that it cannot starve them.
for comm in /proc/[0-9]*/comm; do
  if [[ $(<"$comm") == ksoftirqd/* ]]; then
    pid=${comm#/proc/}
    chrt -f -p 80 "${pid%/comm}" >/dev/null 2>&1 || true
  fi
done 2>/dev/null

# ---- the hosts' processes -------------------------------------------------------------------
run_on logger 30 logger.log lcm-logger -q -c 'MASTER_COMMAND|SERVO_STATUS|AXIS_COMMAND' -f "$out/lab.lcmlog"
run_on terminal 30 candump.log candump -L vcan0,201:7FF,202:7FF
run_on terminal 70 vdrive.log "$bin/endoservo-vdrive" --bus vcan0 --node 1 --node 2 --tick-us 20000
# The terminal at the hardware tests' rates in the emulated guest (tests/hardware: a 20 ms
# period, the drives' and the master's liveness widened for an emulation that stalls for
# hundreds of ms); the link's limits are the shipped ones, which the cases check.
run_on terminal 50 servo.log "$bin/endoservo-servo" --bus vcan0 --log-level info \
  --set servo_app.control_period_ms=20 --set canopen.heartbeat_missed_periods=20 \
  --set canopen.terminal_heartbeat_period_ms=250 --set canopen.drive_heartbeat_period_ms=250 \
  --set canopen.tpdo_event_timer_ms=100 --set canopen.tpdo_missed_periods=50 \
  --set canopen.sdo_timeout_ms=2000 --set canopen.state_timeout_ms=5000 \
  --set supervisor.master_timeout_ms=500 --set supervisor.force_timeout_ms=1000 \
  --set supervisor.frame_timeout_ms=1000 --set supervisor.track_timeout_ms=1000 \
  --set servo.jacobian.probe.duration_ms=700
# (the frame and track liveness widened as the master's is, for auto; the push probe of 0.7 s
# moves the tip 1.6 px on the image host's frames, where the shipped 0.25 s is at the edge of
# its 0.5 px minimum)
# The image source: the simulated world's frames (small: the guest is emulated) and load cell,
# the world's wire where the terminal measured the drives.
# 384x384 at 10 Hz (2.3 px/mm): on coarser frames the tracker loses confidence in the auto
# case; the operator's marks for it when the timeline signals (SIGUSR1).
run_on image 0 image.log "$bin/endoservo-sim" --bus none --follow-axis-state \
  --size 384x384 --set sim.frame_rate_hz=10 --set sim.force_rate_hz=50
image_pid=${pids[-1]}  # ip netns exec execs the simulator: this is its pid

# The terminal is up once it publishes its status (its libraries load slowly over 9p).
for _ in $(seq 240); do
  [ -s "$out/lab.lcmlog" ] && break
  sleep 0.5
done
[ -s "$out/lab.lcmlog" ] || die "the terminal published nothing within 120 s; its log: $(tail -5 "$out/servo.log")"
sleep 2

# The timeline's helpers, started before the master: a pipe nobody writes (sleeps) and one tc
# in the master's namespace reading netem changes from another.
# (on the local tmpfs: the output folder may be a 9p share, which has no pipes).
fifos=$(mktemp -d)
mkfifo "$fifos/sleep" "$fifos/tc"
exec 8<>"$fifos/sleep"
chrt -f 30 tc -n es-master -batch - <"$fifos/tc" >"$out/tc.log" 2>&1 &
pids+=($!)
exec 7>"$fifos/tc"

chrt -f -p 30 $$ >/dev/null  # the timeline itself

# The master last: its script's clock starts when it says it publishes.
run_on master 40 master.log "$bin/endoservo-sim" --bus none --script "$script_file" --scenario multihost \
  --publish-master --size 64x64 --set sim.frame_rate_hz=1 --set sim.force_rate_hz=1 \
  --set sim.master_rate_hz=50 --duration 49 \
  --set messaging.channels.frame=MASTERHOST_FRAME --set messaging.channels.tip_truth=MASTERHOST_TIP_TRUTH \
  --set messaging.channels.force_reading=MASTERHOST_FORCE_READING
# Read with builtins (no fork per look): the line's own stamp is the start, however late we see it.
started=
while [ ! -e "$out/master.log" ]; do read -r -t 0.05 -u 8 || true; done
exec 9<"$out/master.log"
for _ in $(seq 1200); do
  while read -r -u 9 line; do
    if [[ $line == *"publishing on"* ]]; then
      started=${line#[}
      started=${started%%]*}
      break 2
    fi
  done
  read -r -t 0.05 -u 8 || true
done
exec 9<&-
[ -n "$started" ] || die "the master did not start: $(tail -5 "$out/master.log")"
# Its script's clock starts when it logs that line (spdlog's local time of day, ms): noticing
# the line here can take long in the emulated guest, the stamp does not.
t0_ns=$(date -d "$started" +%s%N)
((t0_ns <= $(date +%s%N))) || t0_ns=$((t0_ns - 86400000000000))  # logged before midnight

# The timeline forks nothing: a fork and exec from the shared root takes up to seconds in the
# emulated guest while the hosts' processes load it. Times come from bash's clock, sleeps are
# a read that times out, and netem changes go to one tc that reads them from a pipe.
t0_us=$((t0_ns / 1000))
s_us() { local s=$1; r=$((t0_us + (${s%.*} * 10 + ${s#*.}) * 100000)); }  # r: wall utime of "6.6" s
at() {  # at SECONDS: sleep until that time after the master's start
  s_us "$1"
  local left_us=$((r - ${EPOCHREALTIME/./}))
  ((left_us > 0)) || return 0
  local frac
  printf -v frac '%06d' $((left_us % 1000000))
  read -r -t "$((left_us / 1000000)).$frac" -u 8 || true
}
link() {  # link NETEM-ARGS...: the master's link from now on; $changed: when it was changed
  echo "qdisc change dev eth0 root netem $*" >&7
  changed=${EPOCHREALTIME/./}
}
# cases.txt: one line per case: name, netem setting, when it was changed, the press, when the
# link went late while pressed (0: none), the end (wall utime, this kernel's one clock; the
# press and the end are the master script's).
case_line() {  # case_line NAME NETEM CHANGED PRESS_S LATE END_S
  local press end
  s_us "$4"; press=$r
  s_us "$6"; end=$r
  echo "$1 $2 $3 $press $5 $end" >>"$out/cases.txt"
}

# Auto: the operator marks the tip and clicks the target on the image host's frames (kill is a
# builtin: no fork), asks for auto, holds the dead-man 12.0-24.0.
at 10.0; link delay 0ms; set=$changed
kill -USR1 "$image_pid"
at 24.0; case_line auto_0ms "delay=0ms" "$set" 12.0 0 24.0
set=${EPOCHREALTIME/./}
at 27.6; case_line delay_0ms "delay=0ms" "$set" 24.6 0 27.6
link delay 50ms 5ms; set=$changed
at 31.2; case_line delay_50ms "delay=50ms,jitter=5ms" "$set" 28.2 0 31.2
link delay 150ms 10ms; set=$changed
at 34.8; case_line delay_150ms "delay=150ms,jitter=10ms" "$set" 31.8 0 34.8
set=${EPOCHREALTIME/./}  # still 150 ms
at 36.4; link delay 300ms 10ms; late=$changed
at 38.4; case_line delay_300ms "delay=300ms,jitter=10ms" "$set" 35.4 "$late" 38.4
link delay 0ms loss 1%; set=$changed
at 42.0; case_line loss_1pct "loss=1%" "$set" 39.0 0 42.0
link delay 0ms loss 5%; set=$changed
at 45.6; case_line loss_5pct "loss=5%" "$set" 42.6 0 45.6
at 47.0
link delay 0ms
at 48.0
exec 7>&-
grep -q . "$out/tc.log" && die "tc refused a netem change: $(head -3 "$out/tc.log")"

# ---- the end: every process stopped, the logs flushed -----------------------------------------
for pid in "${pids[@]}"; do kill -INT "$pid" 2>/dev/null || true; done
for pid in "${pids[@]}"; do wait "$pid" 2>/dev/null || true; done
pids=()
echo "multihost: recorded in $out (lab.lcmlog, candump.log, cases.txt, one log per process)"
