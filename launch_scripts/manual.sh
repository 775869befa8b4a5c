#!/usr/bin/env bash
# Manual control: sim_node (real time) + magnet_actuator_node + teleop_node (+ recorder_node with --bag).
#
#   launch_scripts/manual.sh [--keys FILE] [--bag DIR] [--seed S] [--rate F] [--steps N] [--map-period S]
#                            [--foxglove [PORT]]
#
# Without --keys the terminal drives the magnet with teleop_twist_keyboard's keys (Shift+U/I/O/J/L/M/</>
# strafe in x/y); with --keys the timed key script is replayed. --map-period: /coverage/map every S s of
# sim time (the sim's default 1 s; a bag's size is mostly this topic). --foxglove [PORT]: watch it in the
# Foxglove app (foxglove_node on ws://127.0.0.1:PORT, 8765 by default). teleop_twist_keyboard works too:
#   ros2 run teleop_twist_keyboard teleop_twist_keyboard --ros-args -r cmd_vel:=/magnet/cmd_vel
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"

KEYS=""; FOXGLOVE_PORT=""; BAG=""; SEED=0; RATE=1.0; STEPS=1500; MAP_PERIOD=""
usage() { sed -n 2,11p "$0" | sed 's/^# \{0,1\}//' >&2; exit 2; }
while [ $# -gt 0 ]; do
    case "$1" in
        --keys) KEYS="${2:?--keys needs a file}"; shift 2 ;;
        --bag) BAG="${2:?--bag needs a value}"; shift 2 ;;
        --seed) SEED="${2:?--seed needs a value}"; shift 2 ;;
        --rate) RATE="${2:?--rate needs a value}"; shift 2 ;;
        --steps) STEPS="${2:?--steps needs a value}"; shift 2 ;;
        --map-period) MAP_PERIOD="${2:?--map-period needs a value}"; shift 2 ;;
        --foxglove) parse_foxglove "$@"; shift "$SHIFT" ;;
        -h|--help) usage ;;
        *) echo "manual.sh: unknown option $1" >&2; usage ;;
    esac
done
if [ -n "$KEYS" ] && [ ! -f "$KEYS" ]; then echo "manual.sh: key script $KEYS not found" >&2; exit 1; fi
if [ -n "$BAG" ] && [ -e "$BAG" ]; then echo "manual.sh: $BAG exists; not overwriting it" >&2; exit 2; fi

build_nodes

if [ -n "$BAG" ]; then
    start_node recorder_node "$BIN/recorder_node" --ros-args -p "bag:=$BAG"
fi
[ -n "$FOXGLOVE_PORT" ] && start_foxglove "$FOXGLOVE_PORT"
start_node magnet_actuator_node "$BIN/magnet_actuator_node" --ros-args -p mode:=realtime
# end_on_bounds:=false: a person's run is not ended by the RL bounds rules (which stay for training and
# evaluation); the actuator holds the magnet at its workspace edge, as a robot's joint limits do.
SIM_PARAMS=(-p mode:=realtime -p "rate:=$RATE" -p "seed:=$SEED" -p "steps:=$STEPS" -p end_on_bounds:=false)
[ -n "$MAP_PERIOD" ] && SIM_PARAMS+=(-p "coverage_map_period_s:=$MAP_PERIOD")
# With a bag, the sim waits until the recorder subscribes to its topics (no fixed sleep), as closed_loop.sh does.
[ -n "$BAG" ] && SIM_PARAMS+=(-p "wait_for_subscribers:=true")
start_node sim_node "$BIN/sim_node" --ros-args "${SIM_PARAMS[@]}"
SIM_PID="${PIDS[-1]}"
if [ -n "$KEYS" ]; then
    start_node teleop_node "$BIN/teleop_node" --keys "$KEYS"
    tail -n +1 -f "$LOG_DIR/sim_node.out" --pid "$SIM_PID" &
    wait_for sim_node
else
    # Interactive: teleop owns the terminal and shows the time and coverage as they change; it ends with
    # the episode (or Ctrl-C). Then the sim's end-of-run summary, once the sim has written it.
    echo "manual.sh: the sim's log is $LOG_DIR/sim_node.out" >&2
    "$BIN/teleop_node" || true
    for _ in $(seq 50); do kill -0 "$SIM_PID" 2>/dev/null || break; sleep 0.1; done
    cat "$LOG_DIR/sim_node.out"
fi
