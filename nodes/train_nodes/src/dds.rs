//! The ROS 2 transport of the training nodes: the learner publishes `PolicyWeights` on
//! [`topics::POLICY_WEIGHTS`] (reliable, transient local, depth 1: a worker that starts late, and
//! every worker after a learner restart, gets the newest policy); workers publish `RolloutBatch` on
//! [`topics::ROLLOUTS`] (reliable, volatile, keep-all), each batch only once the learner's
//! subscription is matched, so discovery never loses one.

use std::collections::VecDeque;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use magscan_msgs::{PolicyWeights, RolloutBatch};
use magscan_policy::distributed::{LearnerIo, Recv, WorkerIo, WorkerSummary};
use magscan_policy::trainer::TrainSummary;
use magscan_msgs::topics;
use magscan_ros::{drain, live_params::NodeParameters, RosNode, Waiter};
use ros2_client::{log::LogLevel, Publisher, Subscription};

use crate::{run_learner, run_rollout, LearnerNodeConfig, RolloutNodeConfig, LEARNER_NODE, ROLLOUT_NODE};

/// How long a worker waits for the learner's subscription before publishing anyway.
const MATCH_TIMEOUT: Duration = Duration::from_secs(30);
/// How long a learner waits, before it exits, for every worker to acknowledge its last message (the end of
/// training): a reliable writer repairs a lost sample only while it lives.
pub const END_ACK_TIMEOUT: Duration = Duration::from_secs(10);

/// A rollout worker's endpoints.
pub struct WorkerDds {
    /// The node (logging).
    pub node: RosNode,
    weights: Subscription<PolicyWeights>,
    batches: Publisher<RolloutBatch>,
    waiter: Waiter,
    stop: Arc<AtomicBool>,
    /// The first policy has been taken (see [`WorkerIo::weights`]).
    started: bool,
}

/// A late worker's first policy: the learner's history arrives over several datagrams, so the
/// worker takes the newest that came until none came for this long.
const HISTORY_SETTLE: Duration = Duration::from_millis(100);

impl WorkerDds {
    /// Creates the endpoints with the QoS of docs/ARCHITECTURE.md.
    pub fn new(mut node: RosNode, stop: Arc<AtomicBool>) -> Result<WorkerDds, magscan_ros::NodeError> {
        let mut weights = node.subscription_on(&topics::POLICY_WEIGHTS)?;
        let batches = node.publisher_on(&topics::ROLLOUTS)?;
        let mut waiter = Waiter::new()?;
        waiter.register(&mut weights)?;
        Ok(WorkerDds { node, weights, batches, waiter, stop, started: false })
    }
}

impl WorkerIo for WorkerDds {
    fn weights(&mut self, timeout: Duration) -> Recv<PolicyWeights> {
        if self.stop.load(Ordering::SeqCst) {
            return Recv::Stopped;
        }
        let newest_of = |v: Vec<PolicyWeights>| v.into_iter().max_by_key(|w| w.version);
        let mut newest = newest_of(drain(&self.weights));
        if newest.is_none() && !timeout.is_zero() {
            self.waiter.wait(timeout);
            newest = newest_of(drain(&self.weights));
        }
        if newest.is_some() && !self.started {
            // Joining a running learner: its transient-local history (older versions too, until the
            // writer cleans its cache) is still arriving; act on the newest of it.
            self.started = true;
            let t0 = Instant::now();
            loop {
                self.waiter.wait(HISTORY_SETTLE);
                let more = drain(&self.weights);
                if more.is_empty() || t0.elapsed() > Duration::from_secs(2) {
                    break;
                }
                newest = newest_of(more.into_iter().chain(newest).collect());
            }
        }
        match newest {
            Some(w) => Recv::Got(w),
            None if self.stop.load(Ordering::SeqCst) => Recv::Stopped,
            None => Recv::Timeout,
        }
    }

    fn publish(&mut self, batch: &RolloutBatch) -> magscan_policy::Result<()> {
        let t0 = Instant::now();
        while self.batches.get_subscription_count(self.node.inner()) == 0 && t0.elapsed() < MATCH_TIMEOUT && !self.stop.load(Ordering::SeqCst) {
            std::thread::sleep(Duration::from_millis(10));
        }
        self.batches.publish(batch.clone()).map_err(|e| magscan_policy::Error::Transport(format!("cannot publish {}: {e:?}", topics::ROLLOUTS.name())))
    }
}

/// The learner's endpoints.
pub struct LearnerDds {
    /// The node (logging).
    pub node: RosNode,
    batches: Subscription<RolloutBatch>,
    weights: Publisher<PolicyWeights>,
    waiter: Waiter,
    stop: Arc<AtomicBool>,
    queue: VecDeque<RolloutBatch>,
}

