//! `magscan render`: pictures of the shipped bag and of an eval trace show both vertex colours and both
//! paths, the seen state is read (bag) or recomputed (trace) exactly, and bad inputs are one-line errors.

use std::path::{Path, PathBuf};
use std::process::Output;

mod common;
use common::magscan;

use magscan_bag::render::{self, CAPSULE_RGB, MAGNET_RGB, SEEN_RGB, UNSEEN_RGB};
use magscan_bag::{BagOptions, BagReader, BagWriter};

fn shipped_bag() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../bags/drl_ppo_seed4242")
}

/// Decoded RGB pixels and the size of a PNG.
fn png_pixels(path: &Path) -> (u32, u32, Vec<[u8; 3]>) {
    let mut decoder = png::Decoder::new(std::fs::File::open(path).unwrap());
    decoder.set_transformations(png::Transformations::EXPAND);
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    let channels = match info.color_type {
        png::ColorType::Rgb => 3,
        png::ColorType::Rgba => 4,
        other => panic!("unexpected PNG colour type {other:?}"),
    };
    assert_eq!(info.bit_depth, png::BitDepth::Eight);
    let pixels = buf[..info.buffer_size()].chunks(channels).map(|p| [p[0], p[1], p[2]]).collect();
    (info.width, info.height, pixels)
}

fn count(pixels: &[[u8; 3]], c: [u8; 3]) -> usize {
    pixels.iter().filter(|&&p| p == c).count()
}

/// The "N of M vertices seen" count of magscan render's summary line.
fn seen_in_summary(out: &Output) -> (usize, usize) {
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout);
    let after = text.split(": ").nth(1).unwrap_or_else(|| panic!("summary: {text}"));
    let words: Vec<&str> = after.split_whitespace().collect();
    assert_eq!((words[1], words[4]), ("of", "seen"), "{text}");
    (words[0].parse().unwrap(), words[2].parse().unwrap())
}

/// The bag's /coverage messages (stamp ns, seen, total), in order.
fn coverage_messages(bag: &Path) -> Vec<(i64, u32, u32)> {
    use magscan_msgs::RosMessage;
    let reader = BagReader::open(bag).unwrap();
    let messages = reader.messages(Some(&["/coverage"])).unwrap();
    messages
        .iter()
        .map(|m| {
            let c = magscan_msgs::Coverage::from_cdr(&m.data).unwrap();
            (c.header.stamp.to_nanos(), c.seen, c.total)
        })
        .collect()
}

#[test]
fn the_shipped_bag_renders_seen_and_unseen_vertices_and_both_paths_with_its_final_coverage() {
    let bag = shipped_bag();
    let scene = render::scene_from_bag(&bag).unwrap();
    // The seen state is the bag's: the last map is the episode's last step, and its seen count is
    // that step's /coverage (the bag's final coverage).
    let curve = magscan_bag::compare::coverage_curve(&bag).unwrap();
    assert!((scene.time_s - curve.duration()).abs() < 1e-9, "last map at {} s, episode to {} s", scene.time_s, curve.duration());
    // The first episode's last /coverage: seen counts only grow within an episode, so the episode's
    // messages are those before the first drop (the next episode's reset).
    let messages = coverage_messages(&bag);
    let first_episode = 1 + messages.windows(2).take_while(|w| w[1].1 >= w[0].1).count();
    let (_, seen, total) = messages[first_episode - 1];
    assert_eq!((scene.seen_count(), scene.vertices.len()), (seen as usize, total as usize));
    assert!((scene.coverage_pct() - curve.points.last().unwrap().1).abs() < 1e-9);
    assert!(scene.seen_count() > 0 && scene.seen_count() < scene.vertices.len());
    assert!(scene.capsule.len() > 1000 && scene.magnet.len() > 1000, "{} {}", scene.capsule.len(), scene.magnet.len());

    let dir = tempfile::tempdir().unwrap();
    let out_png = dir.path().join("bag.png");
    let out = magscan(&["render", bag.to_str().unwrap(), "--out", out_png.to_str().unwrap()]);
    assert_eq!(seen_in_summary(&out), (scene.seen_count(), scene.vertices.len()));
    let (w, h, pixels) = png_pixels(&out_png);
    assert_eq!((w, h), render::image_size(3));
    for (c, what) in [(SEEN_RGB, "seen"), (UNSEEN_RGB, "unseen"), (CAPSULE_RGB, "capsule"), (MAGNET_RGB, "magnet")] {
        assert!(count(&pixels, c) > 200, "{what}: {} pixels of {c:?}", count(&pixels, c));
    }
    // Nothing else left beside it (the temporary file was moved into place).
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);

    // Never overwritten.
    let before = std::fs::read(&out_png).unwrap();
    let again = magscan(&["render", bag.to_str().unwrap(), "--out", out_png.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&again.stderr);
    assert!(!again.status.success() && err.contains("already exists") && err.trim().lines().count() == 1, "{err}");
    assert_eq!(std::fs::read(&out_png).unwrap(), before);
}

