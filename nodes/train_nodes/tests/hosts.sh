#!/usr/bin/env bash
# Three "hosts" on one machine for distributed training (run by tests/graph.rs inside `unshare -n`, a
# private network namespace: nothing here can reach the machine's interfaces). Each host is a network
# namespace of its own (held by a `sleep`), joined to a bridge by a veth pair, with a 192.0.2.0/24
# test address (RFC 5737). The learner runs on host 1, workers on hosts 2 and 3, with discovery opened
# deliberately (ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET), as the README's multi-host recipe does.
#
#   hosts.sh BIN_DIR OUT_DIR MAX_STEPS DOMAIN
#
# DOMAIN: the ROS_DOMAIN_ID, magscan_ros::test_domains::TRAIN_THREE_NAMESPACES (passed by tests/graph.rs).
set -euo pipefail
BIN="$1"; OUT="$2"; STEPS="$3"; DOMAIN="$4"
if [ "$(readlink /proc/self/ns/net)" = "$(readlink /proc/1/ns/net)" ]; then
    echo "hosts.sh: refusing to run in the machine's own network namespace (run it under unshare -n)" >&2
    exit 1
fi
ip link set lo up
ip link add br0 type bridge
ip link set br0 up
HOLDERS=()
W=()
# The workers too: after a failed learner they would wait for a policy forever.
cleanup() { kill "${W[@]}" "${HOLDERS[@]}" 2>/dev/null || true; }
trap cleanup EXIT
for i in 1 2 3; do
    unshare -n sleep 600 &
    HOLDERS+=("$!")
done
sleep 0.2
for i in 1 2 3; do
    pid=${HOLDERS[$((i - 1))]}
    ip link add "veth$i" type veth peer name eth0 netns "$pid"
    ip link set "veth$i" master br0
    ip link set "veth$i" up
    nsenter -t "$pid" -n sh -c "ip link set lo up; ip link set eth0 up; ip addr add 192.0.2.$i/24 dev eth0; ip route add default dev eth0"
done
echo "learner at 192.0.2.1, workers at 192.0.2.2 and 192.0.2.3 (bridge br0)"
# Opened deliberately, and only in these namespaces: run_all.sh exports ROS_LOCALHOST_ONLY=1, which would win.
unset ROS_LOCALHOST_ONLY
export ROS_DOMAIN_ID="$DOMAIN" ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET
TASK=(-p task.env:=pendulum -p task.config:=configs/pendulum_ppo.yaml -p "task.max_steps:=$STEPS")
for k in 0 1; do
    nsenter -t "${HOLDERS[$((k + 1))]}" -n "$BIN/rollout_node" --ros-args -r "__node:=rollout_$k" "${TASK[@]}" -p "worker_index:=$k" -p workers:=2 &
    W+=("$!")
done
nsenter -t "${HOLDERS[0]}" -n timeout 90 "$BIN/learner_node" --ros-args "${TASK[@]}" -p "out:=$OUT" -p workers:=2
for w in "${W[@]}"; do wait "$w"; done
