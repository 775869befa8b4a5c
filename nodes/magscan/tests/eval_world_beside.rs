//! `magscan eval` of a checkpoint with a `world.yaml` beside it (the world `magscan train` wrote, the one it
//! trained in) evaluates in that world; `--world-config` overrides it.

use std::path::Path;
mod common;
use common::magscan;

fn coverage(out: &std::process::Output) -> serde_json::Value {
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON on stdout");
    v["mean_coverage_at"].clone()
}

#[test]
fn a_checkpoint_is_evaluated_in_the_world_beside_it_unless_told_otherwise() {
    // The shipped generalist trained in the tall-stomach world (its world.yaml).
    let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join("../policy/trained/ppo_relative_family");
    let dir = tempfile::tempdir().unwrap();
    let (with, without) = (dir.path().join("with"), dir.path().join("without"));
    for d in [&with, &without] {
        std::fs::create_dir(d).unwrap();
        std::fs::copy(shipped.join("policy.safetensors"), d.join("policy.safetensors")).unwrap();
    }
    std::fs::copy(shipped.join("world.yaml"), with.join("world.yaml")).unwrap();
    let run = |policy: &Path, extra: &[&str]| {
        let p = policy.join("policy.safetensors");
        let mut args = vec!["eval", "--policy", p.to_str().unwrap(), "--episodes", "1", "--seed", "3", "--json"];
        args.extend(extra);
        magscan(&args)
    };
    let beside = run(&with, &[]);
    assert!(String::from_utf8_lossy(&beside.stderr).contains("world.yaml"), "says which world it used");
    let explicit_world = with.join("world.yaml");
    let explicit = run(&without, &["--world-config", explicit_world.to_str().unwrap()]);
    assert_eq!(coverage(&beside), coverage(&explicit), "the world beside = the same world given explicitly");
    let default_world = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/world.yaml");
    let overridden = run(&with, &["--world-config", default_world.to_str().unwrap()]);
    assert_eq!(coverage(&overridden), coverage(&run(&without, &[])), "--world-config overrides the world beside");
    assert_ne!(coverage(&beside), coverage(&overridden), "the two worlds differ for this policy");
}
