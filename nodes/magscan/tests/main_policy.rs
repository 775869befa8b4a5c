//! The main command's policy, named once in `nodes/policy/trained/MAIN_POLICY`: a shipped policy with its
//! training records beside it, and the shipped DRL bag is its run (`bags/record.sh` records the bag with it,
//! lock-step, sampled, in the policy's own world, as `closed_loop.sh` runs it).

use std::path::PathBuf;
mod common;
use common::{json, magscan, repo};

fn main_policy_dir() -> PathBuf {
    let file = repo().join("nodes/policy/trained/MAIN_POLICY");
    let name = std::fs::read_to_string(&file).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
    repo().join("nodes/policy/trained").join(name.trim())
}

#[test]
fn the_main_policy_names_a_shipped_policy_with_its_training_records() {
    let dir = main_policy_dir();
    for record in ["policy.safetensors", "config.yaml", "command.txt", "training.txt", "progress.csv", "curves"] {
        assert!(dir.join(record).exists(), "{} has no {record}", dir.display());
    }
}

#[test]
fn the_shipped_drl_bag_is_the_main_policys_run_on_its_seeds() {
    // bags/record.sh: closed_loop.sh on the main policy, seeds 4242, 4243, ..., sample:0, lock-step.
    let bag = magscan_bag::compare::bag_coverage(&repo().join("bags/drl_ppo_seed4242")).unwrap();
    let policy = main_policy_dir().join("policy.safetensors");
    let episodes = 2;
    let out = magscan(&["eval", "--policy", policy.to_str().unwrap(), "--episodes", &episodes.to_string(), "--seed", "4242", "--action-mode", "sample:0", "--json"]);
    let eval = json(&out);
    assert!(bag.episodes.len() >= episodes, "{} episodes in the bag", bag.episodes.len());
    for (i, recorded) in bag.episodes.iter().take(episodes).enumerate() {
        for t in [60.0, 120.0, 150.0] {
            let evaluated = eval["episodes"][i]["coverage_at"][format!("{t}")].as_f64().unwrap();
            let in_bag = recorded.at(t).unwrap();
            assert!((in_bag - evaluated).abs() < 1e-9, "episode {i} at {t} s: bag {in_bag} %, magscan eval {evaluated} %");
        }
    }
}
