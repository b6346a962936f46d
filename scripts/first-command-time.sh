#!/usr/bin/env bash
# Measures the first command as a newcomer meets it: a fresh Debian 12 root (debootstrap) with
# only git, a clone of this repository, then scripts/run-main.sh until the main job's summary.
# Writes docs/results/first-command.md with the time of each phase (clone, packages, configure,
# build, the run), the date, the commit and the machine. Needs root, debootstrap and Debian's
# package mirror; takes the root's install plus the measured run (minutes on 2 cores).
#
#   scripts/first-command-time.sh [BRANCH]        # default: the current branch
#   scripts/first-command-time.sh --page-from LOG # only write the page from a measured run's log
#   ROOT=/var/tmp/endoservo-fresh-root (the throw-away root; removed at the end) OUT=docs/results
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
out=${OUT:-$here/docs/results}
root=${ROOT:-/var/tmp/endoservo-fresh-root}

# The page, from a log whose lines are "<seconds since the clone's start> <output line>".
write_page() {
  local log=$1 commit machine
  commit=$(sed -n 's/^COMMIT //p' "$log")
  machine=$(sed -n 's/^MACHINE //p' "$log")
  awk -v date="$(sed -n 's/^DATE //p' "$log")" -v commit="$commit" -v machine="$machine" '
    /^PHASE cloned/ { cloned = $3 }
    /install-deps: installing/ && !pkgs { pkgs = $1 }
    /-- The (C|CXX) compiler identification/ && !cmake_start { cmake_start = $1 }
    /Build files have been written/ { generated = $1 }
    /\[1\/[0-9]+\]/ && !build_start { build_start = $1 }
    /\[[0-9]+\/[0-9]+\] Linking CXX executable bin\/endoservo-servo/ { built = $1; n = $2; gsub(/[\[\]]/, "", n); split(n, a, "/"); steps = a[2] }
    /closed loop: route/ { run_start = $1 }
    /^ *[0-9.]+ arrived:/ { summary = $1; arrived = $3 }
    /^PHASE done/ { done = $3 }
    END {
      printf "# first command\n\n| | |\n|---|---|\n| date | %s |\n| commit | %s |\n| machine | %s |\n", date, commit, machine
      printf "| what | a fresh Debian 12 root (debootstrap, minbase) with only git: `git clone`, then `scripts/run-main.sh` |\n\n"
      printf "| phase | from (s) | to (s) | took |\n|---|---|---|---|\n"
      printf "| git clone | 0 | %.0f | %.0f s |\n", cloned, cloned
      printf "| packages (`install-deps.sh main`: apt-get update, download, unpack) | %.0f | %.0f | %.0f s |\n", cloned, cmake_start, cmake_start - cloned
      printf "| configure (cmake) | %.0f | %.0f | %.0f s |\n", cmake_start, generated, generated - cmake_start
      printf "| build (%d steps: endoservo-servo and what it links) | %.0f | %.0f | %.0f s |\n", steps, build_start, built, built - build_start
      printf "| the main job in real time, to the summary (arrived: %s) | %.0f | %.0f | %.0f s |\n", arrived, run_start, summary, summary - run_start
      printf "| **from clone to the summary** | 0 | %.0f | **%.1f min** |\n", summary, summary / 60
    }' "$log" >"$out/first-command.md"
  echo "first-command-time: $out/first-command.md"
}

if [ "${1:-}" = --page-from ]; then write_page "$2"; exit 0; fi

branch=${1:-$(git -C "$here" rev-parse --abbrev-ref HEAD)}
[ "$(id -u)" -eq 0 ] || { echo "first-command-time: needs root (debootstrap, chroot)" >&2; exit 2; }
command -v debootstrap >/dev/null || apt-get install -y -qq debootstrap
log=$(mktemp)
cleanup() {
  for m in src/repo dev/pts dev sys proc; do umount "$root/$m" 2>/dev/null || true; done
  grep -q " $root/" /proc/mounts || rm -rf "$root"  # never while a bind mount is inside
}
trap cleanup EXIT
rm -rf "$root"
debootstrap --variant=minbase bookworm "$root" http://deb.debian.org/debian >/dev/null
printf '%s\n' "deb http://deb.debian.org/debian bookworm main" \
  "deb http://deb.debian.org/debian bookworm-updates main" \
  "deb http://deb.debian.org/debian-security bookworm-security main" >"$root/etc/apt/sources.list"
cp /etc/resolv.conf "$root/etc/resolv.conf"
for m in proc sys dev dev/pts; do mount --bind "/$m" "$root/$m"; done
mkdir -p "$root/src/repo" && mount --bind -o ro "$(git -C "$here" rev-parse --git-common-dir | xargs realpath)" "$root/src/repo"
chroot "$root" bash -c 'apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq git ca-certificates' >/dev/null
{
  echo "DATE $(date -u '+%Y-%m-%d %H:%M UTC')"
  echo "COMMIT $(git -C "$here" rev-parse --short=12 "$branch") ($branch)"
  echo "MACHINE $(nproc) cores, load average before $(cut -d' ' -f1-3 /proc/loadavg)"
} >"$log"
# Every output line stamped with the seconds since the clone started.
chroot "$root" /usr/bin/env -i HOME=/root PATH=/usr/sbin:/usr/bin:/sbin:/bin TERM=dumb bash -c '
  t0=$(date +%s.%N)
  since() { awk -v a="$t0" -v b="$(date +%s.%N)" "BEGIN { printf \"%.1f\", b - a }"; }
  git clone -q --branch "$1" /src/repo /root/endoservo && echo "PHASE cloned $(since)"
  cd /root/endoservo && scripts/run-main.sh 2>&1 | while IFS= read -r line; do echo "$(since) $line"; done
  echo "PHASE done $(since)"' bash "$branch" >>"$log"
sed -i "s/^MACHINE .*/&, after $(cut -d' ' -f1-3 /proc/loadavg)/" "$log"
cp "$log" "$out/first-command.log"
write_page "$log"
