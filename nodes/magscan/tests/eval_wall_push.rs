//! Stop 41: a capsule wedged into the stomach's thin rim used to stay frozen there for the rest of its episode
//! (the shipped generalist's held-out episode on builtin:1 from seed 1000002: 27.9 %, frozen from 8.4 s on).
//! The world now pushes it out of the wall (`World::push_out_of_wall`), and `magscan eval` says so.

use std::path::Path;
mod common;
use common::magscan;

#[test]
fn the_generalists_frozen_episode_on_builtin_1_is_pushed_out_and_reported() {
    let policy = Path::new(env!("CARGO_MANIFEST_DIR")).join("../policy/trained/ppo_relative_family/policy.safetensors");
    let args = ["eval", "--policy", policy.to_str().unwrap(), "--episodes", "1", "--seed", "1000002", "--action-mode", "sample:0", "--stomach", "builtin:1"];
    let text = magscan(&args);
    assert!(text.status.success(), "{}", String::from_utf8_lossy(&text.stderr));
    let stdout = String::from_utf8_lossy(&text.stdout);
    assert!(stdout.contains("pushed out of the wall") && stdout.contains("in 1 of 1 episodes"), "{stdout}");
    let json = magscan(&[&args[..], &["--json"]].concat());
    let v: serde_json::Value = serde_json::from_slice(&json.stdout).expect("JSON on stdout");
    let e = &v["episodes"][0];
    assert!(e["wall_pushes"].as_u64().unwrap() >= 1, "{e}");
    // Frozen before the fix: 1,415 of its 1,500 steps with every substep undone, 27.9 % at 150 s.
    assert!(e["frozen_steps"].as_u64().unwrap() < 10, "{e}");
    assert!(e["final_coverage"].as_f64().unwrap() > 50.0, "{e}");
}
