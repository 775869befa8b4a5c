#!/bin/bash
# usage: bash docs/runs/expert_iteration_c/eval_first_test.sh POLICY OUTDIR (paths from the repository root): stop 38's first test sets, sampled
cd "$(dirname "$0")/../../.."
M=target/release/magscan; P=$1; O=$2; mkdir -p $O
W="--world-config configs/world_tall_stomach.yaml"
$M eval --policy $P --action-mode sample:0 --episodes 20 --seed 1000000 $W --json > $O/eval_sample_seed1000000.json 2>/dev/null
$M eval --policy $P --action-mode sample:0 --episodes 2 --seed 1000000 $W --stomach-set configs/stomachs_validation.txt --json > $O/eval_sample_validation.json 2>/dev/null
$M eval --policy $P --action-mode sample:0 --episodes 2 --seed 1000000 $W --stomach-set configs/stomachs_family_unseen.txt --json > $O/eval_sample_family_unseen.json 2>/dev/null
for f in seed1000000 validation family_unseen; do python3 -c "import json;d=json.load(open('$O/eval_sample_$f.json'));m=d['mean_coverage_at'];print('$f', ' / '.join('%.2f'%m[k] for k in ('60','120','150')))"; done
