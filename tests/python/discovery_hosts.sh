#!/usr/bin/env bash
# One discovery case of test_discovery_veth.py, run under `unshare -n` (a private network namespace: nothing
# here can reach the machine's interfaces). The namespace gets `lo` and a veth pair with RFC 5737 test
# addresses, so it looks like a host with a network interface, where DDS implementations choose that
# interface over loopback. sim_node runs here; the Cyclone DDS peer runs either here too ("same host") or in a
# second namespace at the veth pair's other end ("other host").
#
#   discovery_hosts.sh BIN_DIR DOMAIN OURS_RANGE PEER_URI PEER_WHERE SECONDS
#
# OURS_RANGE: "default" (ROS_AUTOMATIC_DISCOVERY_RANGE unset) or a value for it (e.g. SUBNET).
# PEER_URI: the peer's CYCLONEDDS_URI ("" = Cyclone's own defaults, as a stock ROS 2 install has them).
# PEER_WHERE: same_host | other_host. Prints the number of /capsule/odom messages the peer received.
set -euo pipefail
BIN="$1"; DOMAIN="$2"; OURS="$3"; PEER_URI="$4"; WHERE="$5"; SECONDS_="$6"
if [ "$(readlink /proc/self/ns/net)" = "$(readlink /proc/1/ns/net)" ]; then
    echo "discovery_hosts.sh: refusing to run in the machine's own network namespace (run it under unshare -n)" >&2
    exit 1
fi
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
PY="${MAGSCAN_PYTHON:-python3}"
ip link set lo up
HOLDER=""
SIM=""
cleanup() { kill $SIM $HOLDER 2>/dev/null || true; }
trap cleanup EXIT
if [ "$WHERE" = other_host ]; then
    unshare -n sleep 120 &
    HOLDER=$!
    sleep 0.2
    ip link add veth0 type veth peer name eth0 netns "$HOLDER"
    nsenter -t "$HOLDER" -n sh -c "ip link set lo up; ip addr add 192.0.2.2/24 dev eth0; ip link set eth0 up"
else
    ip link add veth0 type veth peer name veth1
    ip addr add 192.0.2.2/24 dev veth1
    ip link set veth1 up
fi
ip addr add 192.0.2.1/24 dev veth0
ip link set veth0 up
# What each side sees of the environment is set here, explicitly (run_all.sh exports ROS_LOCALHOST_ONLY=1).
unset ROS_LOCALHOST_ONLY ROS_AUTOMATIC_DISCOVERY_RANGE CYCLONEDDS_URI
(
    [ "$OURS" = default ] || export ROS_AUTOMATIC_DISCOVERY_RANGE="$OURS"
    exec env ROS_DOMAIN_ID="$DOMAIN" "$BIN/sim_node" --ros-args -p mode:=realtime -p rate:=2.0 -p steps:=10000 \
        -p publish_mesh:=false -p coverage_map_period_s:=0.0
) > /dev/null 2>&1 &
SIM=$!
cd "$HERE"
if [ "$WHERE" = other_host ]; then
    nsenter -t "$HOLDER" -n env CYCLONEDDS_URI="$PEER_URI" "$PY" discovery_peer.py "$DOMAIN" "$SECONDS_"
else
    env CYCLONEDDS_URI="$PEER_URI" "$PY" discovery_peer.py "$DOMAIN" "$SECONDS_"
fi
