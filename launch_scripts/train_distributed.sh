#!/usr/bin/env bash
# Training across processes (and machines) over the ROS 2 graph: one learner_node and N rollout_nodes
# on this machine, writing the same output as `magscan train` (progress bar, progress.csv with two more
# columns, curves, checkpoints, policy). Synchronous PPO gives the policy `magscan train` gives.
#
#   launch_scripts/train_distributed.sh [--env capsule|pendulum] --config C --out DIR --workers N
#        [--observation paper|extended|relative|frontier] [--max-steps N] [--stomach S] [--resume CKPT]
#        [--init-from POLICY] [--worker-timeout S] [--publish-every K]
#
# --init-from starts a new run from a policy's networks (fine-tuning, as `magscan train --init-from`).
# Workers' logs are in runs/launch/<time>/rollout_K.err. DDS stays on loopback unless
# ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET is set; several hosts: see README "Training across machines".
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"

ENV=capsule; CONFIG=""; OUT=""; WORKERS=2; OBS=paper; MAX_STEPS=0; STOMACH=""; RESUME=""; INIT=""; TIMEOUT=""; EVERY=""
usage() { sed -n 2,12p "$0" | sed 's/^# \{0,1\}//' >&2; exit 2; }
while [ $# -gt 0 ]; do
    case "$1" in
        --env) ENV="${2:?--env needs a value}"; shift 2 ;;
        --config) CONFIG="${2:?--config needs a value}"; shift 2 ;;
        --out) OUT="${2:?--out needs a value}"; shift 2 ;;
        --workers) WORKERS="${2:?--workers needs a value}"; shift 2 ;;
        --observation) OBS="${2:?--observation needs a value}"; shift 2 ;;
        --max-steps) MAX_STEPS="${2:?--max-steps needs a value}"; shift 2 ;;
        --stomach) STOMACH="${2:?--stomach needs a value}"; shift 2 ;;
        --resume) RESUME="${2:?--resume needs a value}"; shift 2 ;;
        --init-from) INIT="${2:?--init-from needs a value}"; shift 2 ;;
        --worker-timeout) TIMEOUT="${2:?--worker-timeout needs a value}"; shift 2 ;;
        --publish-every) EVERY="${2:?--publish-every needs a value}"; shift 2 ;;
        -h|--help) usage ;;
        *) echo "train_distributed.sh: unknown option $1" >&2; usage ;;
    esac
done
[ -n "$CONFIG" ] || { echo "train_distributed.sh: --config is required" >&2; usage; }
[ -n "$OUT" ] || { echo "train_distributed.sh: --out is required" >&2; usage; }
case "$WORKERS" in ''|*[!0-9]*|0) echo "train_distributed.sh: --workers must be a positive integer" >&2; exit 2 ;; esac
case "$ENV" in capsule|pendulum) ;; *) echo "train_distributed.sh: --env must be capsule or pendulum" >&2; exit 2 ;; esac

build_nodes
TASK=(-p "task.env:=$ENV" -p "task.config:=$CONFIG" -p "task.observation:=$OBS" -p "task.max_steps:=$MAX_STEPS")
[ -n "$STOMACH" ] && TASK+=(-p "task.world.stomach:=$STOMACH")
LEARNER=(-p "out:=$OUT" -p "workers:=$WORKERS")
[ -n "$RESUME" ] && LEARNER+=(-p "resume:=$RESUME")
[ -n "$INIT" ] && LEARNER+=(-p "init_from:=$INIT")
[ -n "$TIMEOUT" ] && LEARNER+=(-p "worker_timeout_s:=$TIMEOUT")
[ -n "$EVERY" ] && LEARNER+=(-p "publish_every:=$EVERY")

for ((k = 0; k < WORKERS; k++)); do
    start_node "rollout_$k" "$BIN/rollout_node" --ros-args -r "__node:=rollout_$k" "${TASK[@]}" -p "worker_index:=$k" -p "workers:=$WORKERS"
done
# The learner in the foreground (its progress bar on this terminal); a worker that dies is dropped
# by the learner, not fatal here.
rc=0
"$BIN/learner_node" --ros-args "${TASK[@]}" "${LEARNER[@]}" || rc=$?
exit "$rc"
