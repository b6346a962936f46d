#!/usr/bin/env bash
# Records one session of the control terminal: every LCM message, with lcm-logger, into
#   ${ENDOSERVO_SESSION_DIR:-/var/lib/endoservo/sessions}/YYYY-MM-DD/session-HHMMSS.lcmlog
# one file per start (the terminal's systemd unit endoservo-lcm-logger.service starts it with
# the terminal, so every session is recorded by default). Replay: lcm-logplayer FILE.
#
#   scripts/record-session.sh [--print-path]    # --print-path: say where it would record, exit
set -euo pipefail
root=${ENDOSERVO_SESSION_DIR:-/var/lib/endoservo/sessions}
day=$(date +%F)
dir=$root/$day
file=$dir/session-$(date +%H%M%S).lcmlog
if [ "${1:-}" = "--print-path" ]; then
  echo "$file"
  exit 0
fi
command -v lcm-logger >/dev/null || { echo "record-session: lcm-logger missing (liblcm-bin)" >&2; exit 1; }
mkdir -p "$dir" || { echo "record-session: cannot create $dir" >&2; exit 1; }
echo "record-session: recording into $file" >&2
# -i: a second start within the same second gets its own file rather than overwriting.
exec lcm-logger -q -i "$file"
