#!/usr/bin/env bash
# Re-makes the small recorded session under tests/data/ from the project's own tools, over real
# LCM UDP multicast inside a private network namespace (scripts/netns-run.sh):
#   tests/data/session.lcmlog         3 s: 90 synthetic grey 320x240 frames at 30 fps (JPEG),
#                                     the operator's box on frame 0 (tracker_init), the true
#                                     target centre per frame (tip_truth), master commands and
#                                     force readings at 100 Hz (a scripted teleop session)
#   tests/data/session_tracks.lcmlog  the tip tracks endoservo-trackd makes of it (replayed
#                                     as fast as possible, deterministic): the expected output
#                                     of the regression check (endoservo-replay-check)
#
#   scripts/make-test-log.sh [BUILD_DIR]                (default: build/; needs the built tools)
#   scripts/make-test-log.sh --tracks-only [BUILD_DIR]  only session_tracks.lcmlog, from the
#                                                       committed session.lcmlog (no network)
#
# Re-run it when the tracker's behaviour changes on purpose, and commit both files; with
# --tracks-only when only the tracker or tip_track_t changed, so the recorded session stays.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
tracks_only=0
if [ "${1:-}" = "--tracks-only" ]; then tracks_only=1; shift; fi
build=$(cd "${1:-$here/build}" && pwd)
bin=$build/bin
out=$here/tests/data

# The tip tracks endoservo-trackd makes of the session log $1, into $2.
track_session() {
  "$bin/endoservo-trackd" --input-url "file://$1?speed=0" --output-url "file://$2?mode=w" \
    --log-level warn
}

if [ "$tracks_only" = "1" ]; then
  [ -x "$bin/endoservo-trackd" ] || { echo "make-test-log: $bin/endoservo-trackd not built" >&2; exit 1; }
  tmp=$(mktemp -d)
  trap 'rm -rf "$tmp"' EXIT
  track_session "$out/session.lcmlog" "$tmp/session_tracks.lcmlog"
  cp "$tmp/session_tracks.lcmlog" "$out/"
  ls -l "$out"/session_tracks.lcmlog
  exit 0
fi

if [ "${ENDOSERVO_MAKE_TEST_LOG_INSIDE:-}" != "1" ]; then
  for tool in endoservo-camera endoservo-trackd messaging_session_signals; do
    [ -x "$bin/$tool" ] || { echo "make-test-log: $bin/$tool not built" >&2; exit 1; }
  done
  command -v lcm-logger >/dev/null || { echo "make-test-log: lcm-logger (liblcm-bin) missing" >&2; exit 1; }
  exec env ENDOSERVO_MAKE_TEST_LOG_INSIDE=1 "$here/scripts/netns-run.sh" "$0" "$build"
fi

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
# A private namespace: the default URL is ours alone. 4 MiB receive buffer for the logger.
export LCM_DEFAULT_URL="udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304"

lcm-logger -q -f "$tmp/session.lcmlog" &
logger=$!
sleep 0.5  # let the logger join the group before anything is published

"$bin/messaging_session_signals" --duration-s 3.2 &
signals=$!
"$bin/endoservo-camera" --synthetic 320x240 --count 90 --tracker-init truth --publish-truth \
  --source-name "test session" --set camera.encoding=jpeg --set camera.jpeg_quality=90 \
  --set camera.rate_fps=30 --set camera.colour=grey
wait "$signals"
sleep 0.3
kill -INT "$logger"
wait "$logger" || true

track_session "$tmp/session.lcmlog" "$tmp/session_tracks.lcmlog"

mkdir -p "$out"
cp "$tmp/session.lcmlog" "$tmp/session_tracks.lcmlog" "$out/"
ls -l "$out"/session.lcmlog "$out"/session_tracks.lcmlog
