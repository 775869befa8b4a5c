#!/bin/bash
# usage: bash docs/runs/expert_iteration_c/eval_tests.sh first|second POLICY OUTDIR (paths from the repository root):
# stop 38's first test sets (20 default episodes, 2 per validation stomach and family shape; eval_sample_*.json)
# or second test sets (60, 8 and 8; eval2_sample_*.json), sampled
cd "$(dirname "$0")/../../.."
case $1 in first) n=(20 2); pre=eval;; second) n=(60 8); pre=eval2;; *) echo "first or second, not '$1'" >&2; exit 2;; esac
M=target/release/magscan; P=$2; O=$3; mkdir -p $O
W="--world-config configs/world_tall_stomach.yaml"
$M eval --policy $P --action-mode sample:0 --episodes ${n[0]} --seed 1000000 $W --json > $O/${pre}_sample_seed1000000.json 2>/dev/null
for s in validation family_unseen; do
  $M eval --policy $P --action-mode sample:0 --episodes ${n[1]} --seed 1000000 $W --stomach-set configs/stomachs_$s.txt --json > $O/${pre}_sample_$s.json 2>/dev/null
done
for f in seed1000000 validation family_unseen; do python3 -c "import json;d=json.load(open('$O/${pre}_sample_$f.json'));m=d['mean_coverage_at'];print('$f', ' / '.join('%.2f'%m[k] for k in ('60','120','150')))"; done
