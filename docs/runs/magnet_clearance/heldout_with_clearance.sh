#!/bin/bash
# The three held-out meshes made outside the project, in the tall-stomach world with the EPM's centre kept at least
# CLEARANCE m above the stomach's highest point (the actuator's workspace floor raised to top + CLEARANCE): how
# much of the tall-world coverage needs the magnet closer to the stomach than that (stop 40). 30 mm is the
# clearance the built-in world itself keeps (the 70 mm gap over a capsule resting on the floor of the 45 mm
# built-in stomach: 30.4-30.5 mm, measure.sh), not a measured abdominal wall.
# With MAGNET=scaled the magnet is also made to reach that far (an experiment, not a world of the project): the gap
# held above the capsule becomes the distance from a capsule resting on the floor to the raised workspace floor,
# and the EPM moment 2 A·m² × (gap / 70 mm)⁴, so that the pull at that gap is the default magnet's at 70 mm
# (force ∝ moment / distance⁴ for two dipoles; the design's "nearly weightless" capsule).
# usage: [MAGNET=scaled] bash docs/runs/magnet_clearance/heldout_with_clearance.sh POLICY EPISODES [CLEARANCE_M]
#        POLICY: a checkpoint, lawnmower or planner; prints one JSON line per mesh
cd "$(dirname "$0")/../../.."
P=$1; N=$2; C=${3:-0.030}
M=target/release/magscan; T=$(mktemp -d)
mode=(); [[ $P == *.safetensors ]] && mode=(--action-mode sample:0)
for mesh in tests/data/bean_300ml.obj tests/data/bean_900ml.obj tests/data/cascade_600ml.obj; do
  $M stomach --stomach $mesh --stomach-scale 0.001 --export $T/mesh.obj --force > /dev/null
  floor=$(python3 -c "import sys; print(max(float(l.split()[3]) for l in open('$T/mesh.obj') if l.startswith('v ')) + $C)")
  sed "s/^  workspace_min: \[-0.2, -0.2, 0.03\]/  workspace_min: [-0.2, -0.2, $floor]/" configs/world_tall_stomach.yaml > $T/world.yaml
  grep -q "workspace_min: \[-0.2, -0.2, $floor\]" $T/world.yaml || { echo "could not set the floor in $T/world.yaml" >&2; exit 1; }
  extra='{}'
  if [ "${MAGNET:-}" = scaled ]; then
    # A capsule resting on the floor: its centre half a diameter (11 mm, configs/world.yaml) above the lowest point.
    gap=$(python3 -c "print($floor - (min(float(l.split()[3]) for l in open('$T/mesh.obj') if l.startswith('v ')) + 0.0055))")
    moment=$(python3 -c "print(2.0 * ($gap / 0.07) ** 4)")
    sed -i "s/^  gap_m: 0.07/  gap_m: $gap/" $T/world.yaml
    # The default physics block (configs/world.yaml) with that moment.
    sed -n '/^physics:/,/^actuator:/p' configs/world.yaml | sed '$d' | sed "s/^  epm_moment_am2: .*/  epm_moment_am2: [0.0, 0.0, -$moment]/" >> $T/world.yaml
    extra="{\"gap_m\": $gap, \"epm_moment_am2\": $moment}"
  fi
  $M eval --policy $P "${mode[@]}" --episodes $N --seed 1000000 --stomach $mesh --stomach-scale 0.001 --world-config $T/world.yaml --json 2>/dev/null \
    | python3 -c "
import json, sys, collections
d = json.load(sys.stdin); m = d['mean_coverage_at']
ends = collections.Counter(e.get('reason') for e in d['episodes'])
print(json.dumps({'stomach': '$mesh', 'epm_floor_m': $floor, 'clearance_m': $C, 'magnet': $extra, 'policy': '$P', 'episodes': $N, 'mean_coverage_at': m, 'ends': ends}))"
done
rm -rf $T
