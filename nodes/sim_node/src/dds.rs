//! The ROS 2 transport of the sim node.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use anyhow::{bail, Context};
use magscan_msgs::geometry_msgs::PoseStamped;
use magscan_msgs::{Coverage, Episode};
use magscan_msgs::nav_msgs::Odometry;
use magscan_msgs::rosgraph_msgs::Clock;
use magscan_msgs::sensor_msgs::PointCloud2;
use magscan_msgs::tf2_msgs::TFMessage;
use magscan_msgs::visualization_msgs::Marker;
use magscan_msgs::topics;
use magscan_ros::live_params::{LiveConfig, NodeParameters};
use magscan_ros::{convert, drain, RosNode, Waiter};
use ros2_client::{log::LogLevel, Publisher, Subscription};
use sim_core::Vec3;

use crate::{run, Published, SimIo, SimNodeConfig, NODE_NAME};

/// Every endpoint of the sim node.
pub struct DdsIo {
    node: RosNode,
    clock: Publisher<Clock>,
    odom: Publisher<Odometry>,
    camera: Publisher<PoseStamped>,
    coverage: Publisher<Coverage>,
    map: Publisher<PointCloud2>,
    regions: Publisher<PointCloud2>,
    mesh: Publisher<Marker>,
    tf: Publisher<TFMessage>,
    tf_static: Publisher<TFMessage>,
    episode: Publisher<Episode>,
    initial: Publisher<PoseStamped>,
    pose: Subscription<PoseStamped>,
    waiter: Waiter,
    stop: Arc<AtomicBool>,
    /// Accepted `ros2 param set`s of the live parameters.
    live: Option<LiveConfig<SimNodeConfig>>,
}

impl DdsIo {
    /// Creates every endpoint from the topic table (`magscan_msgs::topics`).
    pub fn new(mut node: RosNode, stop: Arc<AtomicBool>) -> anyhow::Result<DdsIo> {
        let mut pose = node.subscription_on(&topics::MAGNET_POSE)?;
        let mut waiter = Waiter::new()?;
        waiter.register(&mut pose)?;
        Ok(DdsIo {
            clock: node.publisher_on(&topics::CLOCK)?,
            odom: node.publisher_on(&topics::ODOM)?,
            camera: node.publisher_on(&topics::CAMERA_POSE)?,
            coverage: node.publisher_on(&topics::COVERAGE)?,
            map: node.publisher_on(&topics::COVERAGE_MAP)?,
            regions: node.publisher_on(&topics::COVERAGE_REGIONS)?,
            mesh: node.publisher_on(&topics::STOMACH_MESH)?,
            tf: node.publisher_on(&topics::TF)?,
            tf_static: node.publisher_on(&topics::TF_STATIC)?,
            episode: node.publisher_on(&topics::EPISODE)?,
            initial: node.publisher_on(&topics::INITIAL_POSE)?,
            pose,
            waiter,
            node,
            stop,
            live: None,
        })
    }

    /// Follows accepted `ros2 param set`s of the live parameters.
    pub fn with_live(mut self, live: LiveConfig<SimNodeConfig>) -> DdsIo {
        self.live = Some(live);
        self
    }
}

fn report<E: std::fmt::Debug>(node: &RosNode, topic: &str, r: Result<(), E>) {
    if let Err(e) = r {
        node.log(LogLevel::Warn, &format!("cannot publish {topic}: {e:?}"));
    }
}

impl SimIo for DdsIo {
    fn publish(&mut self, m: Published) {
        match m {
            Published::Clock(c) => {
                let _ = self.clock.publish(c); // best effort
            }
            Published::Odom(o) => {
                magscan_ros::hop_trace::mark(magscan_ros::hop_trace::Mark::SimOut, convert::time_step(&o.header.stamp));
                report(&self.node, topics::ODOM.name(), self.odom.publish(o).map_err(|e| format!("{e:?}")))
            }
            Published::CameraPose(p) => report(&self.node, topics::CAMERA_POSE.name(), self.camera.publish(p).map_err(|e| format!("{e:?}"))),
            Published::Coverage(c) => report(&self.node, topics::COVERAGE.name(), self.coverage.publish(c).map_err(|e| format!("{e:?}"))),
            Published::CoverageMap(c) => {
                let _ = self.map.publish(c); // best effort
            }
            Published::CoverageRegions(c) => {
                report(&self.node, topics::COVERAGE_REGIONS.name(), self.regions.publish(c).map_err(|e| format!("{e:?}")))
            }
            Published::Mesh(m) => report(&self.node, topics::STOMACH_MESH.name(), self.mesh.publish(*m).map_err(|e| format!("{e:?}"))),
            Published::Tf(t) => report(&self.node, topics::TF.name(), self.tf.publish(t).map_err(|e| format!("{e:?}"))),
            Published::TfStatic(t) => report(&self.node, topics::TF_STATIC.name(), self.tf_static.publish(t).map_err(|e| format!("{e:?}"))),
            Published::Episode(e) => report(&self.node, topics::EPISODE.name(), self.episode.publish(e).map_err(|e| format!("{e:?}"))),
            Published::InitialPose(p) => report(&self.node, topics::INITIAL_POSE.name(), self.initial.publish(p).map_err(|e| format!("{e:?}"))),
        }
    }

