//! End-to-end helpers: a node graph (sim, actuator, policy) started in threads of this process on
//! its own DDS domain (loopback only), and the in-process reference rollout it must reproduce.
#![warn(missing_docs)]

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use magscan_ros::NetworkConfig;
use sim_core::baselines::Policy;
pub use sim_core::env::EndReason;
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
    Sim(anyhow::Result<Vec<sim_node::EpisodeSummary>>),
    /// The actuator's counters.
    Actuator(anyhow::Result<magnet_actuator_node::Stats>),
    /// Commands the policy sent.
    Policy(anyhow::Result<u64>),
}

/// Nodes running in threads on one domain; `stop()` ends them.
pub struct Graph {
    /// The network every node of this graph uses.
    pub net: NetworkConfig,
    stop: Arc<AtomicBool>,
    threads: Vec<(NodeKind, JoinHandle<NodeResult>)>,
    /// `-r __ns:=` of every node, if set.
    namespace: Option<String>,
}

impl Graph {
    /// An empty graph on `domain` (loopback only).
    pub fn new(domain: u16) -> Graph {
        Graph { net: NetworkConfig::loopback(domain), stop: Arc::new(AtomicBool::new(false)), threads: Vec::new(), namespace: None }
    }

    /// Every node of the graph started in namespace `ns` (`-r __ns:=ns`).
    pub fn in_namespace(mut self, ns: &str) -> Graph {
        self.namespace = Some(ns.to_string());
        self
    }

    /// Starts a node with `--ros-args` `params` (`name:=value` strings).
    pub fn start(&mut self, kind: NodeKind, params: &[String]) {
        let mut argv = vec!["--ros-args".to_string()];
        if let Some(ns) = &self.namespace {
            argv.extend(["-r".to_string(), format!("__ns:={ns}")]);
        }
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
            return s.as_ref().unwrap_or_else(|e| panic!("sim_node failed: {e:#}")).clone();
        }
    }
    panic!("no sim_node in the graph")
}

/// The actuator's counters from a graph's results.
pub fn actuator_stats(results: &[NodeResult]) -> magnet_actuator_node::Stats {
    for r in results {
        if let NodeResult::Actuator(s) = r {
            return s.as_ref().unwrap_or_else(|e| panic!("actuator failed: {e:#}")).clone();
        }
    }
    panic!("no actuator in the graph")
}

/// An in-process episode: the coverage after every step (index 0 = after reset) and why it ended.
#[derive(Clone, Debug, PartialEq)]
pub struct Rollout {
    /// Coverage after each step, percent.
    pub coverage_trace: Vec<f64>,
    /// Why the environment ended the episode; `None` when it was cut at `steps`.
    pub reason: Option<EndReason>,
}

/// The in-process rollout (`CapsuleEnv`, the environment training and `magscan eval` use, stepped as
/// `sim_core::rollout::run_episode` steps it) with the same seed and policy, for up to `steps` steps
/// or until the environment ends the episode.
pub fn in_process_rollout(world_config: &WorldConfig, seed: u64, steps: u64, policy_spec: &str) -> Rollout {
    in_process_rollout_with(EnvConfig { world: world_config.clone(), ..EnvConfig::default() }, seed, steps, policy(policy_spec))
}

/// [`in_process_rollout`] with an explicit environment config and policy.
pub fn in_process_rollout_with(config: EnvConfig, seed: u64, steps: u64, mut policy: Box<dyn Policy>) -> Rollout {
    let mut env = CapsuleEnv::new(config).expect("environment");
    let mut obs = env.reset(seed);
    policy.reset(seed);
    let mut coverage_trace = vec![env.world().coverage().percent()];
    let mut reason = None;
    for _ in 0..steps {
        let step = env.step(&policy.act(&obs));
        coverage_trace.push(step.info.coverage_pct);
        obs = step.obs;
        if step.info.reason.is_some() {
            reason = step.info.reason;
            break;
        }
    }
    Rollout { coverage_trace, reason }
}

/// A boxed policy, for tests that drive one directly.
pub fn policy(spec: &str) -> Box<dyn Policy> {
    policy_with_mode(spec, "mean")
}

/// A boxed policy in `action_mode` (`mean`, `sample:SEED`, `sample:SEED:SCALE`), as policy_node builds it.
pub fn policy_with_mode(spec: &str, action_mode: &str) -> Box<dyn Policy> {
    policy_node::make_policy(spec, "paper", action_mode, &WorldConfig::default()).expect("policy").0
}

/// A shipped checkpoint, `nodes/policy/trained/NAME/policy.safetensors`.
pub fn shipped_policy(name: &str) -> String {
    format!("{}/../nodes/policy/trained/{name}/policy.safetensors", env!("CARGO_MANIFEST_DIR"))
}

/// Every `/episode` message a probe on `net` receives until one with a non-empty reason has come
/// (or `timeout`); start it before the sim (the topic is transient local, so later also works).
pub fn episode_probe(net: NetworkConfig, timeout: Duration) -> JoinHandle<Vec<magscan_msgs::Episode>> {
    let ready = Arc::new(AtomicBool::new(false));
    let r = ready.clone();
    let h = std::thread::spawn(move || {
        let mut node = magscan_ros::RosNode::new("episode_probe", &magscan_ros::RosArgs::default(), &net, vec![]).expect("probe node");
        let mut sub = node.subscription_on(&magscan_msgs::topics::EPISODE).expect("probe subscription");
        let mut w = magscan_ros::Waiter::new().expect("waiter");
        w.register(&mut sub).expect("register");
        r.store(true, Ordering::SeqCst);
        let t0 = Instant::now();
        let mut got = Vec::new();
        while t0.elapsed() < timeout && !got.iter().any(|e: &magscan_msgs::Episode| !e.reason.is_empty()) {
            w.wait(Duration::from_millis(20));
            got.extend(magscan_ros::drain(&sub));
        }
        got
    });
    while !ready.load(Ordering::SeqCst) {
        std::thread::sleep(Duration::from_millis(5));
    }
    h
}
