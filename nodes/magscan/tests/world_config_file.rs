//! `--world-config`'s documented example, `configs/world.yaml`, is exactly the default world (the CLI's help
//! pointed to this file before it existed).

#[test]
fn regression_configs_world_yaml_exists_and_is_the_default_world() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/world.yaml");
    let text = std::fs::read_to_string(&path).expect("configs/world.yaml exists");
    let parsed: sim_core::world::WorldConfig = serde_norway::from_str(&text).expect("configs/world.yaml parses");
    assert_eq!(parsed, sim_core::world::WorldConfig::default());
}
