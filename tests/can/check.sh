# check <description> <command...>: runs the command, prints "ok: ..." or "FAILED: ...", and
# counts the failures in $failures. Sourced by the guest script's tests.
failures=0
check() {
  local what=$1
  shift
  if "$@"; then echo "ok: $what"; else echo "FAILED: $what"; failures=$((failures + 1)); fi
}
