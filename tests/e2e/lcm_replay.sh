#!/usr/bin/env bash
# Records a closed-loop run with lcm-logger, then replays it with lcm-logplayer into the servo
# app's --replay mode while a second lcm-logger records what the replayed loop commands.
# Run inside a private network namespace (scripts/netns-run.sh): LCM multicast stays in it.
#   lcm_replay.sh SERVO_APP WORK_DIR
set -euo pipefail
app=$1
work=$2
mkdir -p "$work"
rm -f "$work/live.lcmlog" "$work/replay.lcmlog"
lcm-logger -q -f "$work/live.lcmlog" &
logger=$!
sleep 0.5
# Real time (the logger must keep up), small raw frames: an exact record.
"$app" --sim --lcm --out "$work/run" --log-level warn \
  --set sim.width_px=256 --set sim.height_px=256 --set closed_loop.log_frames_every=1 \
  --set closed_loop.log_frame_encoding=raw --set closed_loop.duration_s=5 >"$work/record.txt" 2>&1 || true
sleep 0.5
kill -INT "$logger"
wait "$logger" || true
"$app" --replay REPLAY_ --log-level warn >"$work/replay.txt" 2>&1 &
replayer=$!
lcm-logger -q -c 'REPLAY_AXIS_COMMAND' -f "$work/replay.lcmlog" &
logger=$!
sleep 1
lcm-logplayer -s 1 "$work/live.lcmlog"
sleep 1
kill -INT "$replayer" "$logger"
wait "$replayer" || { echo "lcm_replay: the replaying servo app failed:" >&2; cat "$work/replay.txt" >&2; exit 1; }
wait "$logger" || true
