#!/usr/bin/env bash
# Runs a command in a private network namespace of its own, with loopback up and a multicast
# route on it, so LCM's udpm:// provider works there and nothing it sends leaves the namespace
# (parallel tests cannot hear each other, and no traffic reaches a real network).
#
#   scripts/netns-run.sh COMMAND [ARGS...]
#
# As root it uses `unshare -n`; otherwise `unshare -rn` (an unprivileged user namespace). If
# neither works, it fails saying why: the LCM integration tests and benchmarks need it.
set -euo pipefail

if [ "${ENDOSERVO_NETNS_INSIDE:-}" != "1" ]; then
  if [ $# -eq 0 ]; then
    echo "usage: $0 COMMAND [ARGS...]" >&2
    exit 2
  fi
  if ! command -v unshare >/dev/null; then
    echo "netns-run: 'unshare' (util-linux) is not installed; cannot create a network namespace" >&2
    exit 1
  fi
  flags=(-n)
  [ "$(id -u)" -eq 0 ] || flags=(-r -n)
  if ! probe=$(unshare "${flags[@]}" true 2>&1); then
    echo "netns-run: cannot create a network namespace with 'unshare ${flags[*]}': $probe" >&2
    echo "netns-run: run as root, or allow unprivileged user namespaces" \
         "(sysctl kernel.unprivileged_userns_clone=1 / user.max_user_namespaces > 0)" >&2
    exit 1
  fi
  exec unshare "${flags[@]}" env ENDOSERVO_NETNS_INSIDE=1 "$0" "$@"
fi

# Inside the new namespace: only a down loopback exists.
if ! command -v ip >/dev/null; then
  echo "netns-run: 'ip' (iproute2) is not installed; cannot bring up loopback" >&2
  exit 1
fi
if ! err=$(ip link set lo up 2>&1); then
  echo "netns-run: 'ip link set lo up' failed in the namespace: $err" >&2
  exit 1
fi
# LCM refuses to start without a route for its multicast group ("LCM requires a valid
# multicast route"); all of 224.0.0.0/4 goes to loopback.
if ! err=$(ip route add 224.0.0.0/4 dev lo 2>&1); then
  echo "netns-run: 'ip route add 224.0.0.0/4 dev lo' failed in the namespace: $err" >&2
  exit 1
fi
unset ENDOSERVO_NETNS_INSIDE
exec "$@"
