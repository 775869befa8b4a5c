# World config for tall (water-distended) stomachs, e.g. tests/data/bean_900ml.obj (108 x 197 x 80 mm):
#   magscan eval --policy lawnmower --stomach tests/data/bean_900ml.obj --stomach-scale 0.001 --world-config configs/world_tall_stomach.yaml
#
# Why: the default EPM holds the capsule nearly weightless (15.0 mN pull at the 70 mm gap against 15.5 mN net
# weight; 20.2 mN at 65 mm, `magscan field --epm 0,0,0.065 --at 0,0,0`). When the capsule lifts off the floor
# the gap shrinks, the pull grows and the capsule runs away towards the magnet, faster than the magnet's
# 0.05 m/s vertical limit can back off. In the 45 mm built-in stomach the ceiling stops it within a few mm;
# in an 80 mm one it reaches the 0.5 m/s capsule-speed bound: with the defaults every lawnmower episode on
# bean_900ml ended on `capsule_speed` at 18-24 s (3 of 3). Lift-off damping raises the gap target while the
# capsule rises (2 s x rise speed above 2 mm/s), so the magnet backs off before the runaway builds: 3 of 3
# episodes run the full 150 s (42-45 % coverage). It is not the default because on the built-in stomach it
# weakens the coupling during normal small lifts: lawnmower 59.8 / 80.4 / 84.6 % instead of
# 73.4 / 88.2 / 93.2 % at 60 / 120 / 150 s (20 episodes from seed 1000000); a deadband of 30 mm/s keeps the
# built-in figures (73.7 / 88.2 / 93.3 %) but no longer stops the runaway on bean_900ml.
actuator:
  max_speed_mps: 0.1
  max_accel_mps2: 0.5
  height_mode: gap
  gap_m: 0.07
  fixed_z_m: 0.15
  max_vertical_speed_mps: 0.05
  workspace_min: [-0.2, -0.2, 0.03]
  workspace_max: [0.2, 0.2, 0.43]
  lift_gain_s: 2.0
  lift_deadband_mps: 0.002
