#!/usr/bin/env bash
# Checks that the guest sees a checkout that lives under /tmp, where the guest mounts its own
# tmpfs: a copy of the guest script, config/ and one test program are laid out as a checkout in
# a fresh /tmp folder, and the guest, started from that copy, must read the copy's config/
# (through test_shipped_config and through cat) and must not write into it.
# Usage: test_vcan_guest_checkout_tmp.sh <source tree> <test_shipped_config program>
set -uo pipefail
source_tree=$1
program=$2
# shellcheck source=check.sh
. "$(dirname "${BASH_SOURCE[0]}")/check.sh"

checkout=$(mktemp -d /tmp/endoservo-checkout.XXXXXX)
trap 'rm -rf "$checkout"' EXIT
mkdir -p "$checkout/scripts" "$checkout/build/bin"
cp -r "$source_tree/scripts/vcan-guest.sh" "$source_tree/scripts/vcan-guest" "$checkout/scripts/"
cp -r "$source_tree/config" "$checkout/"
cp "$program" "$checkout/build/bin/"
guest=$checkout/scripts/vcan-guest.sh
build=$checkout/build

ENDOSERVO_CONFIG_DIR=$checkout/config "$guest" --cwd "$build" --share "$build" -- \
  "$build/bin/$(basename "$program")" --gtest_filter='ShippedConfig.*' >"$build/config-test.log" 2>&1
rc=$?
check "the shipped-config tests pass on the checkout's config/ in the guest (exit $rc)" test "$rc" -eq 0

"$guest" --cwd "$build" --share "$build" -- sh -c '
  cat "$1/config/axes.yaml" >"$2/axes-seen-in-guest.yaml"
  if echo x 2>/dev/null >"$1/config/written-in-guest"; then echo wrote; else echo refused; fi
' sh "$checkout" "$build" >"$build/cat.log" 2>&1
rc=$?
check "a command in the guest exits 0 (exit $rc)" test "$rc" -eq 0
check "the guest reads the checkout's config/axes.yaml" \
  cmp -s "$checkout/config/axes.yaml" "$build/axes-seen-in-guest.yaml"
check "the guest cannot write into the checkout" grep -qx refused "$build/cat.log"
check "and nothing was written" test ! -e "$checkout/config/written-in-guest"

if ((failures)); then
  echo "--- shipped-config test in the guest"; cat "$build/config-test.log"
  echo "--- cat in the guest"; cat "$build/cat.log"
  exit 1
fi
