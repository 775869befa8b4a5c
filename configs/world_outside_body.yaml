# EXPERIMENT (stop 40), not a world any shipped policy trained in: the tall-stomach world with the magnet kept
# outside the body. The EPM's centre never comes below z = 0.075 m, 30 mm above the top of the tallest held-out
# mesh (cascade_600ml, +44.4 mm; 30 mm is the clearance the built-in world keeps over its own 45 mm stomach), and
# the magnet is made strong enough for the distance: gap 113 mm (a capsule resting on that mesh's floor to the
# floor of the workspace), moment 2 A·m² × (113 / 70)⁴ ≈ 13.6 A·m² (two dipoles: force ∝ moment / distance⁴).
# docs/RESULTS.md, "Tall stomachs" (stop 40).
# World config for tall (water-distended) stomachs, e.g. tests/data/bean_900ml.obj (108 x 197 x 80 mm):
#   magscan eval --policy lawnmower --stomach tests/data/bean_900ml.obj --stomach-scale 0.001 --world-config configs/world_tall_stomach.yaml
#
# Why: the default EPM holds the capsule nearly weightless (15.0 mN pull at the 70 mm gap against 15.5 mN net
# weight; 20.2 mN at 65 mm, `magscan field --epm 0,0,0.065 --at 0,0,0`). When the capsule lifts off the floor
# the gap shrinks, the pull grows and the capsule runs away towards the magnet, faster than the magnet's
# 0.05 m/s vertical limit can back off. In the 45 mm built-in stomach the ceiling stops it within a few mm;
# in an 80 mm one it reaches the 0.5 m/s capsule-speed bound: with the defaults every lawnmower episode on
# bean_900ml ended on `capsule_speed` at 18-24 s (3 of 3).
#
# The fix: lift-off damping (the gap target grows by lift_gain_s x the rise speed above lift_deadband_mps) with a
# vertical axis fast enough to act on it. Each alone fails: damping from 2 mm/s with the default 0.05 m/s axis
# stops the runaway but weakens the coupling during the small lifts of normal driving (built-in stomach, lawnmower
# 61.4 / 80.2 / 84.8 % instead of 73.96 / 88.33 / 93.33 % at 60 / 120 / 150 s); a 0.1-0.5 m/s axis alone still
# ends every bean_900ml episode at 24 s. Together, with a 30 mm/s deadband so that normal driving is left alone:
# lawnmower, 3 episodes from seed 1000000, bean_900ml / cascade_600ml / bean_300ml: 9 of 9 run the 150 s
# (60.0 / 59.6 / 89.6 % at 150 s; with the defaults 0 of 9: 10.4 / 16.1 / 83.8 %); nine family stomachs
# (family:100-108, 2 episodes from seed 3000000): 18 of 18 run the 150 s (defaults: 7 of 18 end on the bound);
# built-in stomach (20 episodes from seed 1000000): 73.92 / 88.85 / 91.63 %. Chosen from a grid of gain
# 1-16 s, deadband 2-80 mm/s, axis 0.05-0.5 m/s (docs/RESULTS.md, "Tall stomachs").
# It is not the default: it changes the built-in world (-1.7 points at 150 s for the lawnmower) that every
# shipped policy was trained in, so making it the default goes with retraining them.
physics:
  capsule_length_m: 0.026
  capsule_diameter_m: 0.011
  capsule_mass_kg: 0.0037
  capsule_moment_am2: -0.3          # along the capsule axis, pointing away from the camera
  epm_moment_am2: [0.0, 0.0, -13.6]  # 2 A·m² × (113 mm / 70 mm)⁴: the default magnet's pull at its own gap, at 113 mm (a 23 mm N52 cube, M ≈ 1.15e6 A/m)
  fluid_density_kg_m3: 993.3        # water at 37 °C
  fluid_viscosity_pa_s: 0.0006913   # water at 37 °C
  drag_coefficient: 1.0
  wall_friction: 0.3
  wall_restitution: 0.0
  substeps: 10                      # physics substeps per 0.1 s control step
  wall_contacts: in_reach           # in_reach (fast; sim_core/src/contact.rs) | in_reach_closest_points (exact normals, faster; not yet default) | rapier_default (before issue 11)
actuator:
  max_speed_mps: 0.1
  max_accel_mps2: 0.5
  height_mode: gap
  gap_m: 0.113
  fixed_z_m: 0.15
  max_vertical_speed_mps: 0.2
  workspace_min: [-0.2, -0.2, 0.075]
  workspace_max: [0.2, 0.2, 0.43]
  lift_gain_s: 4.0
  lift_deadband_mps: 0.03
