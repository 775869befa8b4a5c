# The default world, written out (`magscan ... --world-config configs/world.yaml` gives exactly the defaults;
# a test checks this file against sim_core::world::WorldConfig::default()). Copy it and change what you need;
# every key is a field of sim_core::world::WorldConfig, SI units; the sources of the values are in the code.
stomach: builtin            # builtin | builtin:SEED | a mesh file (.obj, .stl, .ply)
stomach_scale: 1.0          # 0.001 for a mesh in millimetres
camera: vrcaps              # vrcaps (77°, 25 mm) | pillcam (140°, 30 mm)
start_jitter_m: 0.01        # radius of the seeded start-position draw
physics:
  capsule_length_m: 0.026
  capsule_diameter_m: 0.011
  capsule_mass_kg: 0.0037
  capsule_moment_am2: -0.3          # along the capsule axis, pointing away from the camera
  epm_moment_am2: [0.0, 0.0, -2.0]  # a 12 mm N52 cube, pointing down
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
  height_mode: gap                  # gap (hold gap_m above the capsule) | fixed (fixed_z_m)
  gap_m: 0.07
  fixed_z_m: 0.15
  max_vertical_speed_mps: 0.05
  workspace_min: [-0.2, -0.2, 0.03]
  workspace_max: [0.2, 0.2, 0.43]
  lift_gain_s: 0.0                  # lift-off damping, off (see configs/world_tall_stomach.yaml)
  lift_deadband_mps: 0.0
