//! `magnet_actuator_node`: `/magnet/cmd_vel` (geometry_msgs/Twist, linear.x/y in m/s) and
//! `/capsule/odom` in, `/magnet/pose` (geometry_msgs/PoseStamped) out, through the same actuator
//! model as the in-process environment. [`run`] is the whole node behind an [`ActuatorIo`], so tests
//! drive it without DDS; [`dds`] is the ROS 2 transport.
#![warn(missing_docs)]

pub mod core;
pub mod dds;

use std::time::Duration;

pub use crate::core::{ActuatorCore, ActuatorNodeConfig, Input, Output, Stats};

/// The node's name.
pub const NODE_NAME: &str = "magnet_actuator_node";

/// The transport: inputs in, outputs out.
pub trait ActuatorIo {
    /// The next input; `Ok(None)` when nothing arrived within `timeout`; [`magscan_ros::Stopped`] to stop the node.
    fn recv(&mut self, timeout: Duration) -> Result<Option<Input>, magscan_ros::Stopped>;
    /// Publishes a pose or logs a warning.
    fn emit(&mut self, output: &Output);
}

/// Runs the node until the transport says stop; returns the counters.
pub fn run(config: ActuatorNodeConfig, io: &mut impl ActuatorIo) -> Stats {
    let mut core = ActuatorCore::new(config);
    while let Ok(next) = io.recv(Duration::from_millis(50)) {
        if let Some(input) = next {
            for o in core.handle(input) {
                io.emit(&o);
            }
        }
    }
    core.stats()
}

/// The environment's actuator limits (so the node and `CapsuleEnv` share one default).
pub fn default_config() -> ActuatorNodeConfig {
    ActuatorNodeConfig::with_actuator(sim_core::world::default_actuator())
}
