//! `cargo run --release -p magscan_e2e --bin magscan_dds_bench [POLICY] [--runs N] [--latency-steps N]
//! [--only lockstep|latency|orders]` — the node suite's figures, over DDS on
//! loopback (each node its own participant, in threads of this process):
//! 1. lock-step closed-loop episode (1500 steps, sim + actuator + policy): wall time, median of 3, and each
//!    step leg by leg (`magscan_ros::hop_trace`: the three DDS hops, the policy, the actuator);
//! 2. command-to-pose latency in real-time mode (probe = policy): median and p99;
//! 3. time to the first command for each of the 6 start orders of sim, actuator, policy.

use std::collections::HashMap;
use std::time::{Duration, Instant};

use magscan_e2e::{sim_summaries, Graph, NodeKind};
use magscan_msgs::geometry_msgs::{Twist, Vector3};
use magscan_msgs::topics;
use magscan_ros::{convert, drain, hop_trace, RosArgs, RosNode, Waiter};

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

fn percentile(v: &mut [f64], p: f64) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[((v.len() as f64 - 1.0) * p).round() as usize]
}

/// One lock-step episode: loop wall time, with startup, final coverage, the sim's split and the
/// legs of each step (`magscan_ros::hop_trace`).
fn lockstep_episode(domain: u16, policy: &str) -> (f64, f64, f64, sim_node::LoopSplit, [Vec<f64>; 5]) {
    let t0 = Instant::now();
    hop_trace::start();
    let mut g = Graph::new(domain);
    g.start(NodeKind::Actuator, &["mode:=lockstep".into()]);
    g.start(NodeKind::Policy, &["mode:=lockstep".into(), format!("policy:={policy}")]);
    g.start(NodeKind::Sim, &["mode:=lockstep".into(), "steps:=1500".into()]);
    let r = g.finish(Duration::from_secs(300));
    let legs = hop_trace::leg_durations(&hop_trace::stop());
    let s = sim_summaries(&r);
    (s[0].loop_wall_s, t0.elapsed().as_secs_f64(), *s[0].coverage_trace.last().unwrap(), s[0].loop_split, legs)
}

fn realtime_latency(domain: u16, steps: u64) -> Vec<f64> {
    let mut g = Graph::new(domain);
    g.start(NodeKind::Actuator, &["mode:=realtime".into()]);
    let mut node = RosNode::new("latency_probe", &RosArgs::default(), &g.net, vec![]).unwrap();
    let mut odom = node.subscription_on(&topics::ODOM).unwrap();
    let mut pose = node.subscription_on(&topics::MAGNET_POSE).unwrap();
    let cmd = node.publisher_on(&topics::CMD_VEL).unwrap();
    let mut w = Waiter::new().unwrap();
    w.register(&mut odom).unwrap();
    w.register(&mut pose).unwrap();
    while cmd.get_subscription_count(node.inner()) == 0 {
        std::thread::sleep(Duration::from_millis(10));
    }
    g.start(NodeKind::Sim, &["mode:=realtime".into(), format!("steps:={steps}"), "publish_mesh:=false".into()]);
    let mut sent: HashMap<u64, Instant> = HashMap::new();
    let mut lat = Vec::new();
    let t0 = Instant::now();
    while t0.elapsed() < Duration::from_secs_f64(steps as f64 * 0.1 + 20.0) && lat.len() < steps as usize - 1 {
        w.wait(Duration::from_millis(5));
        for o in drain(&odom) {
            let k = convert::time_step(&o.header.stamp);
            if let std::collections::hash_map::Entry::Vacant(e) = sent.entry(k) {
                e.insert(Instant::now());
                let x = if k % 20 < 10 { 0.02 } else { -0.02 };
                cmd.publish(Twist { linear: Vector3 { x, y: 0.0, z: 0.0 }, angular: Vector3::default() }).unwrap();
            }
        }
        for p in drain(&pose) {
            let k = convert::time_step(&p.header.stamp);
            if k > 0 {
                if let Some(t) = sent.remove(&(k - 1)) {
                    lat.push(t.elapsed().as_secs_f64());
                }
            }
        }
    }
    let _ = g.finish(Duration::from_secs(30));
    lat
}

fn first_command(domain: u16, order: [NodeKind; 3]) -> (f64, f64) {
    let mut g = Graph::new(domain);
    let mut node = RosNode::new("order_probe", &RosArgs::default(), &g.net, vec![]).unwrap();
    let mut sub = node.subscription_on(&topics::CMD_VEL).unwrap();
    let mut w = Waiter::new().unwrap();
    w.register(&mut sub).unwrap();
    let t_first = Instant::now();
    let mut t_last = t_first;
    let mut got = None;
    // Watches /magnet/cmd_vel until `until` (or the first command).
    let mut watch = |until: Instant, got: &mut Option<Instant>| {
        while got.is_none() && Instant::now() < until {
            w.wait(Duration::from_millis(1));
            if !drain(&sub).is_empty() {
                *got = Some(Instant::now());
            }
        }
    };
    for (i, k) in order.into_iter().enumerate() {
        let p: Vec<String> = match k {
            NodeKind::Sim => vec!["mode:=lockstep".into(), "steps:=20".into(), "publish_mesh:=false".into()],
            NodeKind::Actuator => vec!["mode:=lockstep".into()],
            NodeKind::Policy => vec!["mode:=lockstep".into(), "policy:=lawnmower".into()],
        };
        t_last = Instant::now();
        g.start(k, &p);
        if i < 2 {
            watch(t_last + Duration::from_millis(500), &mut got);
        }
    }
    watch(t_first + Duration::from_secs(60), &mut got);
    let got = got.unwrap_or_else(|| panic!("no command for order {order:?}"));
    let r = g.finish(Duration::from_secs(60));
    assert_eq!(sim_summaries(&r)[0].coverage_trace.len(), 21);
    ((got - t_last).as_secs_f64(), (got - t_first).as_secs_f64())
}

