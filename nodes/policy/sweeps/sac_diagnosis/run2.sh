#!/usr/bin/env bash
# Re-runs the SAC diagnosis (issue 10): runs D and E (150k steps each) on the extended observation, one after
# another, into runs/sac_diagnosis/. ~10-13 min each on one core of this machine.
set -euo pipefail
cd "$(dirname "$0")/../../../.."
BIN=${CARGO_TARGET_DIR:-target}/release/magscan
for c in d_strength100 e_initent001; do
  "$BIN" train --env capsule --observation extended --config "nodes/policy/sweeps/sac_diagnosis/configs/$c.yaml" --out "runs/sac_diagnosis/$c"
done
