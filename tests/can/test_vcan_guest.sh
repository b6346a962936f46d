#!/usr/bin/env bash
# Checks scripts/vcan-guest.sh itself, as the real-bus tests rely on it: the command's exit code,
# stdout and stderr come back separately; it runs in the given folder with the caller's
# environment; writes to a share persist, writes elsewhere do not; vcan0, vcan1 and the
# multicast route are up; a guest that runs too long is stopped with exit code 124.
# Usage: test_vcan_guest.sh <path of vcan-guest.sh> <scratch folder (shared read-write)>
set -uo pipefail
guest=$1
scratch=$2
# shellcheck source=check.sh
. "$(dirname "${BASH_SOURCE[0]}")/check.sh"

rm -rf "$scratch"
mkdir -p "$scratch/work"
export ENDOSERVO_GUEST_PROBE="it's a \"value\" with spaces"
"$guest" --cwd "$scratch/work" --share "$scratch" -- sh -c '
  echo "cwd=$PWD"
  echo "probe=$ENDOSERVO_GUEST_PROBE"
  echo "args=[$1][$2]"
  echo "to stderr" >&2
  echo persisted >"'"$scratch"'/written-in-guest"
  echo lost >/etc/endoservo-guest-overlay-probe
  ip -br link show vcan0 | grep -q "UP" && echo vcan0=up
  ip -br link show vcan1 | grep -q "UP" && echo vcan1=up
  ip route show 224.0.0.0/4 | grep -q "dev lo" && echo multicast=lo
  test -d /proc/net/can && echo can=yes
  exit 7
' sh "one arg" "" >"$scratch/stdout" 2>"$scratch/stderr"
rc=$?
check "exit code 7 comes back (got $rc)" test "$rc" -eq 7
check "runs in --cwd" grep -qx "cwd=$scratch/work" "$scratch/stdout"
check "environment passes quoted" grep -qxF "probe=$ENDOSERVO_GUEST_PROBE" "$scratch/stdout"
check "arguments pass intact" grep -qxF "args=[one arg][]" "$scratch/stdout"
check "stderr stays apart from stdout" grep -qx "to stderr" "$scratch/stderr"
check "stdout has no stderr" bash -c "! grep -q 'to stderr' '$scratch/stdout'"
check "a write to the share persists" grep -qx persisted "$scratch/written-in-guest"
check "a write elsewhere stays in the guest" test ! -e /etc/endoservo-guest-overlay-probe
for line in vcan0=up vcan1=up multicast=lo can=yes; do
  check "guest has $line" grep -qx "$line" "$scratch/stdout"
done

"$guest" --timeout 8 -- sleep 600 >"$scratch/timeout-stdout" 2>"$scratch/timeout-stderr"
rc=$?
check "a guest over its timeout exits 124 (got $rc)" test "$rc" -eq 124
check "and says so" grep -q "did not finish within 8 s" "$scratch/timeout-stderr"

"$guest" -- /nonexistent/program >/dev/null 2>"$scratch/missing-stderr"
rc=$?
check "a missing command is refused before booting (got $rc)" test "$rc" -eq 125
check "naming it" grep -q "/nonexistent/program" "$scratch/missing-stderr"

if ((failures)); then
  echo "--- stdout"; cat "$scratch/stdout"; echo "--- stderr"; cat "$scratch/stderr"
  exit 1
fi
rm -rf "$scratch"
