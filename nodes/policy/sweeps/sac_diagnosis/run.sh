#!/usr/bin/env bash
# Re-runs the SAC diagnosis (issue 10): three 150k-step SAC runs on the extended observation, one after
# another, into runs/sac_diagnosis/. ~10 min each on one core of this machine.
set -euo pipefail
cd "$(dirname "$0")/../../../.."
BIN=${CARGO_TARGET_DIR:-target}/release/magscan
for c in a_base b_strength10 c_strength10_gamma995; do
  "$BIN" train --env capsule --observation extended --config "nodes/policy/sweeps/sac_diagnosis/configs/$c.yaml" --out "runs/sac_diagnosis/$c"
done
