#!/usr/bin/env bash
# Records a closed-loop run with lcm-logger, then replays it with lcm-logplayer into the servo
# app's --replay mode while a second lcm-logger records what the replayed loop commands.
# Run inside a private network namespace (scripts/netns-run.sh): LCM multicast stays in it.
#   lcm_replay.sh SERVO_APP WORK_DIR
set -euo pipefail
app=$1
work=$2
mkdir -p "$work"
# A raw frame is ~150 kB: with the default socket buffer (~200 kB) a logger that a loaded
# machine leaves unscheduled for one frame period loses a frame, and with motion compensation
# (warm-started from the last frame) one lost frame changes every later command. Every process
# here (logger, app, player) takes its LCM URL from this; 4 MB is this host's rmem_max.
export LCM_DEFAULT_URL="udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304"
rm -f "$work/live.lcmlog" "$work/replay.lcmlog"
lcm-logger -q -f "$work/live.lcmlog" &
logger=$!
sleep 0.5
# Real time (the logger must keep up), small raw frames: an exact record. 384 px: at 256 px the
# 2.5 mm tip marker is 2 x 4 px and the tracker holds on it; at 512 px UDP drops raw frames.
"$app" --sim --lcm --out "$work/run" --log-level warn \
  --set sim.width_px=384 --set sim.height_px=384 --set closed_loop.log_frames_every=1 \
  --set closed_loop.log_frame_encoding=raw --set closed_loop.duration_s=5 >"$work/record.txt" 2>&1 || true
sleep 0.5
kill -INT "$logger"
wait "$logger" || true
"$app" --replay REPLAY_ --log-level info >"$work/replay.txt" 2>&1 &
replayer=$!
lcm-logger -q -c 'REPLAY_AXIS_COMMAND' -f "$work/replay.lcmlog" &
logger=$!
# The replayer must be subscribed before the first message plays (the operator's target and
# tracker box are sent once): wait for it to say so, on a loaded machine that takes a while.
for _ in $(seq 100); do
  grep -q "waiting for a recorded session" "$work/replay.txt" 2>/dev/null && break
  sleep 0.1
done
grep -q "waiting for a recorded session" "$work/replay.txt" ||
  { echo "lcm_replay: the replaying servo app did not start within 10 s:" >&2; cat "$work/replay.txt" >&2; exit 1; }
sleep 0.5
lcm-logplayer -s 1 "$work/live.lcmlog"
sleep 1
kill -INT "$replayer" "$logger"
wait "$replayer" || { echo "lcm_replay: the replaying servo app failed:" >&2; cat "$work/replay.txt" >&2; exit 1; }
wait "$logger" || true
