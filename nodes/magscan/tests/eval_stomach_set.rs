//! `magscan eval --stomach-set`: one row per stomach plus the mean, each row equal to evaluating that
//! stomach alone; bad set files are one-line errors.

mod common;
use common::{json, magscan};

#[test]
fn a_stomach_set_gives_one_row_per_stomach_equal_to_single_evaluations_and_their_mean() {
    let dir = tempfile::tempdir().unwrap();
    let set = dir.path().join("set.txt");
    std::fs::write(&set, "# two shapes\nbuiltin\nbuiltin:1\n").unwrap();
    let common = ["eval", "--policy", "lawnmower", "--episodes", "1", "--seed", "7", "--json"];
    let mut args = common.to_vec();
    args.extend(["--stomach-set", set.to_str().unwrap()]);
    let all = json(&magscan(&args));
    let rows = all["stomachs"].as_array().unwrap();
    assert_eq!(rows.len(), 2);
    for (row, spec) in rows.iter().zip(["builtin", "builtin:1"]) {
        assert_eq!(row["stomach"], spec);
        let mut single_args = common.to_vec();
        single_args.extend(["--stomach", spec]);
        let single = json(&magscan(&single_args));
        assert_eq!(row["mean_coverage_at"], single["mean_coverage_at"], "{spec}");
    }
    for t in ["60", "120", "150"] {
        let mean = (rows[0]["mean_coverage_at"][t].as_f64().unwrap() + rows[1]["mean_coverage_at"][t].as_f64().unwrap()) / 2.0;
        assert!((all["mean_coverage_at"][t].as_f64().unwrap() - mean).abs() < 1e-9, "{t}");
    }
    // The table names each stomach and the mean.
    let mut table_args = common[..common.len() - 1].to_vec();
    table_args.extend(["--stomach-set", set.to_str().unwrap()]);
    let table = magscan(&table_args);
    let text = String::from_utf8_lossy(&table.stdout);
    assert!(text.contains("builtin:1") && text.contains("mean of 2"), "{text}");
}

#[test]
fn bad_stomach_sets_are_one_line_errors() {
    let dir = tempfile::tempdir().unwrap();
    for (content, needle) in [("builtin:x\n", "line 1"), ("missing.obj\n", "missing.obj"), ("", "no stomach")] {
        let set = dir.path().join("set.txt");
        std::fs::write(&set, content).unwrap();
        let out = magscan(&["eval", "--policy", "lawnmower", "--episodes", "1", "--stomach-set", set.to_str().unwrap()]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success() && err.contains(needle) && err.trim().lines().count() == 1, "{content:?}: {err}");
    }
}

#[test]
fn the_table_says_which_episodes_ended_early_and_when_as_the_json_does() {
    let dir = tempfile::tempdir().unwrap();
    let set = dir.path().join("set.txt");
    std::fs::write(&set, "builtin\n").unwrap();
    // Full speed along +x takes the magnet off the stomach: the episode ends on magnet_bounds.
    let common = ["eval", "--policy", "constant:1,0", "--episodes", "2", "--seed", "3", "--stomach-set", set.to_str().unwrap()];
    let mut json_args = common.to_vec();
    json_args.push("--json");
    let all = json(&magscan(&json_args));
    let episodes = all["stomachs"][0]["episodes"].as_array().unwrap();
    let times: Vec<f64> = episodes.iter().map(|e| {
        assert_eq!(e["reason"], "magnet_bounds");
        e["steps"].as_f64().unwrap() * 0.1
    }).collect();
    let (lo, hi) = (times.iter().cloned().fold(f64::INFINITY, f64::min), times.iter().cloned().fold(0.0, f64::max));
    let expected = if lo == hi { format!("magnet_bounds ×2 at {lo:.1} s") } else { format!("magnet_bounds ×2 at {lo:.1}-{hi:.1} s") };
    let table = magscan(&common);
    let text = String::from_utf8_lossy(&table.stdout);
    assert!(text.contains("ended early") && text.contains(&expected), "{expected}\n{text}");
}
