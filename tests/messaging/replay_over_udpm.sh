#!/usr/bin/env bash
# Integration test over real LCM UDP multicast (run it through scripts/netns-run.sh, which gives
# it a private network namespace with a multicast route on loopback):
#   lcm-logplayer replays tests/data/session.lcmlog in real time -> endoservo-trackd tracks the
#   frames (initialised by the log's tracker_init) -> lcm-logger records its tip tracks;
#   then endoservo-replay-check asserts that every frame's track matches, within 1 px, the
#   tracks the same service makes of the same log replayed deterministically (file://?speed=0).
#
#   replay_over_udpm.sh BIN_DIR SESSION_LOG
set -euo pipefail
bin=$1
session=$2
[ -f "$session" ] || { echo "FAIL: recorded session $session is missing" >&2; exit 1; }
for tool in lcm-logger lcm-logplayer; do
  command -v "$tool" >/dev/null || { echo "FAIL: $tool (Debian liblcm-bin) is not installed" >&2; exit 1; }
done
if ! ip route show 224.0.0.0/4 | grep -q lo; then
  echo "FAIL: no multicast route on loopback: run this through scripts/netns-run.sh" >&2
  exit 1
fi

tmp=$(mktemp -d)
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  rm -rf "$tmp"
}
trap cleanup EXIT
# Our own namespace: the default group is private to this test. 4 MiB receive buffers.
export LCM_DEFAULT_URL="udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304"

# Waits (up to 30 s) until FILE contains TEXT: the processes say when they are subscribed.
wait_for_line() {
  local file=$1 text=$2 i
  for i in $(seq 300); do
    grep -q "$text" "$file" 2>/dev/null && return 0
    sleep 0.1
  done
  echo "FAIL: '$text' never appeared in $file:" >&2
  cat "$file" >&2
  exit 1
}

# The expected tracks: the same service over the same log, read as fast as possible.
"$bin/endoservo-trackd" --input-url "file://$session?speed=0" \
  --output-url "file://$tmp/expected.lcmlog?mode=w" --log-level warn

lcm-logger -c TIP_TRACK -f "$tmp/captured.lcmlog" >"$tmp/logger.out" 2>&1 &
logger=$!
pids+=("$logger")
# It stops by itself once the frames have stopped for 3 s (after the replay's last frame).
"$bin/endoservo-trackd" --exit-after-idle-s 3 >"$tmp/trackd.out" 2>&1 &
trackd=$!
pids+=("$trackd")
wait_for_line "$tmp/logger.out" "Opening log file"
wait_for_line "$tmp/trackd.out" "tracking frames of"

lcm-logplayer "$session"

wait "$trackd" || { echo "FAIL: endoservo-trackd failed:" >&2; cat "$tmp/trackd.out" >&2; exit 1; }
# Its last tracks are on their way to the logger: wait until the capture has stopped growing
# for a second (the logger flushes every 100 ms), at most 30 s.
last=-1
for i in $(seq 30); do
  sleep 1
  size=$(stat -c %s "$tmp/captured.lcmlog" 2>/dev/null || echo 0)
  [ "$size" = "$last" ] && break
  last=$size
done
kill -INT "$logger"
wait "$logger" || true
pids=()
cat "$tmp/trackd.out"

"$bin/endoservo-replay-check" --actual "$tmp/captured.lcmlog" --expected "$tmp/expected.lcmlog" \
  --tolerance-px 1.0
