//! `policy_node`: closes the loop. Subscribes `/capsule/odom`, `/magnet/pose`, `/coverage` and
//! `/episode`, builds the observation exactly as the in-process environment does, and publishes one
//! `/magnet/cmd_vel` per control step from a checkpoint (`magscan_policy::load_policy`) or a
//! scripted baseline (`random`, `lawnmower`). [`run`] is the node behind a [`PolicyIo`]; [`dds`] is
//! the ROS 2 transport.
#![warn(missing_docs)]

pub mod core;
pub mod dds;

use std::time::Duration;

use magscan_ros::ClockMode;
use serde::{Deserialize, Serialize};
use sim_core::baselines::Policy;

pub use crate::core::{action_to_command, CapsuleObs, Command, Input, ObserveFn, PolicyCore};

/// The node's name.
pub const NODE_NAME: &str = "policy_node";

/// Parameters (`--ros-args -p policy:=nodes/policy/trained/ppo/policy.safetensors ...`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PolicyNodeConfig {
    /// A checkpoint file, or `random` / `lawnmower`.
    pub policy: String,
    /// `realtime` or `lockstep` (lock-step waits for the magnet pose of the same step).
    pub mode: ClockMode,
    /// Observation set for the scripted baselines (`paper` or `extended`; a checkpoint carries its own).
    pub obs_set: String,
    /// The actuator's speed limit, m/s: action ±1 maps to ±this (the environment's mapping).
    pub max_speed_mps: f64,
}

impl Default for PolicyNodeConfig {
    fn default() -> Self {
        PolicyNodeConfig {
            policy: "lawnmower".to_string(),
            mode: ClockMode::Realtime,
            obs_set: "paper".to_string(),
            max_speed_mps: sim_core::world::default_actuator().max_speed_mps,
        }
    }
}

/// The transport.
pub trait PolicyIo {
    /// The next input within `timeout`; `Err(())` to stop.
    #[allow(clippy::result_unit_err)]
    fn recv(&mut self, timeout: Duration) -> Result<Option<Input>, ()>;
    /// True once a command would reach a subscriber (so no command is lost to discovery).
    fn command_ready(&mut self) -> bool {
        true
    }
    /// Publishes a command (m/s).
    fn publish(&mut self, cmd: &Command);
}

/// Runs until the transport says stop; returns the number of commands published.
pub fn run(mut core: PolicyCore, io: &mut impl PolicyIo) -> u64 {
    let mut held: Vec<Input> = Vec::new();
    while let Ok(next) = io.recv(Duration::from_millis(50)) {
        let Some(input) = next else { continue };
        if !io.command_ready() {
            // Keep inputs until the command writer is matched; acting now would lose the command.
            held.push(input);
            continue;
        }
        for i in held.drain(..).chain(std::iter::once(input)) {
            if let Some(cmd) = core.handle(i) {
                io.publish(&cmd);
            }
        }
    }
    core.commands
}

/// The policy named by `spec` and the name of its observation set.
pub fn make_policy(spec: &str, obs_set: &str) -> Result<(Box<dyn Policy>, String), String> {
    match spec {
        // TODO(baselines): sim_core::baselines::{RandomPolicy, Lawnmower} once they land.
        "random" | "lawnmower" => Err(format!("policy `{spec}`: sim_core's baselines are not available yet")),
        s if s.starts_with("constant:") => Ok((Box::new(ConstantPolicy::parse(s)?), obs_set.to_string())),
        path => {
            let p = magscan_policy::load_policy(path).map_err(|e| format!("{e:#}"))?;
            let obs = p.obs_set().to_string();
            Ok((Box::new(p), obs))
        }
    }
}

/// The environment's observation function for `obs_set`.
pub fn observer(obs_set: &str) -> Result<ObserveFn, String> {
    match obs_set {
        "paper" => Ok(Box::new(|c: &CapsuleObs, magnet: &sim_core::Vec3, _cov: f64, _k: u64| {
            // TODO(env): replace with sim_core::env::observe once it lands.
            let q = c.orientation.quaternion();
            [c.position.x, c.position.y, c.position.z, q.i, q.j, q.k, q.w, c.linvel.x, c.linvel.y, c.linvel.z, magnet.x, magnet.y, magnet.z]
                .iter()
                .map(|v| *v as f32)
                .collect()
        })),
        other => Err(format!("unknown observation set `{other}` (paper or extended)")),
    }
}

/// `constant:AX,AY`: the same action every step (for demos and tests).
#[derive(Clone, Debug, PartialEq)]
pub struct ConstantPolicy(pub Vec<f32>);

impl ConstantPolicy {
    /// Parses `constant:AX,AY`.
    pub fn parse(spec: &str) -> Result<ConstantPolicy, String> {
        let body = spec.strip_prefix("constant:").unwrap_or(spec);
        let a: Result<Vec<f32>, _> = body.split(',').map(|v| v.trim().parse::<f32>()).collect();
        match a {
            Ok(a) if a.len() == 2 => Ok(ConstantPolicy(a)),
            _ => Err(format!("policy `{spec}`: expected constant:AX,AY with two numbers")),
        }
    }
}

impl Policy for ConstantPolicy {
    fn act(&mut self, _obs: &[f32]) -> Vec<f32> {
        self.0.clone()
    }
    fn name(&self) -> String {
        "constant".to_string()
    }
}
