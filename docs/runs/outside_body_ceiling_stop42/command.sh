#!/usr/bin/env bash
# Stop 42: the privileged planner's held-out ceiling with the magnet kept outside the body
# (configs/world_outside_body.yaml), at the policies' episode count (4 per stomach) and on a second seed block.
# docs/RESULTS.md, "Where issue 9 stands (stop 42)".
set -euo pipefail
cd "$(dirname "$0")/../../.."
D=docs/runs/outside_body_ceiling_stop42
E=./target/release/magscan
$E eval --policy planner --episodes 4 --seed 1000000 --stomach-set configs/stomachs_heldout.txt --world-config configs/world_outside_body.yaml --json > $D/planner_heldout_seed1000000.json
$E eval --policy planner --episodes 2 --seed 2000000 --stomach-set configs/stomachs_heldout.txt --world-config configs/world_outside_body.yaml --json > $D/planner_heldout_seed2000000.json
