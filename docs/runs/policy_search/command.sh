# from the repository root
# These JSONs were measured (stop 37) on the stop-30 generalist, which stop 40 replaced: take it from git history.
M=target/release/magscan; G=/tmp/generalist_stop30.safetensors; W=configs/world_tall_stomach.yaml
git show 9b0a95c:nodes/policy/trained/ppo_relative_family/policy.safetensors > $G
# (stop 40, the generalist shipped then, 8 samples, held-out only: eval_heldout_tall_stop40.json)
# $M eval --policy planner --planner-proposals nodes/policy/trained/ppo_relative_family/policy.safetensors --episodes 2 --seed 1000000 --stomach-set configs/stomachs_heldout.txt --world-config $W --json > docs/runs/policy_search/eval_heldout_tall_stop40.json
$M eval --policy planner --planner-proposals $G --episodes 2 --seed 1000000 --stomach-set configs/stomachs_validation.txt --world-config $W --json > docs/runs/policy_search/eval_validation_tall.json
$M eval --policy planner --planner-proposals $G --episodes 2 --seed 1000000 --stomach-set configs/stomachs_heldout.txt --world-config $W --json > docs/runs/policy_search/eval_heldout_tall.json
$M eval --policy planner --planner-proposals $G --planner-model-epm-scale 1.1 --episodes 2 --seed 1000000 --stomach-set configs/stomachs_heldout.txt --world-config $W --json > docs/runs/policy_search/eval_heldout_tall_epm1.1.json
$M eval --policy planner --planner-proposals $G --episodes 20 --seed 1000000 --world-config $W --json > docs/runs/policy_search/eval_seed1000000_tall.json
# 16 samples (chosen on validation: 92.26 against 91.07 % at 150 s with 8), then the held-out set once
$M eval --policy planner --planner-proposals $G --planner-proposal-count 16 --episodes 2 --seed 1000000 --stomach-set configs/stomachs_validation.txt --world-config $W --json > docs/runs/policy_search/eval_validation_tall_16samples.json
$M eval --policy planner --planner-proposals $G --planner-proposal-count 16 --episodes 2 --seed 1000000 --stomach-set configs/stomachs_heldout.txt --world-config $W --json > docs/runs/policy_search/eval_heldout_tall_16samples.json
