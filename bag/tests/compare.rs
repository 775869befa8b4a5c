//! `magscan compare` logic on synthetic bags whose coverage curves are known in closed form;
//! every expected value below is worked out by hand from the curve.

use std::path::Path;

use magscan_msgs::builtin_interfaces::Time;
use magscan_msgs::std_msgs::Header;
use magscan_msgs::{Coverage, Episode, RosMessage};
use magscan_bag::compare::*;
use magscan_bag::qos::design_qos;
use magscan_bag::{BagOptions, BagWriter};

const STEP_NS: i64 = 100_000_000; // control step 0.1 s
const START_NS: i64 = 1_000_000_000_000; // episode starts at sim time 1000 s

/// A bag with coverage ratio `ratio(k)` at control step k = 0..=steps (k = 0 is the episode's first
/// state, stamped at its start, as sim_node publishes it), an Episode at the start and, if `end_step` is
/// given, one marking the end there.
fn write_bag(dir: &Path, steps: i64, ratio: impl Fn(i64) -> f64, with_episode: bool, end_step: Option<i64>) {
    let mut bag = BagWriter::create(dir, BagOptions::default()).unwrap();
    bag.add_topic(COVERAGE_TOPIC, Coverage::TYPE_NAME, Coverage::DEFINITION, &[design_qos(COVERAGE_TOPIC)]).unwrap();
    bag.add_topic(EPISODE_TOPIC, Episode::TYPE_NAME, Episode::DEFINITION, &[design_qos(EPISODE_TOPIC)]).unwrap();
    let episode = |end: Time| Episode {
        header: Header::new(Time::from_nanos(START_NS), ""),
        index: 0,
        seed: 1,
        start: Time::from_nanos(START_NS),
        end,
        reason: String::new(),
    };
    if with_episode {
        bag.write(EPISODE_TOPIC, START_NS as u64, START_NS as u64, &episode(Time::default()).to_cdr()).unwrap();
    }
    for k in 0..=steps {
        let stamp = START_NS + k * STEP_NS;
        let c = Coverage { header: Header::new(Time::from_nanos(stamp), "world"), ratio: ratio(k), seen: 0, total: 0, step_gain: 0.0 };
        bag.write(COVERAGE_TOPIC, stamp as u64, stamp as u64, &c.to_cdr()).unwrap();
        if end_step == Some(k) {
            bag.write(EPISODE_TOPIC, stamp as u64, stamp as u64, &episode(Time::from_nanos(stamp)).to_cdr()).unwrap();
        }
    }
    bag.close().unwrap();
}

fn close(a: Option<f64>, b: f64) {
    let a = a.expect("a value");
    assert!((a - b).abs() < 1e-9, "{a} != {b}");
}

#[test]
fn linear_curve_is_exact_on_and_between_steps() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("linear");
    // ratio = k / 2000, i.e. coverage = t / 2 % at t = 0.1 k s.
    write_bag(&dir, 1500, |k| k as f64 / 2000.0, true, None);
    let curve = coverage_curve(&dir).unwrap();
    assert_eq!(curve.name, "linear");
    assert_eq!(curve.points.len(), 1501);
    close(curve.at(60.0), 30.0);
    close(curve.at(120.0), 60.0);
    close(curve.at(150.0), 75.0);
    close(curve.at(60.02), 30.01); // the paper's time: between steps 600 and 601
    close(curve.at(0.1), 0.05);
    close(curve.at(0.05), 0.025); // between the start (step 0) and step 1
    assert_eq!(curve.at(-0.05), None); // before the start: not recorded
    assert_eq!(curve.at(150.1), None); // the recording stops, the episode did not end
}

#[test]
fn quadratic_curve_interpolates_linearly_between_steps() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("quadratic");
    // ratio = (k / 1500)^2.
    write_bag(&dir, 1500, |k| (k as f64 / 1500.0).powi(2), true, None);
    let curve = coverage_curve(&dir).unwrap();
    close(curve.at(60.0), 100.0 * 0.16); // k = 600: (600/1500)^2 = 0.16
    // t = 60.05 s is halfway between k = 600 and 601: the mean of 600² and 601² over 1500².
    close(curve.at(60.05), 100.0 * (600.0f64 * 600.0 + 601.0 * 601.0) / 2.0 / (1500.0 * 1500.0));
    // t = 120.34 s: 40 % of the way from k = 1203 to 1204.
    let (a, b) = (1203.0f64.powi(2), 1204.0f64.powi(2));
    close(curve.at(120.34), 100.0 * (a + 0.4 * (b - a)) / 1500.0f64.powi(2));
    close(curve.at(150.0), 100.0);
}

