//! `magscan eval --policy frontier` and `--stall-fallback` (the frontier seeker, `sim_core::seeker`), and
//! the planner's `--planner-model-epm-scale` and `--planner-proposals`: their JSON says what they did; bad
//! settings are one-line errors.

mod common;
use common::{json, magscan};

/// The shipped PPO policy (the paper's observation): proposals must be a checkpoint to sample.
const PPO: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../policy/trained/ppo/policy.safetensors");

#[test]
fn the_frontier_seeker_and_a_stall_fallback_report_their_share_of_the_driving() {
    let alone = json(&magscan(&["eval", "--policy", "frontier", "--episodes", "1", "--seed", "3", "--json"]));
    assert_eq!(alone["policy"], "frontier");
    assert_eq!(alone["seeker"]["privileged"], false);
    assert_eq!(alone["seeker"]["seeker_share"], 1.0);
    assert!(alone["seeker"].get("stall").is_none(), "the seeker alone has no stall settings");
    // The lawnmower with the fallback: its name, the settings given, and a share between none and all.
    let args = ["eval", "--policy", "lawnmower", "--stall-fallback", "--stall-window", "2", "--episodes", "1", "--seed", "3", "--json"];
    let fallback = json(&magscan(&args));
    assert_eq!(fallback["policy"], "lawnmower+frontier");
    assert_eq!(fallback["seeker"]["stall"]["window_s"], 2.0);
    let share = fallback["seeker"]["seeker_share"].as_f64().unwrap();
    assert!(share > 0.0 && share < 1.0, "share {share}");
    // The same run twice gives the same figures.
    assert_eq!(json(&magscan(&args))["episodes"], fallback["episodes"]);
}

#[test]
fn bad_seeker_and_model_settings_are_one_line_errors() {
    for (args, needle) in [
        (vec!["--policy", "lawnmower", "--stall-fallback", "--stall-window", "0"], "--stall-window"),
        (vec!["--policy", "lawnmower", "--stall-fallback", "--stall-gain=-1"], "stall_gain_pct"),
        (vec!["--policy", "planner", "--stall-fallback"], "not the planner"),
        (vec!["--policy", "frontier", "--stall-fallback"], "the seeker itself"),
        (vec!["--policy", "planner", "--planner-model-epm-scale", "0"], "model_epm_scale"),
        (vec!["--policy", "planner", "--planner-proposals", PPO, "--planner-proposal-count", "0"], "proposals"),
        (vec!["--policy", "planner", "--planner-proposals", "lawnmower"], "applies to checkpoints"),
        // Regression (planner_flags_were_silently_ignored_by_other_policies): a planner setting with
        // another policy did nothing and said nothing.
        (vec!["--policy", "lawnmower", "--planner-horizon", "4"], "--planner-horizon applies to --policy planner"),
        (vec!["--policy", "frontier", "--planner-model-epm-scale", "1.1"], "--planner-model-epm-scale applies"),
        (vec!["--policy", PPO, "--planner-proposals", PPO], "--planner-proposals applies"),
    ] {
        let mut all = vec!["eval", "--episodes", "1"];
        all.extend(&args);
        let out = magscan(&all);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success() && err.contains(needle) && err.trim().lines().count() == 1, "{args:?}: {err}");
    }
    // A stall setting without the fallback would do nothing: clap refuses it (its usage error).
    let out = magscan(&["eval", "--episodes", "1", "--policy", "lawnmower", "--stall-window", "5"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("--stall-fallback"), "{err}");
}

#[test]
fn a_search_on_proposals_reports_them_instead_of_the_waypoint_rings() {
    let args = ["eval", "--policy", "planner", "--planner-proposals", PPO, "--planner-proposal-count", "2", "--episodes", "1", "--seed", "3", "--json"];
    let out = json(&magscan(&args));
    assert_eq!(out["policy"], "planner-search");
    let p = &out["planner"];
    assert_eq!((p["candidates_per_replan"].as_u64(), p["proposals"].as_str()), (Some(2), Some(PPO)));
    assert!(p.get("rings").is_none() && p.get("directions").is_none(), "{p}");
    assert_eq!(p["privileged"], true);
}
