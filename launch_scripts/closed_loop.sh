#!/usr/bin/env bash
# The whole loop over DDS: sim_node + magnet_actuator_node + policy_node (+ recorder_node with --bag).
# Prints the coverage at 60/120/150 s and a JSON summary line.
#
#   launch_scripts/closed_loop.sh [--policy CKPT|random|lawnmower] [--seed S] [--mode lockstep|realtime]
#                                 [--rate F] [--bag DIR] [--steps N] [--action-mode mean|sample[:SEED]]
#                                 [--map-period S] [--namespace NS] [--episodes N] [--foxglove [PORT]]
#                                 [--world-config W.yaml]
# Defaults: the shipped policy named in nodes/policy/trained/MAIN_POLICY acting by sampling (sample:0, ML-Agents' default inference; `mean` for the
# deterministic action; scripted policies only have `mean`), seed 0, lock-step, /coverage/map every 10 s
# of sim time when recording (--bag), else the sim's default; one episode (--episodes N: seeds S, S+1, ...).
# --foxglove [PORT]: also serve the loop to the Foxglove app (foxglove_node on ws://127.0.0.1:PORT, 8765 by
# default) and, unless --mode is given, run in real time so there is something to watch.
# --world-config W.yaml: the world every node runs (configs/world.yaml's keys); by default a checkpoint's own,
# the world.yaml beside it that magscan train wrote (the world it trained in), else the default world.
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"

# The main command's policy: the shipped policy named in nodes/policy/trained/MAIN_POLICY (its one home).
POLICY="lawnmower"
MAIN_POLICY="$REPO/nodes/policy/trained/$(cat "$REPO/nodes/policy/trained/MAIN_POLICY")/policy.safetensors"
[ -f "$MAIN_POLICY" ] && POLICY="$MAIN_POLICY"
SEED=0; MODE=""; FOXGLOVE_PORT=""; RATE=1.0; BAG=""; STEPS=1500; ACTION_MODE=""; MAP_PERIOD=""; NS=(); EPISODES=1
WORLD_CONFIG=""
usage() { sed -n 2,15p "$0" | sed 's/^# \{0,1\}//' >&2; exit 2; }
while [ $# -gt 0 ]; do
    case "$1" in
        --policy) POLICY="${2:?--policy needs a value}"; shift 2 ;;
        --seed) SEED="${2:?--seed needs a value}"; shift 2 ;;
        --mode) MODE="${2:?--mode needs a value}"; shift 2 ;;
        --rate) RATE="${2:?--rate needs a value}"; shift 2 ;;
        --bag) BAG="${2:?--bag needs a value}"; shift 2 ;;
        --steps) STEPS="${2:?--steps needs a value}"; shift 2 ;;
        --action-mode) ACTION_MODE="${2:?--action-mode needs a value}"; shift 2 ;;
        --map-period) MAP_PERIOD="${2:?--map-period needs a value}"; shift 2 ;;
        --episodes) EPISODES="${2:?--episodes needs a value}"; shift 2 ;;
        --world-config) WORLD_CONFIG="${2:?--world-config needs a value}"; shift 2 ;;
        --foxglove) parse_foxglove "$@"; shift "$SHIFT" ;;
        --namespace) [ -n "${2:-}" ] || { echo "closed_loop.sh: --namespace needs a value" >&2; exit 2; }; NS=(-r "__ns:=/${2#/}"); shift 2 ;;
        -h|--help) usage ;;
        *) echo "closed_loop.sh: unknown option $1" >&2; usage ;;
    esac
done
[ -z "$MODE" ] && { [ -n "$FOXGLOVE_PORT" ] && MODE=realtime || MODE=lockstep; }
case "$MODE" in lockstep|realtime) ;; *) echo "closed_loop.sh: --mode must be lockstep or realtime" >&2; exit 2 ;; esac
if [ -n "$BAG" ] && [ -e "$BAG" ]; then echo "closed_loop.sh: $BAG exists; not overwriting it" >&2; exit 2; fi

if [ -z "$ACTION_MODE" ]; then
    case "$POLICY" in random|lawnmower|constant:*) ACTION_MODE=mean ;; *) ACTION_MODE=sample:0 ;; esac
fi
SIM_EXTRA=(-p "episodes:=$EPISODES")
[ -z "$MAP_PERIOD" ] && [ -n "$BAG" ] && MAP_PERIOD=10
[ -n "$MAP_PERIOD" ] && SIM_EXTRA+=(-p "coverage_map_period_s:=$MAP_PERIOD")

build_nodes

# The world: one params file gives sim_node and policy_node the whole world and the actuator node its
# `actuator` section (each node's own parameter names).
if [ -z "$WORLD_CONFIG" ]; then
    case "$POLICY" in random|lawnmower|constant:*) ;; *) [ -f "$(dirname "$POLICY")/world.yaml" ] && WORLD_CONFIG="$(dirname "$POLICY")/world.yaml" ;; esac
fi
WORLD_ARGS=()
if [ -n "$WORLD_CONFIG" ]; then
    [ -f "$WORLD_CONFIG" ] || { echo "closed_loop.sh: world config $WORLD_CONFIG not found" >&2; exit 1; }
    world_params_file "$WORLD_CONFIG" >"$LOG_DIR/world_params.yaml"
    WORLD_ARGS=(--params-file "$LOG_DIR/world_params.yaml")
    echo "world: $WORLD_CONFIG" >&2
fi

# Fail before starting anything when the checkpoint is missing or corrupt (one-line error).
case "$POLICY" in random|lawnmower|constant:*) ;; *) [ -f "$POLICY" ] || { echo "closed_loop.sh: policy checkpoint $POLICY not found" >&2; exit 1; } ;; esac

if [ -n "$BAG" ]; then
    start_node recorder_node "$BIN/recorder_node" --ros-args "${NS[@]}" -p "bag:=$BAG"
    # The sim waits until the recorder has subscribed to every topic before its first sample.
    SIM_EXTRA+=(-p "wait_for_subscribers:=true")
fi
[ -n "$FOXGLOVE_PORT" ] && start_foxglove "$FOXGLOVE_PORT" "${NS[@]}"
start_node magnet_actuator_node "$BIN/magnet_actuator_node" --ros-args "${NS[@]}" "${WORLD_ARGS[@]}" -p "mode:=$MODE"
start_node policy_node "$BIN/policy_node" --ros-args "${NS[@]}" "${WORLD_ARGS[@]}" -p "mode:=$MODE" -p "policy:=$POLICY" -p "action_mode:=$ACTION_MODE" -p "steps:=$STEPS"
start_node sim_node "$BIN/sim_node" --ros-args "${NS[@]}" "${WORLD_ARGS[@]}" -p "mode:=$MODE" -p "rate:=$RATE" -p "seed:=$SEED" -p "steps:=$STEPS" "${SIM_EXTRA[@]}"
# Echo the sim's coverage lines as they come.
tail -n +1 -f "$LOG_DIR/sim_node.out" --pid "${PIDS[-1]}" &
TAIL=$!
rc=0
wait_for sim_node || rc=$?
wait "$TAIL" 2>/dev/null || true
[ "$rc" -eq 0 ] || { echo "closed_loop.sh: sim_node failed (exit $rc):" >&2; tail -n 3 "$LOG_DIR/sim_node.err" >&2; exit "$rc"; }
