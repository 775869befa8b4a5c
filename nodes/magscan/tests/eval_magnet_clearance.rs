//! `magscan eval` reports how low the magnet went against the stomach's highest point (the model has no
//! body, so nothing else keeps it out of the abdomen): each episode's `magnet_clearance_min_m` in the JSON is
//! the lowest magnet height of its trace minus the mesh's top, and the text says when it was below the top.

use std::path::Path;
mod common;
use common::{json, magscan};

/// `p` in the repository, as a string for the command line.
fn in_repo(p: &str) -> String {
    common::repo().join(p).to_str().unwrap().to_string()
}

/// The highest vertex z of the mesh `magscan stomach --export` writes for `stomach_args`, m.
fn stomach_top(stomach_args: &[&str], dir: &Path) -> f64 {
    let obj = dir.join("mesh.obj");
    let out = magscan(&[&["stomach"], stomach_args, &["--export", obj.to_str().unwrap()]].concat());
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = std::fs::read_to_string(&obj).unwrap();
    text.lines().filter_map(|l| l.strip_prefix("v ")).map(|v| v.split_whitespace().nth(2).unwrap().parse::<f64>().unwrap()).fold(f64::NEG_INFINITY, f64::max)
}

#[test]
fn the_magnets_lowest_height_over_the_stomachs_top_is_reported_and_below_it_is_said() {
    let dir = tempfile::tempdir().unwrap();
    let (tall_world, bean) = (in_repo("configs/world_tall_stomach.yaml"), in_repo("tests/data/bean_900ml.obj"));
    // The 80 mm tall 900 ml bean in the tall-stomach world: gap mode holds the magnet 70 mm above a capsule
    // resting on its floor, lower than the stomach's top.
    let stomach = ["--stomach", bean.as_str(), "--stomach-scale", "0.001"];
    let trace = dir.path().join("trace.csv");
    let run = [&["eval", "--policy", "lawnmower", "--episodes", "1", "--seed", "1000000", "--world-config", tall_world.as_str()][..], &stomach[..]].concat();
    let v = json(&magscan(&[&run[..], &["--json", "--trace", trace.to_str().unwrap()]].concat()));
    let clearance = v["episodes"][0]["magnet_clearance_min_m"].as_f64().unwrap();
    let text = std::fs::read_to_string(&trace).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let col = header.iter().position(|h| *h == "magnet_z").unwrap();
    let lowest = text.lines().skip(1).map(|l| l.split(',').nth(col).unwrap().parse::<f64>().unwrap()).fold(f64::INFINITY, f64::min);
    let top = stomach_top(&stomach, dir.path());
    assert!((clearance - (lowest - top)).abs() < 1e-6, "JSON {clearance} m, trace {lowest} m - top {top} m");
    assert!(clearance < 0.0, "the magnet stays above the tall bean's top: {clearance} m");
    let out = magscan(&run);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let said = String::from_utf8_lossy(&out.stdout);
    assert!(said.contains("magnet's centre below the stomach's highest point in 1 of 1 episodes") && said.contains("no body"), "{said}");

    // The built-in stomach, 45 mm tall: the 70 mm gap keeps the magnet about 30 mm above its top; nothing said.
    let out = magscan(&["eval", "--policy", "lawnmower", "--episodes", "1", "--seed", "1000000", "--json"]);
    let clearance = json(&out)["episodes"][0]["magnet_clearance_min_m"].as_f64().unwrap();
    assert!(clearance > 0.02, "built-in stomach: {clearance} m");
    let said = String::from_utf8_lossy(&magscan(&["eval", "--policy", "lawnmower", "--episodes", "1", "--seed", "1000000"]).stdout).to_string();
    assert!(!said.contains("below the stomach's highest point"), "{said}");

    // A stomach set: each row's lowest clearance over its episodes, and the text names the stomach.
    let set = dir.path().join("set.txt");
    std::fs::write(&set, format!("{bean} 0.001\nbuiltin\n")).unwrap();
    let set_run = ["eval", "--policy", "lawnmower", "--episodes", "1", "--seed", "1000000", "--world-config", tall_world.as_str(), "--stomach-set", set.to_str().unwrap()];
    let v = json(&magscan(&[&set_run[..], &["--json"]].concat()));
    let rows = v["stomachs"].as_array().unwrap();
    assert!(rows[0]["magnet_clearance_min_m"].as_f64().unwrap() < 0.0 && rows[1]["magnet_clearance_min_m"].as_f64().unwrap() > 0.02, "{v}");
    let said = String::from_utf8_lossy(&magscan(&set_run).stdout).to_string();
    let line = said.lines().find(|l| l.contains("below the stomach's highest point")).unwrap_or_else(|| panic!("{said}"));
    assert!(line.contains("bean_900ml.obj") && !line.contains("builtin"), "{line}");
}
