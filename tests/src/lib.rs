//! End-to-end helpers: a node graph (sim, actuator, policy) started in threads of this process on
//! its own DDS domain (loopback only), and the in-process reference rollout it must reproduce.
#![warn(missing_docs)]

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use magscan_ros::NetworkConfig;
use sim_core::baselines::Policy;
use sim_core::env::{CapsuleEnv, EnvConfig, Environment};
use sim_core::world::WorldConfig;

/// A node of the loop.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NodeKind {
    /// sim_node
    Sim,
    /// magnet_actuator_node
    Actuator,
    /// policy_node
    Policy,
}

/// What a finished node returned.
#[derive(Debug)]
pub enum NodeResult {
    /// sim_node's episodes.
    Sim(Result<Vec<sim_node::EpisodeSummary>, String>),
    /// The actuator's counters.
    Actuator(Result<magnet_actuator_node::Stats, String>),
    /// Commands the policy sent.
    Policy(Result<u64, String>),
}

/// Nodes running in threads on one domain; `stop()` ends them.
pub struct Graph {
    /// The network every node of this graph uses.
    pub net: NetworkConfig,
    stop: Arc<AtomicBool>,
    threads: Vec<(NodeKind, JoinHandle<NodeResult>)>,
}

impl Graph {
    /// An empty graph on `domain` (loopback only).
    pub fn new(domain: u16) -> Graph {
        Graph { net: NetworkConfig::loopback(domain), stop: Arc::new(AtomicBool::new(false)), threads: Vec::new() }
    }

    /// Starts a node with `--ros-args` `params` (`name:=value` strings).
    pub fn start(&mut self, kind: NodeKind, params: &[String]) {
        let mut argv = vec!["--ros-args".to_string()];
        for p in params {
            argv.push("-p".to_string());
            argv.push(p.clone());
        }
        let net = self.net;
        let stop = self.stop.clone();
        let h = std::thread::spawn(move || match kind {
            NodeKind::Sim => NodeResult::Sim(sim_node::dds::run_node(argv, net, stop, &mut std::io::sink())),
            NodeKind::Actuator => NodeResult::Actuator(magnet_actuator_node::dds::run_node(argv, net, stop)),
            NodeKind::Policy => NodeResult::Policy(policy_node::dds::run_node(argv, net, stop)),
        });
        self.threads.push((kind, h));
    }

    /// Waits for the sim to finish (within `timeout`), then stops everything; returns every result.
    pub fn finish(mut self, timeout: Duration) -> Vec<NodeResult> {
        let t0 = Instant::now();
        if let Some(i) = self.threads.iter().position(|(k, _)| *k == NodeKind::Sim) {
            while !self.threads[i].1.is_finished() && t0.elapsed() < timeout {
                std::thread::sleep(Duration::from_millis(5));
            }
        }
        self.stop.store(true, Ordering::SeqCst);
        self.threads.drain(..).map(|(_, h)| h.join().expect("node thread panicked")).collect()
    }

    /// Stops every node now.
    pub fn stop(self) -> Vec<NodeResult> {
        self.stop.store(true, Ordering::SeqCst);
        self.threads.into_iter().map(|(_, h)| h.join().expect("node thread panicked")).collect()
    }
}

/// The sim's episodes from a graph's results.
pub fn sim_summaries(results: &[NodeResult]) -> Vec<sim_node::EpisodeSummary> {
    for r in results {
        if let NodeResult::Sim(s) = r {
            return s.clone().unwrap_or_else(|e| panic!("sim_node failed: {e}"));
        }
    }
    panic!("no sim_node in the graph")
}

/// The actuator's counters from a graph's results.
pub fn actuator_stats(results: &[NodeResult]) -> magnet_actuator_node::Stats {
    for r in results {
        if let NodeResult::Actuator(s) = r {
            return s.clone().unwrap_or_else(|e| panic!("actuator failed: {e}"));
        }
    }
    panic!("no actuator in the graph")
}

/// The in-process rollout (`CapsuleEnv`, the environment training and `magscan eval` use) with the
/// same seed and policy: the coverage after every step (index 0 = after reset), up to `steps` or the
/// episode's end.
pub fn in_process_rollout(world_config: &WorldConfig, seed: u64, steps: u64, policy_spec: &str) -> Vec<f64> {
    let mut env = CapsuleEnv::new(EnvConfig { world: world_config.clone(), ..EnvConfig::default() }).expect("environment");
    let mut policy = policy(policy_spec);
    policy.reset(seed);
    let mut obs = env.reset(seed);
    let mut trace = vec![env.world().coverage().percent()];
    for _ in 0..steps {
        let step = env.step(&policy.act(&obs));
        trace.push(step.info.coverage_pct);
        obs = step.obs;
        if step.terminated || step.truncated {
            break;
        }
    }
    trace
}

/// A boxed policy, for tests that drive one directly.
pub fn policy(spec: &str) -> Box<dyn Policy> {
    policy_node::make_policy(spec, "paper", &WorldConfig::default()).expect("policy").0
}
