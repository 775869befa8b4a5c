//! The ROS 2 transport of the actuator node: subscriptions to `/magnet/cmd_vel`, `/capsule/odom`,
//! `/clock` and `/magnet/initial_pose`; publications of `/magnet/pose` and the world → magnet
//! transform on `/tf`.

use std::collections::VecDeque;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::Duration;

use anyhow::bail;
use magscan_msgs::geometry_msgs::{PoseStamped, Transform, TransformStamped, Twist};
use magscan_msgs::nav_msgs::Odometry;
use magscan_msgs::rosgraph_msgs::Clock;
use magscan_msgs::tf2_msgs::TFMessage;
use magscan_msgs::topics;
use magscan_ros::{convert, drain, live_params::NodeParameters, Inbox, RosNode, Waiter};
use ros2_client::{log::LogLevel, Publisher, Subscription};
use sim_core::UnitQuaternion;

use crate::{run, ActuatorIo, ActuatorNodeConfig, Input, Output, NODE_NAME};

/// The DDS side of [`ActuatorIo`].
pub struct DdsIo {
    node: RosNode,
    subs: Subscriptions,
    pose: Publisher<PoseStamped>,
    tf: Publisher<TFMessage>,
    inbox: Inbox<Input>,
    frame: String,
}

struct Subscriptions {
    cmd: Subscription<Twist>,
    odom: Subscription<Odometry>,
    clock: Subscription<Clock>,
    initial: Subscription<PoseStamped>,
    /// When the last command was taken (`magscan_ros::hop_trace`; only while it records).
    cmd_taken: std::cell::Cell<Option<std::time::Instant>>,
}

impl DdsIo {
    /// Creates every endpoint from the topic table (`magscan_msgs::topics`).
    pub fn new(mut node: RosNode, frame: &str, stop: Arc<AtomicBool>) -> anyhow::Result<DdsIo> {
        let mut cmd = node.subscription_on(&topics::CMD_VEL)?;
        let mut odom = node.subscription_on(&topics::ODOM)?;
        let mut clock = node.subscription_on(&topics::CLOCK)?;
        let mut initial = node.subscription_on(&topics::INITIAL_POSE)?;
        let pose = node.publisher_on(&topics::MAGNET_POSE)?;
        let tf = node.publisher_on(&topics::TF)?;
        let mut waiter = Waiter::new()?;
        waiter.register(&mut cmd)?;
        waiter.register(&mut odom)?;
        waiter.register(&mut clock)?;
        waiter.register(&mut initial)?;
        let subs = Subscriptions { cmd, odom, clock, initial, cmd_taken: std::cell::Cell::new(None) };
        Ok(DdsIo { node, subs, pose, tf, inbox: Inbox::new(waiter, stop), frame: frame.to_string() })
    }
}

impl Subscriptions {
    fn fill(&self, pending: &mut VecDeque<Input>) {
        for p in drain(&self.initial) {
            pending.push_back(Input::EpisodeStart {
                step: convert::time_step(&p.header.stamp),
                magnet_position: convert::from_point(&p.pose.position),
            });
        }
        for c in drain(&self.clock) {
            pending.push_back(Input::Clock(c.clock.to_secs_f64()));
        }
        for o in drain(&self.odom) {
            pending.push_back(Input::Odom {
                step: convert::time_step(&o.header.stamp),
                capsule_position: convert::from_point(&o.pose.pose.position),
            });
        }
        for t in drain(&self.cmd) {
            if magscan_ros::hop_trace::recording() && self.cmd_taken.get().is_none() {
                self.cmd_taken.set(Some(std::time::Instant::now()));
            }
            pending.push_back(Input::Cmd([t.linear.x, t.linear.y]));
        }
    }
}

impl ActuatorIo for DdsIo {
    fn recv(&mut self, timeout: Duration) -> Result<Option<Input>, magscan_ros::Stopped> {
        let subs = &self.subs;
        self.inbox.recv(timeout, |q| subs.fill(q))
    }

    fn emit(&mut self, output: &Output) {
        match output {
            Output::Pose { step, position } => {
                if let Some(taken) = self.subs.cmd_taken.take() {
                    magscan_ros::hop_trace::mark_at(magscan_ros::hop_trace::Mark::ActuatorIn, *step, taken);
                }
                magscan_ros::hop_trace::mark(magscan_ros::hop_trace::Mark::ActuatorOut, *step);
                let msg = convert::pose_stamped(*step, &self.frame, position, &UnitQuaternion::identity());
                if let Err(e) = self.pose.publish(msg) {
                    self.node.log(LogLevel::Error, &format!("cannot publish /magnet/pose: {e:?}"));
                }
                let tf = TFMessage {
                    transforms: vec![TransformStamped {
                        header: convert::header(*step, &self.frame),
                        child_frame_id: "magnet".to_string(),
                        transform: Transform { translation: convert::vector(position), rotation: Default::default() },
                    }],
                };
                let _ = self.tf.publish(tf);
            }
            Output::Warn(w) => self.node.log(LogLevel::Warn, w),
        }
    }
}

/// The node's `main`: parse `--ros-args`, build the node, run until Ctrl-C / SIGTERM.
pub fn main(argv: Vec<String>) -> anyhow::Result<()> {
    run_node(argv, magscan_ros::NetworkConfig::from_env()?, magscan_ros::stop_on_signal()).map(|_| ())
}

/// The whole node on network `net` until `stop` is set; returns the counters.
pub fn run_node(argv: Vec<String>, net: magscan_ros::NetworkConfig, stop: Arc<AtomicBool>) -> anyhow::Result<crate::Stats> {
    let s = magscan_ros::startup_with(NODE_NAME, argv, crate::default_config(), net)?;
    check(&s.config)?;
    let node = RosNode::new(NODE_NAME, &s.args, &s.net, NodeParameters::of(&s.config))?;
    let mut io = DdsIo::new(node, &s.config.frame_id, stop)?;
    io.node.log(LogLevel::Info, &format!("ready ({:?} mode, watchdog {} s)", s.config.mode, s.config.cmd_timeout_s));
    let stats = run(s.config, &mut io);
    io.node.log(
        LogLevel::Info,
        &format!("stopped: {} commands ({} rejected as non-finite), {} watchdog stops, {} poses", stats.commands, stats.rejected, stats.timeouts, stats.poses),
    );
    Ok(stats)
}

fn check(c: &ActuatorNodeConfig) -> anyhow::Result<()> {
    if !(c.cmd_timeout_s.is_finite() && c.cmd_timeout_s > 0.0) {
        bail!("cmd_timeout_s must be a positive number of seconds, got {}", c.cmd_timeout_s);
    }
    if !(c.realtime_wait_s.is_finite() && c.realtime_wait_s >= 0.0) {
        bail!("realtime_wait_s must be a non-negative number of seconds, got {}", c.realtime_wait_s);
    }
    // The same check the world applies (it used to test the speeds only, not the gap or the workspace).
    Ok(c.actuator.check()?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn regression_the_actuator_node_refuses_an_empty_workspace_as_the_sim_does() {
        let mut c = ActuatorNodeConfig::with_actuator(sim_core::world::default_actuator());
        assert!(check(&c).is_ok());
        c.actuator.workspace_min[1] = 0.3; // above workspace_max[1] = 0.2
        let e = check(&c).unwrap_err().to_string();
        assert!(e.contains("workspace axis 1"), "{e}");
        let mut c = ActuatorNodeConfig::with_actuator(sim_core::world::default_actuator());
        c.actuator.gap_m = f64::NAN;
        assert!(check(&c).unwrap_err().to_string().contains("gap_m"));
    }
}
