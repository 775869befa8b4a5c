//! The ROS 2 transport of the policy node.

use std::collections::VecDeque;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::Duration;

use anyhow::bail;
use magscan_msgs::geometry_msgs::{PoseStamped, Twist, Vector3};
use magscan_msgs::nav_msgs::Odometry;
use magscan_msgs::sensor_msgs::PointCloud2;
use magscan_msgs::{Coverage, Episode};
use magscan_msgs::topics;
use magscan_ros::live_params::{LiveConfig, NodeParameters};
use magscan_ros::{convert, drain, Inbox, RosNode, Waiter};
use ros2_client::{log::LogLevel, Publisher, Subscription};

use crate::{coverage_percent, make_policy, observer, run, CapsuleObs, Command, Input, PolicyCore, PolicyIo, PolicyNodeConfig, NODE_NAME};

/// Capsule state from an Odometry (twist back to world frame, as the environment observes it).
pub fn capsule_obs(o: &Odometry) -> CapsuleObs {
    let orientation = convert::from_quaternion(&o.pose.pose.orientation);
    let body_linvel = convert::from_vector(&o.twist.twist.linear);
    CapsuleObs {
        body_linvel,
        step: convert::time_step(&o.header.stamp),
        position: convert::from_point(&o.pose.pose.position),
        orientation,
        linvel: orientation * convert::from_vector(&o.twist.twist.linear),
        angvel: orientation * convert::from_vector(&o.twist.twist.angular),
    }
}

/// Every endpoint of the policy node.
pub struct DdsIo {
    node: RosNode,
    subs: Subscriptions,
    cmd: Publisher<Twist>,
    inbox: Inbox<Input>,
    matched: bool,
    /// Accepted `ros2 param set`s of the live parameters.
    live: Option<LiveConfig<PolicyNodeConfig>>,
}

struct Subscriptions {
    odom: Subscription<Odometry>,
    pose: Subscription<PoseStamped>,
    coverage: Subscription<Coverage>,
    regions: Option<Subscription<PointCloud2>>,
    episode: Subscription<Episode>,
}

impl DdsIo {
    /// Creates every endpoint from the topic table, `magscan_msgs::topics` (/coverage/regions only when the observation
    /// needs it).
    pub fn new(mut node: RosNode, needs_regions: bool, stop: Arc<AtomicBool>) -> anyhow::Result<DdsIo> {
        let mut odom = node.subscription_on(&topics::ODOM)?;
        let mut pose = node.subscription_on(&topics::MAGNET_POSE)?;
        let mut coverage = node.subscription_on(&topics::COVERAGE)?;
        let mut episode = node.subscription_on(&topics::EPISODE)?;
        let cmd = node.publisher_on(&topics::CMD_VEL)?;
        let mut waiter = Waiter::new()?;
        waiter.register(&mut odom)?;
        waiter.register(&mut pose)?;
        waiter.register(&mut coverage)?;
        waiter.register(&mut episode)?;
        let regions = match needs_regions {
            true => {
                let mut r = node.subscription_on(&topics::COVERAGE_REGIONS)?;
                waiter.register(&mut r)?;
                Some(r)
            }
            false => None,
        };
        let subs = Subscriptions { odom, pose, coverage, regions, episode };
        Ok(DdsIo { node, subs, cmd, inbox: Inbox::new(waiter, stop), matched: false, live: None })
    }

    /// Follows accepted `ros2 param set`s of the live parameters.
    pub fn with_live(mut self, live: LiveConfig<PolicyNodeConfig>) -> DdsIo {
        self.live = Some(live);
        self
    }
}

/// The parameters `ros2 param set` changes while the node runs.
pub const LIVE_PARAMETERS: &[&str] = &["action_mode"];

/// A config's policy, as a live `set` would make it (the check a new value must pass).
fn check_policy(c: &PolicyNodeConfig) -> Result<(), crate::PolicyNodeError> {
    make_policy(&c.policy, &c.obs_set, &c.action_mode, &c.world).map(|_| ())
}

