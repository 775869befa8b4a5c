#!/usr/bin/env bash
# Re-records both shipped bags from scratch and prints `magscan compare` of the two (the paper's Table II):
#   1. the DRL run: launch_scripts/closed_loop.sh, lock-step, the shipped policy, $DRL_EPISODES episodes from seed
#      $DRL_SEED (seeds $DRL_SEED, $DRL_SEED+1, ...), so Table II has its spread;
#   2. the manual run: launch_scripts/manual.sh replaying bags/manual_person.keys (real time, 150 s), seed $MANUAL_SEED.
#
#   bags/record.sh [OUT_DIR]        (default: bags/ of this checkout; takes about 4 minutes)
#
# Environment: DRL_POLICY (default: the policy named in nodes/policy/trained/MAIN_POLICY), DRL_SEED (4242),
# DRL_EPISODES (20),
# DRL_ARGS (extra closed_loop.sh options, e.g. DRL_ARGS="--action-mode sample:1"), DRL_NAME (drl_ppo_seed$DRL_SEED),
# MANUAL_SEED (4242),
# MANUAL_KEYS (bags/manual_person.keys), MAP_PERIOD (/coverage/map every S s of sim time, 30: at the report times 60, 120 and 150 s; the maps are most of a bag, and the DRL bag holds 20 episodes), and
# MAGSCAN_NO_BUILD=1 to skip the build, MAGSCAN_LOG_DIR for the node logs (runs/record/DATE). Each bag is
# recorded into a staging directory and replaces the old one only when both runs succeeded. DDS runs inside
# a private network namespace (only lo) when unshare allows.
set -euo pipefail
SELF="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)/$(basename "${BASH_SOURCE[0]}")"
REPO="$(cd "$(dirname "$SELF")/.." && pwd)"
if [ "${1:-}" = -h ] || [ "${1:-}" = --help ]; then sed -n 2,16p "$SELF" | sed 's/^# \{0,1\}//'; exit 0; fi
[ $# -le 1 ] || { echo "record.sh: at most one argument (OUT_DIR)" >&2; exit 2; }
OUT="$(mkdir -p "${1:-$REPO/bags}" && cd "${1:-$REPO/bags}" && pwd)"
cd "$REPO"
DRL_POLICY="${DRL_POLICY:-$REPO/nodes/policy/trained/$(cat "$REPO/nodes/policy/trained/MAIN_POLICY")/policy.safetensors}"
DRL_SEED="${DRL_SEED:-4242}"
DRL_EPISODES="${DRL_EPISODES:-20}"
MANUAL_SEED="${MANUAL_SEED:-4242}"
MANUAL_KEYS="${MANUAL_KEYS:-$REPO/bags/manual_person.keys}"
MAP_PERIOD="${MAP_PERIOD:-30}"
read -r -a DRL_EXTRA <<<"${DRL_ARGS:-}"
DRL_NAME="${DRL_NAME:-drl_ppo_seed$DRL_SEED}"
MANUAL_NAME="manual_person"
STEPS=1500 # 150 s, the paper's episode

if [ -z "${MAGSCAN_RECORD_NETNS:-}" ] && command -v unshare >/dev/null && unshare -n true 2>/dev/null; then
    # Build with the network (cargo may need the registry), record without it: only lo, so no other
    # DDS participant can reach the graph and none of ours can leave the machine.
    if [ "${MAGSCAN_NO_BUILD:-0}" != 1 ]; then
        bash "$REPO/launch_scripts/build.sh" -q
    fi
    exec unshare -n env MAGSCAN_RECORD_NETNS=1 MAGSCAN_NO_BUILD=1 bash -c 'ip link set lo up; exec bash "$0" "$@"' "$SELF" "$OUT"
fi
if [ "${MAGSCAN_NO_BUILD:-0}" != 1 ]; then
    bash "$REPO/launch_scripts/build.sh" -q
fi
export MAGSCAN_NO_BUILD=1

[ -f "$DRL_POLICY" ] || { echo "record.sh: policy $DRL_POLICY not found" >&2; exit 1; }
[ -f "$MANUAL_KEYS" ] || { echo "record.sh: key script $MANUAL_KEYS not found" >&2; exit 1; }
STAGE="$(mktemp -d "$OUT/.record-XXXXXX")"
trap 'rm -rf "$STAGE"' EXIT
LOGS="${MAGSCAN_LOG_DIR:-$REPO/runs/record/$(date +%Y%m%d-%H%M%S)}"

MAP_ARGS=(--map-period "$MAP_PERIOD")

echo "== DRL run: $DRL_POLICY, $DRL_EPISODES episodes from seed $DRL_SEED, lock-step${DRL_ARGS:+, $DRL_ARGS}"
MAGSCAN_LOG_DIR="$LOGS/drl" bash "$REPO/launch_scripts/closed_loop.sh" --policy "$DRL_POLICY" --seed "$DRL_SEED" \
    --mode lockstep --steps "$STEPS" --episodes "$DRL_EPISODES" --bag "$STAGE/$DRL_NAME" "${MAP_ARGS[@]}" "${DRL_EXTRA[@]}"
echo "== manual run: teleop_node replaying $MANUAL_KEYS, seed $MANUAL_SEED, real time (150 s)"
MAGSCAN_LOG_DIR="$LOGS/manual" bash "$REPO/launch_scripts/manual.sh" --keys "$MANUAL_KEYS" --seed "$MANUAL_SEED" \
    --steps "$STEPS" --bag "$STAGE/$MANUAL_NAME" --map-period "$MAP_PERIOD"

declare -A EPISODES_OF=(["$DRL_NAME"]="$DRL_EPISODES" ["$MANUAL_NAME"]=1)
for name in "$DRL_NAME" "$MANUAL_NAME"; do
    [ -f "$STAGE/$name/metadata.yaml" ] || { echo "record.sh: $name was not recorded" >&2; exit 1; }
    rm -rf "${OUT:?}/$name"
    mv "$STAGE/$name" "$OUT/$name"
    bytes=$(stat -c %s "$OUT/$name/${name}_0.mcap")
    echo "$OUT/$name: $bytes bytes, $((bytes * 10 / (STEPS * ${EPISODES_OF[$name]}))) bytes per simulated second"
done
echo "== magscan compare"
"$REPO/target/release/magscan" compare "$OUT/$DRL_NAME" "$OUT/$MANUAL_NAME" --times 60,120,150