/// Copy `from` into a new bag `to`, topics renamed by `rename` (None drops the topic).
fn copy_bag(from: &Path, to: &Path, rename: impl Fn(&str) -> Option<String>) {
    let reader = BagReader::open(from).unwrap();
    let topics = reader.topics().unwrap();
    let mut bag = BagWriter::create(to, BagOptions::default()).unwrap();
    for (name, info) in &topics {
        if let Some(new) = rename(name) {
            bag.add_topic(&new, &info.type_name, &info.definition, &[]).unwrap();
        }
    }
    for m in reader.messages(None).unwrap() {
        if let Some(new) = rename(&m.topic) {
            bag.write(&new, m.log_time, m.publish_time, &m.data).unwrap();
        }
    }
    bag.close().unwrap();
}

#[test]
fn a_bag_recorded_in_a_namespace_gives_the_same_scene() {
    let dir = tempfile::tempdir().unwrap();
    let ns_bag = dir.path().join("ns_bag");
    copy_bag(&shipped_bag(), &ns_bag, |t| Some(format!("/robot1{t}")));
    let a = render::scene_from_bag(&shipped_bag()).unwrap();
    let b = render::scene_from_bag(&ns_bag).unwrap();
    assert_eq!((a.vertices, a.seen, a.capsule, a.magnet, a.time_s), (b.vertices, b.seen, b.capsule, b.magnet, b.time_s));
}

#[test]
fn a_trace_renders_with_the_rollouts_coverage_recomputed_exactly() {
    use sim_core::env::{CapsuleEnv, EnvConfig};
    let seed = 11;
    let mut env = CapsuleEnv::new(EnvConfig { max_steps: 100, ..EnvConfig::default() }).unwrap();
    let mut policy = sim_core::baselines::lawnmower_for(&env);
    let mut csv = format!("{}\n", sim_core::rollout::TRACE_HEADER);
    let result = sim_core::rollout::run_episode(&mut env, &mut policy, seed, |row| csv += &format!("{}\n", row.csv()));
    assert_eq!(result.steps, 100);
    let rollout_seen = env.world().coverage().seen_count();
    let dir = tempfile::tempdir().unwrap();
    let trace = dir.path().join("trace.csv");
    std::fs::write(&trace, &csv).unwrap();
    let out_png = dir.path().join("trace.png");
    let out = magscan(&["render", "--trace", trace.to_str().unwrap(), "--seed", &seed.to_string(), "--views", "top,front", "--out", out_png.to_str().unwrap()]);
    assert_eq!(seen_in_summary(&out), (rollout_seen, env.world().coverage().total()));
    let (w, h, pixels) = png_pixels(&out_png);
    assert_eq!((w, h), render::image_size(2));
    for c in [SEEN_RGB, UNSEEN_RGB, CAPSULE_RGB, MAGNET_RGB] {
        assert!(count(&pixels, c) > 20, "{c:?}");
    }
    // Another camera than the traced run's: the replay cannot reproduce the trace's coverage column.
    let wrong = magscan(&["render", "--trace", trace.to_str().unwrap(), "--camera", "pillcam", "--out", dir.path().join("w.png").to_str().unwrap()]);
    let err = String::from_utf8_lossy(&wrong.stderr);
    assert!(!wrong.status.success() && err.contains("replay") && err.trim().lines().count() == 1, "{err}");
    assert!(!dir.path().join("w.png").exists());
}

