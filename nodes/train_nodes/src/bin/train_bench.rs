//! `train_bench [--batches N]`: the learner's ingest limit over loopback DDS. A worker endpoint and a
//! learner endpoint (the nodes' own transport, `train_nodes::dds`) in one process exchange synthetic
//! `RolloutBatch`es of the sizes distributed training sends, at most 32 unread at a time (as the
//! workers pace themselves); prints bytes per batch, the median of five runs of batches/s and MB/s,
//! and any batch lost. Domain from ROS_DOMAIN_ID (loopback unless the environment opens it).

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::{anyhow, bail};
use magscan_msgs::{RolloutBatch, RosMessage};
use magscan_policy::distributed::{LearnerIo, Recv, WorkerIo};
use magscan_ros::{NetworkConfig, RosArgs, RosNode};
use train_nodes::dds::{LearnerDds, WorkerDds};

/// Batches sent but not yet taken, at most (RustDDS's reader keeps 64 samples of a topic unless the
/// QoS sets resource limits; a burst beyond that loses the oldest).
const MAX_IN_FLIGHT: usize = 32;

/// A batch of `m` environments × `t` steps (PPO arrays when `ppo`), an episode ending every 200 steps.
fn synthetic(m: usize, t: usize, od: usize, ad: usize, ppo: bool) -> RolloutBatch {
    let rows = m * t;
    let f = |n: usize| (0..n).map(|i| (i % 97) as f32 * 0.01).collect::<Vec<f32>>();
    let final_index: Vec<u32> = (0..rows as u32).filter(|r| (r / m as u32 + 1) % 200 == 0).collect();
    RolloutBatch {
        worker: "bench".into(),
        policy_version: 0,
        first_env: 0,
        num_envs: m as u32,
        steps: t as u32,
        obs_dim: od as u32,
        action_dim: ad as u32,
        episode_counts: vec![0; m],
        observations: f(rows * od),
        actions: f(rows * ad),
        rewards: f(rows),
        terminated: vec![false; rows],
        truncated: (0..rows).map(|r| final_index.contains(&(r as u32))).collect(),
        time_s: vec![1.0; rows],
        coverage_pct: vec![0.0; rows],
        log_probs: if ppo { f(rows) } else { Vec::new() },
        values: if ppo { f(rows) } else { Vec::new() },
        final_observations: f(final_index.len() * od),
        final_values: if ppo { f(final_index.len()) } else { Vec::new() },
        final_index,
        next_observations: f(m * od),
    }
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let batches: usize = match args.as_slice() {
        [] => 200,
        [flag, n] if flag == "--batches" => n.parse().map_err(|_| anyhow!("--batches: `{n}` is not a count"))?,
        _ => bail!("usage: train_bench [--batches N]"),
    };
    let net = NetworkConfig::from_env()?;
    let stop = Arc::new(AtomicBool::new(false));
    let ros_args = RosArgs::parse(Vec::<String>::new())?;
    let mut learner = LearnerDds::new(RosNode::new("bench_learner", &ros_args, &net, Vec::new())?, stop.clone())?;
    let mut worker = WorkerDds::new(RosNode::new("bench_worker", &ros_args, &net, Vec::new())?, stop)?;
    println!("{:<52} {:>10} {:>12} {:>8}", "batch", "bytes", "batches/s", "MB/s");
    let shapes = [
        ("Pendulum PPO: 2 of 4 envs x 1024 steps", synthetic(2, 1024, 3, 1, true)),
        ("capsule PPO, paper obs: 2 of 4 envs x 1024 steps", synthetic(2, 1024, 13, 2, true)),
        ("capsule PPO, extended obs: 2 of 4 envs x 1024 steps", synthetic(2, 1024, 47, 2, true)),
        ("Pendulum SAC: 1 env x 64 steps", synthetic(1, 64, 3, 1, false)),
        ("capsule SAC, paper obs: 2 of 4 envs x 64 steps", synthetic(2, 64, 13, 2, false)),
    ];
    for (name, batch) in shapes {
        let bytes = batch.to_cdr().len();
        let mut rates = Vec::new();
        let mut lost = Vec::new();
        // One unmeasured round first (right after matching RustDDS has lost samples of a burst), then five.
        for round in 0..6 {
            worker.publish(&batch)?;
            while !matches!(learner.batch(Duration::from_secs(5)), Recv::Got(_)) {}
            let received = AtomicUsize::new(0);
            let (got, secs) = std::thread::scope(|s| {
                let h = s.spawn(|| {
                    for sent in 0..batches {
                        // At most MAX_IN_FLIGHT unread batches, as the workers' pacing keeps it.
                        while sent - received.load(Ordering::SeqCst) >= MAX_IN_FLIGHT {
                            std::thread::yield_now();
                        }
                        worker.publish(&batch).expect("publish");
                    }
                });
                let t0 = Instant::now();
                let (mut got, mut last) = (0, t0);
                while got < batches && last.elapsed() < Duration::from_secs(3) {
                    if let Recv::Got(_) = learner.batch(Duration::from_millis(100)) {
                        got += 1;
                        received.store(got, Ordering::SeqCst);
                        last = Instant::now();
                    }
                }
                h.join().expect("sender");
                (got, (last - t0).as_secs_f64())
            });
            if std::env::var_os("TRAIN_BENCH_VERBOSE").is_some() {
                eprintln!("{name}: round {round}: {got} of {batches} in {secs:.3} s");
            }
            if round > 0 {
                rates.push(got as f64 / secs.max(1e-9));
                lost.push(batches - got);
            }
        }
        rates.sort_by(f64::total_cmp);
        let median = rates[2];
        let lost: usize = lost.iter().sum();
        println!("{name:<52} {bytes:>10} {median:>12.1} {:>8.1}   lost {lost} of {}", median * bytes as f64 / 1e6, 5 * batches);
    }
    Ok(())
}
