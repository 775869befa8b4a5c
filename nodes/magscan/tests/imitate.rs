//! `magscan imitate`'s refusals: one line each, before anything is written, and an existing run untouched.

use std::process::{Command, Output};

fn magscan(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_magscan")).args(args).current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/../..")).output().expect("magscan runs")
}

fn one_line_error(out: &Output, needle: &str) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{err}");
    assert!(err.contains(needle) && err.trim().lines().count() == 1, "{err}");
}

#[test]
fn bad_imitation_options_are_one_line_errors_that_write_nothing() {
    let dir = std::env::temp_dir().join(format!("magscan_imitate_cli_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let out = dir.to_string_lossy().to_string();
    one_line_error(&magscan(&["imitate", "--config", "configs/ppo.yaml", "--rounds", "0", "--out", &out]), "--rounds");
    one_line_error(&magscan(&["imitate", "--config", "configs/sac.yaml", "--out", &out]), "PPO config");
    one_line_error(&magscan(&["imitate", "--config", "configs/ppo.yaml", "--observation", "sideways", "--out", &out]), "sideways");
    one_line_error(&magscan(&["imitate", "--config", "configs/ppo.yaml", "--teacher", "search", "--out", &out]), "--from POLICY");
    one_line_error(&magscan(&["imitate", "--config", "configs/ppo.yaml", "--from", "configs/ppo.yaml", "--out", &out]), "--teacher search");
    one_line_error(&magscan(&["imitate", "--config", "configs/ppo.yaml", "--teacher", "oracle", "--out", &out]), "oracle");
    one_line_error(&magscan(&["imitate", "--config", "configs/ppo.yaml", "--teacher", "search", "--from", "nodes/policy/trained/sac/policy.safetensors", "--out", &out]), "capsule PPO policy");
    assert!(!dir.exists(), "a refused run created {}", dir.display());
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("progress.csv"), "a run\n").unwrap();
    one_line_error(&magscan(&["imitate", "--config", "configs/ppo.yaml", "--out", &out]), "already holds a run");
    assert_eq!(std::fs::read_to_string(dir.join("progress.csv")).unwrap(), "a run\n");
    assert!(!dir.join("config.yaml").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}