#[test]
fn an_ended_episode_holds_its_final_coverage() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("ended");
    // ratio = k / 2000 until the capsule left its bounds after step 1000 (t = 100 s).
    write_bag(&dir, 1200, |k| k as f64 / 2000.0, true, Some(1000));
    let curve = coverage_curve(&dir).unwrap();
    assert!(curve.ended);
    assert_eq!(curve.points.len(), 1001);
    close(curve.at(60.0), 30.0);
    close(curve.at(120.0), 50.0);
    close(curve.at(150.0), 50.0);
}

/// Without /episode the start was taken one step before the first /coverage, but sim_node publishes
/// the episode's first state (step 0) at the start itself, so every time read 0.1 s late.
#[test]
fn regression_without_episode_the_start_is_the_first_coverage_stamp_not_a_step_before() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("no_episode");
    // ratio = k / 2000 for 1500 steps, then a reset (ratio drops) and a second episode.
    write_bag(&dir, 1600, |k| if k <= 1500 { k as f64 / 2000.0 } else { (k - 1500) as f64 / 1e4 }, false, None);
    let curve = coverage_curve(&dir).unwrap();
    assert_eq!(curve.points.len(), 1501);
    assert!(curve.ended); // the reset ended the first episode
    close(curve.at(60.0), 30.0);
    close(curve.at(150.0), 75.0);
    close(curve.at(160.0), 75.0);
}

/// The same bag with and without /episode gives the same curve.
#[test]
fn a_bag_without_episode_reads_like_the_same_bag_with_it() {
    let tmp = tempfile::tempdir().unwrap();
    let (with, without) = (tmp.path().join("with"), tmp.path().join("without"));
    write_bag(&with, 1500, |k| (k as f64 / 1500.0).sqrt(), true, None);
    write_bag(&without, 1500, |k| (k as f64 / 1500.0).sqrt(), false, None);
    let (a, b) = (coverage_curve(&with).unwrap(), coverage_curve(&without).unwrap());
    assert_eq!(a.points, b.points);
}

/// The sim republishes a state while it waits (same stamp): compare keeps the first copy only.
#[test]
fn duplicated_coverage_stamps_count_once() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("dup");
    let mut bag = BagWriter::create(&dir, BagOptions::default()).unwrap();
    bag.add_topic(COVERAGE_TOPIC, Coverage::TYPE_NAME, Coverage::DEFINITION, &[design_qos(COVERAGE_TOPIC)]).unwrap();
    let mut log_ns = START_NS as u64;
    for k in 0..=100i64 {
        let stamp = START_NS + k * STEP_NS;
        let copies = if k % 10 == 0 { 3 } else { 1 };
        for _ in 0..copies {
            let c = Coverage { header: Header::new(Time::from_nanos(stamp), "world"), ratio: k as f64 / 200.0, seen: 0, total: 0, step_gain: 0.0 };
            bag.write(COVERAGE_TOPIC, log_ns, log_ns, &c.to_cdr()).unwrap();
            log_ns += 1000;
        }
    }
    bag.close().unwrap();
    let curve = coverage_curve(&dir).unwrap();
    assert_eq!(curve.points.len(), 101);
    assert!(curve.points.windows(2).all(|w| w[1].0 > w[0].0), "times strictly increase");
    close(curve.at(5.0), 25.0);
}

fn one(name: &str, points: Vec<(f64, f64)>) -> BagCoverage {
    BagCoverage { name: name.into(), episodes: vec![CoverageCurve { name: name.into(), points, ended: false }] }
}

#[test]
fn reports_have_the_cli_contract_shape() {
    let bags = vec![
        one("drl", vec![(0.1, 1.0), (60.0, 72.87), (120.0, 94.66), (150.0, 98.04)]),
        one("manual", vec![(0.1, 1.0), (60.0, 58.84), (130.0, 80.0)]),
    ];
    let times = parse_times("60,120,150").unwrap();
    let json = report_json(&times, &bags);
    assert_eq!(json["times"], serde_json::json!([60.0, 120.0, 150.0]));
    assert_eq!(json["bags"][0]["name"], "drl");
    assert_eq!(json["bags"][0]["episodes"], 1);
    assert_eq!(json["bags"][0]["coverage_at"]["120"], 94.66);
    assert_eq!(json["bags"][0]["std_at"]["120"], serde_json::Value::Null, "one episode has no spread");
    assert_eq!(json["bags"][1]["coverage_at"]["150"], serde_json::Value::Null);
    let table = report_table(&times, &bags);
    let rows: Vec<Vec<&str>> = table.lines().map(|l| l.split("  ").map(str::trim).filter(|c| !c.is_empty()).collect()).collect();
    assert_eq!(rows[0], ["bag", "episodes", "60 s", "120 s", "150 s"]);
    assert_eq!(rows[1], ["drl", "1", "72.87 %", "94.66 %", "98.04 %"]);
    // manual at 120 s: 58.84 + (80 − 58.84) · 60/70 = 76.977…
    assert_eq!(rows[2], ["manual", "1", "58.84 %", "76.98 %", "-"]);
    assert!(parse_times("60,abc").unwrap_err().to_string().contains("\"abc\""));
    assert!(parse_times("-1").is_err());
}

