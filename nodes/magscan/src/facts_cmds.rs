//! `magscan facts`: the project's public facts, read from their Rust homes, for scripts and the Python
//! tests (which run `magscan facts --json` once instead of copying the numbers). Each value is named
//! where it lives; moving a constant means changing one line here.

use clap::Args;
use serde_json::{json, Value};

/// Options of `magscan facts`.
#[derive(Args, Clone, Debug)]
pub struct FactsArgs {
    /// Print one JSON object (the default is one `key = value` line per fact).
    #[arg(long)]
    pub json: bool,
}

/// Every fact, as one JSON object.
pub fn facts() -> Value {
    let actuator = sim_core::world::default_actuator();
    let domains: serde_json::Map<String, Value> =
        magscan_ros::test_domains::ALL.iter().map(|(name, block)| (name.to_string(), json!(block.ids().collect::<Vec<_>>()))).collect();
    json!({
        "control_dt_s": sim_core::world::CONTROL_DT,
        "episode_steps": sim_core::env::EnvConfig::default().max_steps,
        "report_times_s": sim_core::rollout::REPORT_TIMES_S,
        "actuator": {
            "max_speed_mps": actuator.max_speed_mps,
            "max_accel_mps2": actuator.max_accel_mps2,
            "workspace_min_m": actuator.workspace_min,
            "workspace_max_m": actuator.workspace_max,
        },
        "stomach": {
            "builtin_size_m": sim_core::stomach::BUILTIN_SIZE_M,
            "builtin_vertices": sim_core::stomach::BUILTIN_VERTICES,
        },
        "test_domains": domains,
    })
}

/// `magscan facts [--json]`.
pub fn facts_cmd(args: FactsArgs) -> anyhow::Result<()> {
    let facts = facts();
    if args.json {
        println!("{facts}");
    } else {
        let mut lines = Vec::new();
        flatten("", &facts, &mut lines);
        println!("{}", lines.join("\n"));
    }
    Ok(())
}

/// `a.b = value` lines of a JSON object, nested keys joined by dots, arrays printed as JSON.
fn flatten(prefix: &str, value: &Value, out: &mut Vec<String>) {
    match value {
        Value::Object(map) => {
            for (k, v) in map {
                flatten(&if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") }, v, out);
            }
        }
        v => out.push(format!("{prefix} = {v}")),
    }
}