/// `[POLICY] [--runs N] [--latency-steps N] [--only lockstep|latency|orders]`
struct Opts {
    policy: String,
    runs: u16,
    latency_steps: u64,
    only: Option<String>,
}

fn opts() -> anyhow::Result<Opts> {
    let mut o = Opts { policy: "lawnmower".to_string(), runs: 3, latency_steps: 150, only: None };
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut value = |name: &str| args.next().ok_or_else(|| anyhow::anyhow!("{name} needs a value"));
        match a.as_str() {
            "--runs" => o.runs = value("--runs")?.parse().map_err(|e| anyhow::anyhow!("--runs: {e}"))?,
            "--latency-steps" => o.latency_steps = value("--latency-steps")?.parse().map_err(|e| anyhow::anyhow!("--latency-steps: {e}"))?,
            "--only" => o.only = Some(value("--only")?),
            s if s.starts_with("--") => anyhow::bail!("unknown option {s}"),
            s => o.policy = s.to_string(),
        }
    }
    if o.runs == 0 || o.latency_steps < 10 {
        anyhow::bail!("--runs must be >= 1 and --latency-steps >= 10");
    }
    Ok(o)
}

fn main() {
    let o = opts().unwrap_or_else(|e| {
        eprintln!("magscan_dds_bench: error: {e}");
        std::process::exit(2)
    });
    let run = |what: &str| o.only.as_deref().is_none_or(|x| x == what);
    println!("# magscan DDS figures (loopback, one participant per node, policy {})", o.policy);
    if run("lockstep") {
        let mut loops = Vec::new();
        let mut totals = Vec::new();
        for i in 0..o.runs {
            let (l, t, c, split, mut legs) = lockstep_episode(magscan_ros::test_domains::BENCH_LOCKSTEP.id(i % magscan_ros::test_domains::BENCH_LOCKSTEP.count), &o.policy);
            println!("lock-step episode {i}: loop {l:.3} s, with startup {t:.3} s, final coverage {c:.2} %");
            // Per step: the sim's world step and publishing, then the wait for the pose, which holds
            // sim → policy (state), the policy's inference, policy → actuator (/magnet/cmd_vel), the
            // actuator's step and actuator → sim (/magnet/pose).
            let per_step = |s: f64| s / 1500.0 * 1e6;
            println!(
                "  per step: world {:.0} µs, publishing {:.0} µs, waiting for the pose (3 DDS hops + policy + actuator) {:.0} µs",
                per_step(split.world_s),
                per_step(split.publish_s),
                per_step(split.wait_s)
            );
            // The wait's legs, from marks each node makes on one timeline (the nodes are threads here).
            let parts: Vec<String> = hop_trace::LEGS
                .iter()
                .zip(legs.iter_mut())
                .filter(|(_, v)| !v.is_empty())
                .map(|((name, _, _), v)| {
                    let n = v.len();
                    let mean = v.iter().sum::<f64>() / n as f64;
                    format!("{name} median {:.0} / mean {:.0} µs", 1e6 * median(v), 1e6 * mean)
                })
                .collect();
            println!("  per step, leg by leg ({} steps): {}", legs[0].len(), parts.join("; "));
            loops.push(l);
            totals.push(t);
        }
        println!(
            "lock-step 1500-step episode wall time, median of {}: {:.3} s (loop alone), {:.3} s (incl. node start and world build)",
            o.runs,
            median(&mut loops),
            median(&mut totals)
        );
    }
    if run("latency") {
        let mut lat = realtime_latency(magscan_ros::test_domains::BENCH_LATENCY, o.latency_steps);
        let n = lat.len();
        let slow = lat.iter().filter(|l| **l > 0.010).count();
        println!(
            "real-time command-to-pose latency ({n} samples): median {:.3} ms, p90 {:.3} ms, p99 {:.3} ms, max {:.3} ms, {slow} above 10 ms",
            1e3 * median(&mut lat),
            1e3 * percentile(&mut lat, 0.90),
            1e3 * percentile(&mut lat, 0.99),
            1e3 * percentile(&mut lat, 1.0)
        );
    }
    if run("orders") {
        use NodeKind::*;
        let orders = [[Sim, Actuator, Policy], [Sim, Policy, Actuator], [Actuator, Sim, Policy], [Actuator, Policy, Sim], [Policy, Sim, Actuator], [Policy, Actuator, Sim]];
        for (i, o) in orders.iter().enumerate() {
            let (from_last, from_first) = first_command(magscan_ros::test_domains::BENCH_START_ORDERS.id(i as u16), *o);
            println!(
                "start order {o:?}: first command {:.0} ms after the last node started ({:.0} ms after the first; starts 500 ms apart)",
                1e3 * from_last,
                1e3 * from_first
            );
        }
    }
}
