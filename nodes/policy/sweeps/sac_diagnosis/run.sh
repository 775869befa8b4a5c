#!/usr/bin/env bash
# Re-runs the SAC diagnosis (issue 10; nodes/policy/README.md, "Why SAC lagged"): seven 150k-step SAC runs,
# one after another, into runs/sac_diagnosis/ (10-16 min each on one core here). D, E and F were stopped
# by hand at 90k, 40k and 70k steps in the recorded runs (to free a core once their trend was clear).
#   bash nodes/policy/sweeps/sac_diagnosis/run.sh [RUN...]     (default: all; e.g. g_strength10_target_entropy1)
set -euo pipefail
cd "$(dirname "$0")/../../../.."
BIN=${CARGO_TARGET_DIR:-target}/release/magscan
[ -x "$BIN" ] || cargo build -q --release -p magscan
runs=("$@")
[ ${#runs[@]} -gt 0 ] || runs=(a_base b_strength10 c_strength10_gamma995 d_strength100 e_initent001 f_strength10_paper_obs g_strength10_target_entropy1)
for c in "${runs[@]}"; do
  obs=extended
  case "$c" in *paper_obs) obs=paper ;; esac
  "$BIN" train --env capsule --observation "$obs" --config "nodes/policy/sweeps/sac_diagnosis/configs/$c.yaml" --out "runs/sac_diagnosis/$c"
done
