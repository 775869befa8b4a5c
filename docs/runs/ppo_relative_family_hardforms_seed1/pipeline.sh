#!/bin/bash
# Stop 37: hard-forms PPO seeds (the rule: docs/RESULTS.md, "Stop 37: the hard forms"). Train two side by side, then evaluate.
# run from the repository root
M=target/release/magscan
train() { s=$1; R=runs/hardforms_s$s; [ -f $R/policy.safetensors ] && [ -f $R/done ] && return
  $M train --env capsule --observation relative --world-config configs/world_tall_stomach.yaml --config configs/capsule_ppo_relative_family_hardforms_seed$s.yaml --max-steps 2500000 --out $R > runs/hardforms_s$s.log 2>&1 && touch $R/done; }
evals() { s=$1; R=runs/hardforms_s$s
  $M eval --policy $R/policy.safetensors --action-mode sample:0 --episodes 2 --seed 1000000 --stomach-set configs/stomachs_validation.txt --json > $R/eval_sample_validation.json 2>/dev/null
  $M eval --policy $R/policy.safetensors --action-mode sample:0 --episodes 20 --seed 1000000 --json > $R/eval_sample_seed1000000.json 2>/dev/null
  $M eval --policy $R/policy.safetensors --action-mode sample:0 --episodes 2 --seed 1000000 --stomach-set configs/stomachs_family_unseen.txt --json > $R/eval_sample_family_unseen.json 2>/dev/null; }
v150() { python3 -c "import json;print(json.load(open('$1'))['mean_coverage_at']['150'])"; }
train 1 & train 2 & wait
evals 1 & evals 2 & wait
a=$(v150 runs/hardforms_s1/eval_sample_validation.json); b=$(v150 runs/hardforms_s2/eval_sample_validation.json)
echo "validation 150 s: seed1 $a seed2 $b" >> runs/hardforms.log
if python3 -c "import sys; sys.exit(0 if ($a < 78.25 and $b < 78.25) else 1)"; then echo "both below 78.25: stop" >> runs/hardforms.log; exit 0; fi
train 3 & train 4 & wait
evals 3 & evals 4 & wait
echo "all done" >> runs/hardforms.log