    fn poll_poses(&mut self, timeout: Duration) -> Vec<(u64, Vec3)> {
        let mut got: Vec<(u64, Vec3)> =
            drain(&self.pose).iter().map(|p| (convert::time_step(&p.header.stamp), convert::from_point(&p.pose.position))).collect();
        if got.is_empty() {
            self.waiter.wait(timeout);
            got = drain(&self.pose).iter().map(|p| (convert::time_step(&p.header.stamp), convert::from_point(&p.pose.position))).collect();
        }
        if magscan_ros::hop_trace::recording() {
            for (step, _) in &got {
                magscan_ros::hop_trace::mark(magscan_ros::hop_trace::Mark::SimIn, *step);
            }
        }
        got
    }

    fn log(&mut self, warn: bool, msg: &str) {
        self.node.log(if warn { LogLevel::Warn } else { LogLevel::Info }, msg);
    }

    fn stop_requested(&self) -> bool {
        self.stop.load(Ordering::SeqCst)
    }

    fn new_rate(&mut self) -> Option<f64> {
        self.live.as_mut()?.poll().map(|c| c.rate)
    }

    fn wait_for_subscribers(&mut self, timeout: Duration) -> Result<(), crate::SimNodeError> {
        let start = std::time::Instant::now();
        loop {
            let node = self.node.inner();
            let counts = [
                (topics::CLOCK.name(), self.clock.get_subscription_count(node)),
                (topics::ODOM.name(), self.odom.get_subscription_count(node)),
                (topics::CAMERA_POSE.name(), self.camera.get_subscription_count(node)),
                (topics::COVERAGE.name(), self.coverage.get_subscription_count(node)),
                (topics::COVERAGE_MAP.name(), self.map.get_subscription_count(node)),
                (topics::COVERAGE_REGIONS.name(), self.regions.get_subscription_count(node)),
                (topics::STOMACH_MESH.name(), self.mesh.get_subscription_count(node)),
                (topics::TF.name(), self.tf.get_subscription_count(node)),
                (topics::TF_STATIC.name(), self.tf_static.get_subscription_count(node)),
                (topics::EPISODE.name(), self.episode.get_subscription_count(node)),
                (topics::INITIAL_POSE.name(), self.initial.get_subscription_count(node)),
            ];
            let Some((missing, _)) = counts.iter().find(|(_, n)| *n == 0) else {
                return Ok(());
            };
            if start.elapsed() >= timeout || self.stop_requested() {
                return Err(crate::SimNodeError::Transport(format!("wait_for_subscribers: nobody subscribed to {missing} within {:.1} s", timeout.as_secs_f64())));
            }
            std::thread::sleep(Duration::from_millis(5));
        }
    }
}

/// The node's `main`: coverage lines and a JSON summary per episode on stdout.
pub fn main(argv: Vec<String>) -> anyhow::Result<()> {
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    run_node(argv, magscan_ros::NetworkConfig::from_env()?, magscan_ros::stop_on_signal(), &mut out).map(|_| ())
}

/// The whole node on network `net` until its episodes are done or `stop` is set.
pub fn run_node(
    argv: Vec<String>,
    net: magscan_ros::NetworkConfig,
    stop: Arc<AtomicBool>,
    out: &mut dyn std::io::Write,
) -> anyhow::Result<Vec<crate::EpisodeSummary>> {
    let s = magscan_ros::startup_with(NODE_NAME, argv, SimNodeConfig::default(), net)?;
    check(&s.config)?;
    let world = sim_core::world::World::new(&s.config.world).context("world")?;
    // `rate` may change while the node runs (real time); everything else is read once.
    let (parameters, live) = NodeParameters::live(&s.config, LIVE_PARAMETERS, check);
    let node = RosNode::new(NODE_NAME, &s.args, &s.net, parameters)?;
    let mut io = DdsIo::new(node, stop)?.with_live(live);
    let summaries = run(&s.config, world, &mut io, &magscan_ros::ScaledWallClock::new(1.0), out)?;
    // Give reliable writers a moment to deliver the last samples before the participant goes.
    std::thread::sleep(Duration::from_millis(200));
    Ok(summaries)
}

/// The parameters `ros2 param set` changes while the node runs.
pub const LIVE_PARAMETERS: &[&str] = &["rate"];

fn check(c: &SimNodeConfig) -> anyhow::Result<()> {
    if !(c.rate.is_finite() && c.rate > 0.0) {
        bail!("rate must be a positive real-time factor, got {}", c.rate);
    }
    for (n, v) in [("lockstep_timeout_s", c.lockstep_timeout_s), ("republish_period_s", c.republish_period_s), ("clock_period_s", c.clock_period_s)] {
        if !(v.is_finite() && v > 0.0) {
            bail!("{n} must be a positive number of seconds, got {v}");
        }
    }
    if !(c.coverage_map_period_s.is_finite() && c.coverage_map_period_s >= 0.0) {
        bail!("coverage_map_period_s must be >= 0, got {}", c.coverage_map_period_s);
    }
    Ok(())
}
