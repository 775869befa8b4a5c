#!/usr/bin/env bash
# magscan's trainer against Stable-Baselines3 on Pendulum-v1, in one run on one machine with equal thread
# counts (issue 10's targets: SAC >= 1.3x SB3's env-steps/s, PPO >= 10x, returns at least SB3's).
#
#   bash nodes/policy/reference/compare_pendulum.sh [CONFIG] [--reps N] [--threads T] [--python PY]
#
# CONFIG names configs/pendulum_CONFIG.yaml (default sac; ppo, ppo_fused, sac_concurrent, ...); SB3 runs the
# algorithm it starts with, at SB3's equivalent settings (sb3_pendulum.py). T threads for both: magscan's
# --compute-threads and torch's intra-op threads.
#
# Alternates the two trainers N times (default 3; this machine is noisy), prints each run's env-steps/s and
# eval return, then the medians and their ratio. PY (default /opt/sb3/bin/python) needs
# nodes/policy/reference/requirements.txt. Runs go to a temporary directory that is removed at the end.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
repo="$(cd "$here/../../.." && pwd)"
config=sac reps=3 threads=1 python=/opt/sb3/bin/python
while [[ $# -gt 0 ]]; do
  case "$1" in
    --reps) reps="$2"; shift ;;
    --threads) threads="$2"; shift ;;
    --python) python="$2"; shift ;;
    --*) echo "compare_pendulum.sh: unknown option '$1' (--reps N, --threads T, --python PY)" >&2; exit 2 ;;
    *) config="$1" ;;
  esac
  shift
done
[[ -x "$python" ]] || { echo "compare_pendulum.sh: no python at $python (see nodes/policy/reference/sb3_pendulum.py)" >&2; exit 2; }
magscan="$repo/target/release/magscan"
[[ -x "$magscan" ]] || { echo "compare_pendulum.sh: build first (bash launch_scripts/build.sh)" >&2; exit 2; }
algo="${config%%_*}"
[[ "$algo" == sac || "$algo" == ppo ]] || { echo "compare_pendulum.sh: CONFIG must start with sac or ppo, not '$config'" >&2; exit 2; }
config_file="$repo/configs/pendulum_$config.yaml"
[[ -f "$config_file" ]] || { echo "compare_pendulum.sh: no $config_file" >&2; exit 2; }
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
ours=() theirs=()
for rep in $(seq 1 "$reps"); do
  out="$work/ours_$rep"
  # One compute thread for the network arithmetic; the environment steps on the trainer's thread.
  line=$("$magscan" train --env pendulum --config "$config_file" --out "$out" --compute-threads "$threads" 2>&1 | tr '\r' '\n' | grep "env-steps/s; done" | tail -1)
  rate=$(sed -E 's/.* ([0-9]+) env-steps\/s.*/\1/' <<<"$line")
  ret=$("$magscan" eval --env pendulum --policy "$out/policy.safetensors" --episodes 10 --seed 1000 --json 2>/dev/null \
    | "$python" -c 'import json,sys; print(round(json.load(sys.stdin)["mean_return"], 1))')
  echo "magscan $config run $rep: $rate env-steps/s, eval return $ret"
  ours+=("$rate")
  line=$(OMP_NUM_THREADS="$threads" MKL_NUM_THREADS="$threads" "$python" "$here/sb3_pendulum.py" "$algo" --threads "$threads")
  echo "$line (run $rep)"
  theirs+=("$(sed -E 's/.* ([0-9]+) env-steps\/s.*/\1/' <<<"$line")")
done
"$python" - "${ours[*]}" "${theirs[*]}" "$config" "$threads" <<'EOF'
import statistics, sys
ours = [float(x) for x in sys.argv[1].split()]
theirs = [float(x) for x in sys.argv[2].split()]
m, s = statistics.median(ours), statistics.median(theirs)
print(f"{sys.argv[3]}, {sys.argv[4]} thread(s): magscan median {m:.0f} env-steps/s, SB3 median {s:.0f}: {m / s:.2f}x")
EOF
