# The world this run trained in (`magscan eval --world-config` this file evaluates in it).
stomach: builtin
stomach_scale: 1.0
camera: vrcaps
physics:
  capsule_length_m: 0.026
  capsule_diameter_m: 0.011
  capsule_mass_kg: 0.0037
  capsule_moment_am2: -0.3
  epm_moment_am2:
  - 0.0
  - 0.0
  - -13.6
  fluid_density_kg_m3: 993.3
  fluid_viscosity_pa_s: 0.0006913
  drag_coefficient: 1.0
  wall_friction: 0.3
  wall_restitution: 0.0
  substeps: 10
  wall_contacts: in_reach
actuator:
  max_speed_mps: 0.1
  max_accel_mps2: 0.5
  height_mode: gap
  gap_m: 0.113
  fixed_z_m: 0.15
  max_vertical_speed_mps: 0.2
  workspace_min:
  - -0.2
  - -0.2
  - 0.075
  workspace_max:
  - 0.2
  - 0.2
  - 0.43
  lift_gain_s: 4.0
  lift_deadband_mps: 0.03
start_jitter_m: 0.01