#[test]
fn bad_inputs_are_one_line_errors() {
    let dir = tempfile::tempdir().unwrap();
    let out = |name: &str| dir.path().join(name).to_str().unwrap().to_string();
    let no_map = dir.path().join("no_map");
    copy_bag(&shipped_bag(), &no_map, |t| (t != "/coverage/map").then(|| t.to_string()));
    let bad_csv = dir.path().join("bad.csv");
    std::fs::write(&bad_csv, "t,x,y\n0.1,0,0\n").unwrap();
    let bag = shipped_bag().to_str().unwrap().to_string();
    let cases: Vec<(Vec<String>, &str)> = vec![
        (vec!["render".into(), out("missing_bag"), "--out".into(), out("a.png")], "missing_bag"),
        (vec!["render".into(), no_map.to_str().unwrap().into(), "--out".into(), out("b.png")], "/coverage/map"),
        (vec!["render".into(), "--trace".into(), bad_csv.to_str().unwrap().into(), "--out".into(), out("c.png")], "header"),
        (vec!["render".into(), "--trace".into(), out("missing.csv"), "--out".into(), out("d.png")], "missing.csv"),
        (vec!["render".into(), bag.clone(), "--views".into(), "top".into(), "--out".into(), out("e.png")], "--views"),
        (vec!["render".into(), bag.clone(), "--out".into(), out("f.jpg")], "PNG"),
        (vec!["render".into(), bag, "--camera".into(), "pillcam".into(), "--out".into(), out("g.png")], "--trace"),
    ];
    for (args, needle) in cases {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let o = magscan(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success() && err.contains(needle) && err.trim().lines().count() == 1, "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{err}");
    }
    // Only the inputs made above are left: no picture, no temporary file.
    let mut left: Vec<String> = std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    left.sort();
    assert_eq!(left, ["bad.csv", "no_map"]);
}

/// Regression: the first picture of the shipped bag had amber spikes reaching far out of the stomach:
/// the capsule's path drawn as one thick polyline, whose miter joins shoot out where the path turns
/// back on itself (a capsule bouncing off the wall). A path of sharp reversals inside a box of vertices
/// must stay inside the box's picture.
#[test]
fn regression_a_path_that_turns_back_on_itself_draws_no_spikes() {
    let h = 0.05;
    let mut vertices = Vec::new();
    for i in 0..=20 {
        for j in 0..=20 {
            let (u, v) = (-h + 2.0 * h * i as f64 / 20.0, -h + 2.0 * h * j as f64 / 20.0);
            vertices.extend([[u, v, -h], [u, v, h], [u, -h, v], [u, h, v], [-h, u, v], [h, u, v]]);
        }
    }
    // Back and forth along x, creeping in y and z: every turn a near-180° reversal.
    let capsule: Vec<[f64; 3]> = (0..40).map(|k| [if k % 2 == 0 { -0.03 } else { 0.03 }, 1e-4 * k as f64, 1e-4 * k as f64]).collect();
    let scene = render::Scene {
        name: "reversals".into(),
        seen: vec![true; vertices.len()],
        vertices,
        time_s: 1.0,
        magnet: vec![[0.0, 0.0, 0.0], [0.01, 0.01, 0.01]],
        capsule,
    };
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("reversals.png");
    let views = render::parse_views("top,front").unwrap();
    render::write_png(&out, &scene, &views).unwrap();
    let (w, h_px, pixels) = png_pixels(&out);
    let panel_w = w as usize / views.len();
    let px = &pixels;
    for panel in 0..views.len() {
        let in_panel = |c: [u8; 3]| {
            (0..h_px as usize).flat_map(move |y| (panel * panel_w..(panel + 1) * panel_w).map(move |x| (x, y))).filter(move |&(x, y)| px[y * w as usize + x] == c)
        };
        let (mut x0, mut x1, mut y0, mut y1) = (usize::MAX, 0, usize::MAX, 0);
        for (x, y) in in_panel(SEEN_RGB) {
            (x0, x1, y0, y1) = (x0.min(x), x1.max(x), y0.min(y), y1.max(y));
        }
        let outside: Vec<(usize, usize)> = in_panel(CAPSULE_RGB).filter(|&(x, y)| x + 3 < x0 || x > x1 + 3 || y + 3 < y0 || y > y1 + 3).collect();
        assert!(in_panel(CAPSULE_RGB).count() > 100, "panel {panel}: the path is drawn");
        assert!(outside.is_empty(), "panel {panel}: {} amber pixels outside the stomach's box, e.g. {:?}", outside.len(), &outside[..outside.len().min(5)]);
    }
}
