#!/usr/bin/env bash
# Stop 42: the records behind the main command's switch to the generalist (docs/RESULTS.md, "Generalist", stop 42).
set -euo pipefail
cd "$(dirname "$0")/../../.."
D=docs/runs/main_policy_stop42
G=nodes/policy/trained/ppo_relative_family/policy.safetensors
M=nodes/policy/trained/ppo_extended_shapes/policy.safetensors
E=./target/release/magscan
# Each policy in its own world (the world.yaml beside it; none beside ppo_extended_shapes: the default world).
$E eval --policy $M --episodes 2 --seed 1000000 --action-mode sample:0 --stomach-set configs/stomachs_validation.txt --json > $D/ppo_extended_shapes_validation.json
$E eval --policy $G --episodes 20 --seed 4242 --action-mode sample:0 --json > $D/generalist_seed4242.json
$E eval --policy $M --episodes 20 --seed 4242 --action-mode sample:0 --json > $D/ppo_extended_shapes_seed4242.json
# The generalist in the default world instead of its own (record only).
$E eval --policy $G --world-config configs/world.yaml --episodes 20 --seed 1000000 --action-mode sample:0 --json > $D/generalist_default_world_seed1000000.json
