//! `magscan facts --json` (what the Python tests read instead of copying Rust constants) equals the
//! constants in their Rust homes, and the readable form prints the same facts.

use serde_json::Value;
use std::process::Command;

fn magscan_facts(args: &[&str]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_magscan")).arg("facts").args(args).output().expect("magscan runs");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8(out.stdout).unwrap()
}

#[test]
fn facts_json_equals_the_rust_constants() {
    let f: Value = serde_json::from_str(&magscan_facts(&["--json"])).expect("one JSON object");
    let actuator = sim_core::world::default_actuator();
    assert_eq!(f["control_dt_s"].as_f64(), Some(sim_core::world::CONTROL_DT));
    assert_eq!(f["episode_steps"].as_u64(), Some(sim_core::env::EnvConfig::default().max_steps));
    let times: Vec<u64> = sim_core::rollout::REPORT_TIMES_S.iter().map(|t| *t as u64).collect();
    assert_eq!(serde_json::from_value::<Vec<u64>>(f["report_times_s"].clone()).unwrap(), times);
    assert_eq!(f["actuator"]["max_speed_mps"].as_f64(), Some(actuator.max_speed_mps));
    assert_eq!(f["actuator"]["max_accel_mps2"].as_f64(), Some(actuator.max_accel_mps2));
    assert_eq!(serde_json::from_value::<[f64; 3]>(f["actuator"]["workspace_min_m"].clone()).unwrap(), actuator.workspace_min);
    assert_eq!(serde_json::from_value::<[f64; 3]>(f["actuator"]["workspace_max_m"].clone()).unwrap(), actuator.workspace_max);
    assert_eq!(serde_json::from_value::<[f64; 3]>(f["stomach"]["builtin_size_m"].clone()).unwrap(), sim_core::stomach::BUILTIN_SIZE_M);
    assert_eq!(f["stomach"]["builtin_vertices"].as_u64(), Some(sim_core::stomach::BUILTIN_VERTICES as u64));
    let domains = f["test_domains"].as_object().expect("a test_domains map");
    assert_eq!(domains.len(), magscan_ros::test_domains::ALL.len());
    for (name, block) in magscan_ros::test_domains::ALL {
        let ids: Vec<u16> = serde_json::from_value(domains[*name].clone()).unwrap();
        assert_eq!(ids, block.ids().collect::<Vec<_>>(), "{name}");
    }
    assert_eq!(domains["PY_BAGS_MANUAL"], serde_json::json!([magscan_ros::test_domains::PY_BAGS_MANUAL]));
}

#[test]
fn facts_without_json_prints_one_readable_line_per_fact() {
    let text = magscan_facts(&[]);
    assert!(text.lines().any(|l| l == format!("control_dt_s = {}", sim_core::world::CONTROL_DT)), "{text}");
    assert!(text.lines().any(|l| l == format!("actuator.max_speed_mps = {}", sim_core::world::default_actuator().max_speed_mps)), "{text}");
    assert!(text.lines().any(|l| l.starts_with("test_domains.E2E_START_ORDERS = [")), "{text}");
}