/// Three episodes in one bag, as sim_node records them with `episodes:=3`: each episode's coverage
/// follows its own start (the next starts two steps after the previous ends), and the report is their
/// mean and sample standard deviation. Episode e has ratio (e + 1) · k / 3000 at step k, so at 60 s
/// (k = 600) coverage is 20, 40, 60 %: mean 40, sd 20.
#[test]
fn a_bag_of_several_episodes_reports_their_mean_and_spread() {
    let tmp = tempfile::tempdir().unwrap();
    for with_episode in [true, false] {
        let dir = tmp.path().join(format!("three_{with_episode}"));
        let mut bag = BagWriter::create(&dir, BagOptions::default()).unwrap();
        bag.add_topic(COVERAGE_TOPIC, Coverage::TYPE_NAME, Coverage::DEFINITION, &[design_qos(COVERAGE_TOPIC)]).unwrap();
        bag.add_topic(EPISODE_TOPIC, Episode::TYPE_NAME, Episode::DEFINITION, &[design_qos(EPISODE_TOPIC)]).unwrap();
        let steps = 1500i64;
        let mut start = START_NS;
        for e in 0..3u32 {
            let episode = |end: i64| Episode {
                header: Header::new(Time::from_nanos(start), ""),
                index: e,
                seed: 10 + e as u64,
                start: Time::from_nanos(start),
                end: if end > 0 { Time::from_nanos(end) } else { Time::default() },
                reason: if end > 0 { "time_limit".into() } else { String::new() },
            };
            if with_episode {
                bag.write(EPISODE_TOPIC, start as u64, start as u64, &episode(0).to_cdr()).unwrap();
            }
            for k in 0..=steps {
                let stamp = start + k * STEP_NS;
                let ratio = (e + 1) as f64 * k as f64 / 3000.0;
                let c = Coverage { header: Header::new(Time::from_nanos(stamp), "world"), ratio, seen: 0, total: 0, step_gain: 0.0 };
                bag.write(COVERAGE_TOPIC, stamp as u64, stamp as u64, &c.to_cdr()).unwrap();
            }
            let end = start + steps * STEP_NS;
            if with_episode {
                bag.write(EPISODE_TOPIC, end as u64, end as u64, &episode(end).to_cdr()).unwrap();
            }
            start = end + 2 * STEP_NS;
        }
        bag.close().unwrap();
        let b = bag_coverage(&dir).unwrap();
        assert_eq!(b.episodes.len(), 3, "with /episode: {with_episode}");
        close(b.mean_at(60.0), 40.0);
        close(b.std_at(60.0), 20.0);
        // 150 s: 50, 100, 150 % (synthetic ratios above 1 are fine here): mean 100, sd 50.
        close(b.mean_at(150.0), 100.0);
        close(b.std_at(150.0), 50.0);
        close(b.episodes[2].at(0.0), 0.0);
        let json = report_json(&[60.0], &[b.clone()]);
        assert_eq!(json["bags"][0]["episodes"], 3);
        assert!((json["bags"][0]["std_at"]["60"].as_f64().unwrap() - 20.0).abs() < 1e-9);
        assert_eq!(json["bags"][0]["episode_coverage_at"].as_array().unwrap().len(), 3);
        let table = report_table(&[60.0], &[b]);
        assert!(table.lines().nth(1).unwrap().contains("40.00 ± 20.00 %"), "{table}");
        // The first episode alone is what `coverage_curve` gives.
        close(coverage_curve(&dir).unwrap().at(60.0), 20.0);
    }
}

#[test]
fn the_plot_is_a_png() {
    let tmp = tempfile::tempdir().unwrap();
    let png = tmp.path().join("cov.png");
    let bags = vec![one("a", vec![(0.1, 0.0), (150.0, 90.0)])];
    plot_png(&png, &[60.0, 120.0, 150.0], &bags).unwrap();
    assert_eq!(&std::fs::read(&png).unwrap()[..8], b"\x89PNG\r\n\x1a\n");
}

#[test]
fn bags_without_coverage_are_a_clear_error() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("empty");
    BagWriter::create(&dir, BagOptions::default()).unwrap().close().unwrap();
    let err = coverage_curve(&dir).unwrap_err().to_string();
    assert_eq!(err, "empty: no /coverage messages (magscan_msgs/msg/Coverage) in the bag");
}
