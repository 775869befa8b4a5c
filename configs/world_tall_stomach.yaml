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
actuator:
  max_speed_mps: 0.1
  max_accel_mps2: 0.5
  height_mode: gap
  gap_m: 0.07
  fixed_z_m: 0.15
  max_vertical_speed_mps: 0.2
  workspace_min: [-0.2, -0.2, 0.03]
  workspace_max: [0.2, 0.2, 0.43]
  lift_gain_s: 4.0
  lift_deadband_mps: 0.03
