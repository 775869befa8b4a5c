//! `--world-config`'s documented example, `configs/world.yaml`, is exactly the default world (the CLI's help
//! pointed to this file before it existed).

#[test]
fn regression_configs_world_yaml_exists_and_is_the_default_world() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/world.yaml");
    let text = std::fs::read_to_string(&path).expect("configs/world.yaml exists");
    let parsed: sim_core::world::WorldConfig = serde_norway::from_str(&text).expect("configs/world.yaml parses");
    assert_eq!(parsed, sim_core::world::WorldConfig::default());
}

/// Every world config the project ships (`configs/world*.yaml`) parses and builds a world, and the
/// outside-the-body experiment's magnet is what its comment says: the default magnet's pull at its own gap
/// (2 A·m² at 70 mm), at the longer gap (two dipoles: force ∝ moment / distance⁴), with the floor above the gap's
/// reach into the tallest held-out mesh.
#[test]
fn every_shipped_world_config_builds_a_world() {
    let configs = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs");
    let mut names = Vec::new();
    for entry in std::fs::read_dir(&configs).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        if !(name.starts_with("world") && name.ends_with(".yaml")) {
            continue;
        }
        let text = std::fs::read_to_string(&path).unwrap();
        let config: sim_core::world::WorldConfig = serde_norway::from_str(&text).unwrap_or_else(|e| panic!("{name}: {e}"));
        sim_core::world::World::new(&config).unwrap_or_else(|e| panic!("{name}: {e}"));
        if name == "world_outside_body.yaml" {
            let (gap, moment) = (config.actuator.gap_m, -config.physics.epm_moment_am2[2]);
            let default = sim_core::world::WorldConfig::default();
            let same_pull = -default.physics.epm_moment_am2[2] * (gap / default.actuator.gap_m).powi(4);
            assert!((moment / same_pull - 1.0).abs() < 0.01, "{name}: {moment} A·m² at {gap} m, the default's pull needs {same_pull}");
            // The floor is 30 mm above the top of the tallest held-out mesh, cascade_600ml, as the world places it.
            let tallest = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/cascade_600ml.obj").to_string_lossy().into_owned();
            let world = sim_core::world::World::new(&sim_core::world::WorldConfig { stomach: tallest, stomach_scale: 0.001, ..config.clone() }).unwrap();
            let top = world.mesh().vertices.iter().map(|v| v.z).fold(f64::MIN, f64::max);
            assert!((config.actuator.workspace_min[2] - (top + 0.030)).abs() < 1e-3, "{name}: floor {} for a top at {top}", config.actuator.workspace_min[2]);
        }
        names.push(name);
    }
    assert!(names.len() >= 3, "{names:?}");
}