impl LearnerDds {
    /// Creates the endpoints with the QoS of docs/ARCHITECTURE.md.
    pub fn new(mut node: RosNode, stop: Arc<AtomicBool>) -> Result<LearnerDds, magscan_ros::NodeError> {
        let mut batches = node.subscription_on(&topics::ROLLOUTS)?;
        let weights = node.publisher_on(&topics::POLICY_WEIGHTS)?;
        let mut waiter = Waiter::new()?;
        waiter.register(&mut batches)?;
        Ok(LearnerDds { node, batches, weights, waiter, stop, queue: VecDeque::new() })
    }
}

impl LearnerIo for LearnerDds {
    fn batch(&mut self, timeout: Duration) -> Recv<RolloutBatch> {
        if self.stop.load(Ordering::SeqCst) {
            return Recv::Stopped;
        }
        if self.queue.is_empty() {
            self.queue.extend(drain(&self.batches));
        }
        if self.queue.is_empty() {
            self.waiter.wait(timeout);
            self.queue.extend(drain(&self.batches));
        }
        match self.queue.pop_front() {
            Some(b) => Recv::Got(b),
            None => Recv::Timeout,
        }
    }

    fn publish(&mut self, weights: &PolicyWeights) -> magscan_policy::Result<()> {
        self.weights.publish(weights.clone()).map_err(|e| magscan_policy::Error::Transport(format!("cannot publish {}: {e:?}", topics::POLICY_WEIGHTS.name())))
    }

    fn log(&mut self, line: &str) {
        self.node.log(LogLevel::Info, line);
    }
}

/// `rollout_node`'s `main`.
pub fn rollout_main(argv: Vec<String>) -> anyhow::Result<()> {
    run_rollout_node(argv, magscan_ros::NetworkConfig::from_env()?, magscan_ros::stop_on_signal()).map(|_| ())
}

/// The rollout node on network `net` until the learner ends training or `stop` is set.
pub fn run_rollout_node(argv: Vec<String>, net: magscan_ros::NetworkConfig, stop: Arc<AtomicBool>) -> anyhow::Result<WorkerSummary> {
    let s = magscan_ros::startup_with(ROLLOUT_NODE, argv, RolloutNodeConfig::default(), net)?;
    s.config.task.load()?; // a bad config is an error before any DDS traffic
    let node = RosNode::new(ROLLOUT_NODE, &s.args, &s.net, NodeParameters::of(&s.config))?;
    let name = node.name().to_string();
    let mut io = WorkerDds::new(node, stop)?;
    let c = &s.config;
    io.node.log(LogLevel::Info, &format!("worker {} of {}: waiting for the learner's policy on {}", c.worker_index, c.workers, topics::POLICY_WEIGHTS.name()));
    let summary = run_rollout(c, &name, &mut io)?;
    io.node.log(
        LogLevel::Info,
        &format!(
            "done: {} batches, {} env-steps in {:.1} s ({:.0} env-steps/s; {:.1} s of it waiting for weights, {:.0} env-steps/s besides); first policy version {}",
            summary.batches,
            summary.env_steps,
            summary.wall_s,
            summary.env_steps as f64 / summary.wall_s.max(1e-9),
            summary.waiting_s,
            summary.env_steps as f64 / (summary.wall_s - summary.waiting_s).max(1e-9),
            summary.first_version.map(|v| v.to_string()).unwrap_or_else(|| "-".into())
        ),
    );
    Ok(summary)
}

/// `learner_node`'s `main`.
pub fn learner_main(argv: Vec<String>) -> anyhow::Result<()> {
    run_learner_node(argv, magscan_ros::NetworkConfig::from_env()?, magscan_ros::stop_on_signal()).map(|_| ())
}

/// The learner node on network `net` until the budget is reached or `stop` is set (then it saves a
/// checkpoint to resume from).
pub fn run_learner_node(argv: Vec<String>, net: magscan_ros::NetworkConfig, stop: Arc<AtomicBool>) -> anyhow::Result<TrainSummary> {
    let command_line = std::iter::once(LEARNER_NODE.to_string()).chain(argv.iter().cloned()).collect::<Vec<_>>().join(" ");
    let s = magscan_ros::startup_with(LEARNER_NODE, argv, LearnerNodeConfig::default(), net)?;
    s.config.task.load()?;
    let node = RosNode::new(LEARNER_NODE, &s.args, &s.net, NodeParameters::of(&s.config))?;
    let mut io = LearnerDds::new(node, stop)?;
    io.node.log(LogLevel::Info, &format!("learner: {} worker(s) expected, writing {}", s.config.workers, s.config.out));
    let result = run_learner(&s.config, &command_line, &mut io);
    // Whatever ended the run, the workers were told (or the run never started): see that they heard it.
    match io.weights.wait_for_acknowledgments(END_ACK_TIMEOUT) {
        Ok(true) => {}
        Ok(false) => io.node.log(LogLevel::Warn, &format!("not every worker acknowledged the end of training within {END_ACK_TIMEOUT:?}")),
        Err(e) => io.node.log(LogLevel::Warn, &format!("cannot wait for the workers' acknowledgments: {e:?}")),
    }
    let summary = result?;
    io.node.log(LogLevel::Info, &format!("{} (in {})", summary.line(), s.config.out));
    Ok(summary)
}
