#!/bin/bash
# How close the EPM comes to the top of the stomach (stop 40): one sampled episode (seed 1000000) of a policy on each
# held-out stomach, in the policy's own world, from its trace; the stomach's top from the exported mesh.
# usage: bash docs/runs/magnet_clearance/measure.sh [POLICY]   (paths from the repository root)
cd "$(dirname "$0")/../../.."
P=${1:-nodes/policy/trained/ppo_relative_family/policy.safetensors}
M=target/release/magscan; T=$(mktemp -d)
grep -v '^#' configs/stomachs_heldout.txt | while read -r st scale; do
  [ -n "$st" ] || continue
  [[ $st == ../* ]] && st=${st#../}
  sc=(); [ -n "$scale" ] && sc=(--stomach-scale "$scale")
  $M eval --policy "$P" --action-mode sample:0 --episodes 1 --seed 1000000 --stomach "$st" "${sc[@]}" --trace "$T/trace.csv" --json > /dev/null 2>&1
  $M stomach --stomach "$st" "${sc[@]}" --export "$T/mesh.obj" --force > /dev/null
  python3 - "$st" "$T" <<'PY'
import csv, sys
st, t = sys.argv[1], sys.argv[2]
top = max(float(l.split()[3]) for l in open(f"{t}/mesh.obj") if l.startswith("v "))
rows = list(csv.DictReader(open(f"{t}/trace.csv")))
gap = [float(r["magnet_z"]) - top for r in rows]
n = len(gap)
print(f"{st:28s} top {top*1e3:5.1f} mm  EPM centre above the top: min {min(gap)*1e3:6.1f} mm, "
      f"below 0 in {sum(g < 0 for g in gap)/n:6.1%} of steps, below 30 mm in {sum(g < 0.030 for g in gap)/n:6.1%}; "
      f"coverage {float(rows[-1]['coverage']):.2f} %")
PY
done
rm -rf "$T"