impl Subscriptions {
    fn fill(&self, node: &RosNode, pending: &mut VecDeque<Input>) {
        for e in drain(&self.episode) {
            if e.reason.is_empty() {
                pending.push_back(Input::EpisodeStart { step: convert::time_step(&e.start), seed: e.seed });
            }
        }
        for c in drain(&self.coverage) {
            pending.push_back(Input::Coverage { step: convert::time_step(&c.header.stamp), percent: coverage_percent(c.seen, c.total) });
        }
        for c in self.regions.as_ref().map(drain).unwrap_or_default() {
            match magscan_ros::regions::fractions_from_cloud(&c, sim_core::env::COARSE_MAP_CELLS) {
                Ok(fractions) => pending.push_back(Input::Regions { step: convert::time_step(&c.header.stamp), fractions }),
                Err(e) => node.log(LogLevel::Warn, &format!("dropped a sample: {e}")),
            }
        }
        for p in drain(&self.pose) {
            pending.push_back(Input::MagnetPose { step: convert::time_step(&p.header.stamp), position: convert::from_point(&p.pose.position) });
        }
        for o in drain(&self.odom) {
            magscan_ros::hop_trace::mark(magscan_ros::hop_trace::Mark::PolicyIn, convert::time_step(&o.header.stamp));
            pending.push_back(Input::Odom(capsule_obs(&o)));
        }
    }
}

impl PolicyIo for DdsIo {
    fn new_policy(&mut self) -> Option<Box<dyn sim_core::baselines::Policy>> {
        let c = self.live.as_mut()?.poll()?;
        match make_policy(&c.policy, &c.obs_set, &c.action_mode, &c.world) {
            Ok((policy, _)) => Some(policy),
            Err(e) => {
                self.node.log(LogLevel::Warn, &format!("action_mode {}: {e}", c.action_mode));
                None
            }
        }
    }

    fn log(&mut self, msg: &str) {
        self.node.log(LogLevel::Info, msg);
    }

    fn recv(&mut self, timeout: Duration) -> Result<Option<Input>, magscan_ros::Stopped> {
        let (subs, node) = (&self.subs, &self.node);
        self.inbox.recv(timeout, |q| subs.fill(node, q))
    }

    fn command_ready(&mut self) -> bool {
        if !self.matched {
            self.matched = self.cmd.get_subscription_count(self.node.inner()) > 0;
        }
        self.matched
    }

    fn publish(&mut self, cmd: &Command) {
        let (step, [x, y]) = *cmd;
        magscan_ros::hop_trace::mark(magscan_ros::hop_trace::Mark::PolicyOut, step);
        let twist = Twist { linear: Vector3 { x, y, z: 0.0 }, angular: Vector3::default() };
        if let Err(e) = self.cmd.publish(twist) {
            self.node.log(LogLevel::Error, &format!("cannot publish /magnet/cmd_vel: {e:?}"));
        }
    }
}

/// The node's `main`: a missing or corrupt checkpoint is a one-line error before any DDS traffic.
pub fn main(argv: Vec<String>) -> anyhow::Result<()> {
    run_node(argv, magscan_ros::NetworkConfig::from_env()?, magscan_ros::stop_on_signal()).map(|_| ())
}

/// The whole node on network `net` until `stop` is set; returns the number of commands sent.
pub fn run_node(argv: Vec<String>, net: magscan_ros::NetworkConfig, stop: Arc<AtomicBool>) -> anyhow::Result<u64> {
    let s = magscan_ros::startup_with(NODE_NAME, argv, PolicyNodeConfig::default(), net)?;
    let max_speed = s.config.world.actuator.max_speed_mps;
    if !(max_speed.is_finite() && max_speed > 0.0) {
        bail!("world.actuator.max_speed_mps must be a positive speed, got {max_speed}");
    }
    let (policy, obs_set) = make_policy(&s.config.policy, &s.config.obs_set, &s.config.action_mode, &s.config.world)?;
    let (observe, needs_coverage) = observer(&obs_set, s.config.steps, &s.config.world)?;
    let name = policy.name();
    let core = PolicyCore::new(s.config.mode, policy, observe, needs_coverage, max_speed);
    let (parameters, live) = NodeParameters::live(&s.config, LIVE_PARAMETERS, check_policy);
    let node = RosNode::new(NODE_NAME, &s.args, &s.net, parameters)?;
    let mut io = DdsIo::new(node, needs_coverage, stop)?.with_live(live);
    io.node.log(LogLevel::Info, &format!("policy {name} ({obs_set} observation, action mode {}), {:?} mode", s.config.action_mode, s.config.mode));
    Ok(run(core, &mut io))
}
