#!/usr/bin/env bash
# Runs a networked test in a network namespace of its own: lo up, multicast on, a route for
# 224.0.0.0/4 on lo. Nothing it sends can leave the namespace. Needs root (or unshare -n);
# without it, the test runs on the host and needs the host's multicast set-up.
set -euo pipefail
if [ "${AURORA_IN_NETNS:-}" = 1 ]; then
  ip link set lo up
  ip link set lo multicast on
  ip route add 224.0.0.0/4 dev lo 2>/dev/null || true
  exec "$@"
fi
if unshare --net true 2>/dev/null; then
  AURORA_IN_NETNS=1 exec unshare --net "$0" "$@"
fi
echo "run_in_netns: cannot create a network namespace; running on the host network" >&2
exec "$@"
