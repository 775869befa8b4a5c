# from the repository root (stop 41): the frozen-capsule fix (docs/RESULTS.md, "A capsule frozen in the stomach's rim")
M=target/release/magscan; P=nodes/policy/trained/ppo_relative_family/policy.safetensors
# the episode that froze before the fix (27.9 % then, 85.2 % now): its trace
$M eval --policy $P --episodes 1 --seed 1000002 --action-mode sample:0 --stomach builtin:1 --trace /tmp/builtin1_seed1000002.csv --json
# the held-out set on two more seed blocks, generalist (sampled) and lawnmower in the tall-stomach world
for seed in 2000000 3000000; do
  $M eval --policy $P --episodes 4 --seed $seed --action-mode sample:0 --stomach-set configs/stomachs_heldout.txt --json > docs/runs/frozen_capsule/generalist_heldout_seed$seed.json
  $M eval --policy lawnmower --world-config configs/world_tall_stomach.yaml --episodes 4 --seed $seed --stomach-set configs/stomachs_heldout.txt --json > docs/runs/frozen_capsule/lawnmower_tall_heldout_seed$seed.json
done
