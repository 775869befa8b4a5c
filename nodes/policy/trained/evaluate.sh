#!/usr/bin/env bash
# Re-measures the shipped capsule policies (the figures in nodes/policy/README.md and docs/RESULTS.md):
# 20 episodes from seeds 1000000.. (training used seeds from 0), for each policy in both action modes
# (mean = deterministic; sample = ML-Agents' default inference), on the default stomach and on unseen
# seeded shapes (builtin:1..5, 4 episodes each = 20), and on the held-out set configs/stomachs_heldout.txt
# (4 episodes on each stomach, one row per stomach). Writes eval_*.json beside each policy.
# `reference` measures the lawnmower and the privileged planner (the coverage ceiling, sim_core::planner;
# about 30 s per episode on 2 cores, so 2 episodes per held-out stomach) into reference/{lawnmower,planner}/;
# `reference-tall` the same in the tall-stomach world (configs/world_tall_stomach.yaml), into *_tall.json.
# A policy with a world.yaml beside it (the world it trained in, written by magscan train) is evaluated in
# that world (magscan eval's rule); the others in the default world.
# Usage: bash nodes/policy/trained/evaluate.sh [POLICY_DIR... | reference | reference-tall]
#        (default: every shipped capsule policy)
set -euo pipefail
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
REPO="$(cd "$HERE/../../.." && pwd)"
MAGSCAN="${MAGSCAN:-$REPO/target/release/magscan}"
[ -x "$MAGSCAN" ] || bash "$REPO/launch_scripts/build.sh" -q
SEED=1000000
EPISODES="${EPISODES:-20}"  # a multiple of the number of shapes
SHAPES=(1 2 3 4 5)
cd "$REPO"  # the JSONs name the set file by this relative path
HELDOUT=configs/stomachs_heldout.txt
HELDOUT_EPISODES=4
# Runs `magscan eval ARGS... --json` into FILE through a temporary file, renamed on success: a killed run
# leaves the last good figures in place.  Usage: eval_into FILE ARGS...
eval_into() { local out="$1"; shift; "$MAGSCAN" eval "$@" --json >"$out.tmp"; mv "$out.tmp" "$out"; }
summary() { python3 -c 'import json,sys; m=json.load(open(sys.argv[1]))["mean_coverage_at"]; print("%6.2f %6.2f %6.2f" % (m["60"], m["120"], m["150"]))' "$1"; }
dirs=("$@")
[ ${#dirs[@]} -gt 0 ] || dirs=(ppo ppo_extended ppo_extended_shapes ppo_relative_family sac)
printf '%-14s %-7s %-8s %6s %6s %6s\n' policy mode stomach 60s 120s 150s
for d in "${dirs[@]}"; do
    if [ "$d" = reference ] || [ "$d" = reference-tall ]; then
        world=(); suffix=""
        [ "$d" = reference-tall ] && { world=(--world-config configs/world_tall_stomach.yaml); suffix=_tall; }
        for ref in lawnmower planner; do
            dir="$HERE/reference/$ref"; mkdir -p "$dir"
            eval_into "$dir/eval_seed$SEED$suffix.json" --policy $ref --episodes $EPISODES --seed $SEED "${world[@]}"
            printf '%-14s %-7s %-8s %s\n' "$ref$suffix" - default "$(summary "$dir/eval_seed$SEED$suffix.json")"
            n=$HELDOUT_EPISODES; [ $ref = planner ] && n=2
            eval_into "$dir/eval_heldout$suffix.json" --policy $ref --episodes $n --seed $SEED --stomach-set "$HELDOUT" "${world[@]}"
            printf '%-14s %-7s %-8s %s\n' "$ref$suffix" - held-out "$(summary "$dir/eval_heldout$suffix.json")"
        done
        continue
    fi
    dir="$HERE/$d"
    for mode in mean sample; do
        am="$mode"; [ "$mode" = sample ] && am="sample:0"
        out="$dir/eval_${mode}_seed$SEED.json"
        eval_into "$out" --policy "$dir/policy.safetensors" --episodes $EPISODES --seed $SEED --action-mode "$am"
        printf '%-14s %-7s %-8s %s\n' "$d" "$mode" default "$(summary "$out")"
        # Unseen shapes: one JSON per shape, then the mean over all 20 episodes.
        parts=()
        for s in "${SHAPES[@]}"; do
            part="$dir/.unseen_${mode}_$s.json"
            "$MAGSCAN" eval --policy "$dir/policy.safetensors" --episodes $((EPISODES / ${#SHAPES[@]})) --seed $((SEED + 100 * s)) \
                --stomach "builtin:$s" --action-mode "$am" --json >"$part"
            parts+=("$part")
        done
        out="$dir/eval_${mode}_unseen_builtin1-5.json"
        python3 - "$out" "${parts[@]}" <<'PY'
import json, sys
out, parts = sys.argv[1], sys.argv[2:]
runs = [json.load(open(p)) for p in parts]
eps = [e for r in runs for e in r["episodes"]]
mean = {t: sum(e["coverage_at"][t] for e in eps) / len(eps) for t in ("60", "120", "150")}
json.dump({"policy": runs[0]["policy"], "stomachs": [f"builtin:{i + 1}" for i in range(len(runs))],
           "episodes": eps, "mean_coverage_at": mean}, open(out + ".tmp", "w"))
import os
os.replace(out + ".tmp", out)
PY
        rm -f "${parts[@]}"
        printf '%-14s %-7s %-8s %s\n' "$d" "$mode" unseen "$(summary "$out")"
        out="$dir/eval_${mode}_heldout.json"
        eval_into "$out" --policy "$dir/policy.safetensors" --episodes $HELDOUT_EPISODES --seed $SEED --action-mode "$am" --stomach-set "$HELDOUT"
        printf '%-14s %-7s %-8s %s\n' "$d" "$mode" held-out "$(summary "$out")"
    done
done
