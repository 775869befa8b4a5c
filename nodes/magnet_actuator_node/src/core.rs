//! The actuator node's logic without DDS: a state machine fed with commands, odometry, clock ticks
//! and episode starts, producing magnet poses. All limits live in [`sim_core::actuator::Actuator`].
//!
//! Timing contract (one `Actuator::advance` per 0.1 s control step, driven by the sim's odometry):
//! * An episode starts with `/magnet/initial_pose` (sim → actuator, transient local): where the
//!   world placed the magnet at step k0. The actuator starts there (bit-identical to the in-process
//!   environment, which starts its actuator at `World::magnet_position()`) and publishes `pose_k0`.
//! * Lock-step: `cmd_k` (the k-th command since the episode started) is paired with `odom_k`;
//!   each pair advances the actuator once with the capsule z of `odom_k` and publishes `pose_{k+1}`.
//! * Real time: after `odom_k`, the actuator advances for step k as soon as a command arrives, or
//!   when the clock passes `t_k + realtime_wait_s`, whichever is first, using the newest command
//!   unless it is older than `cmd_timeout_s` (then the magnet is commanded to stop). A command that
//!   overtakes its odometry (the policy answered `odom_k` before this node's copy of it arrived:
//!   another command arrived after step k-1 was released by its own command) releases step k as
//!   soon as `odom_k` arrives, instead of waiting for the deadline.
//! * A NaN/inf command is rejected (counted, logged); the actuator decelerates to a stop instead.

use std::collections::VecDeque;

use magscan_ros::ClockMode;
use serde::{Deserialize, Serialize};
use sim_core::actuator::{Actuator, ActuatorConfig};
use sim_core::Vec3;

/// The node's parameters (`--ros-args -p name:=value`, nested as `actuator.max_speed_mps`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ActuatorNodeConfig {
    /// `realtime` or `lockstep` (must match the sim's).
    pub mode: ClockMode,
    /// Stop the magnet when no command has arrived for this long, s of sim time (default 0.2).
    pub cmd_timeout_s: f64,
    /// Real time only: how long after `odom_k` to wait for a fresh command before advancing, s of
    /// sim time (default half a control step).
    pub realtime_wait_s: f64,
    /// Frame of the published pose.
    pub frame_id: String,
    /// Limits and height regulation: the same struct (and defaults) the in-process environment uses.
    pub actuator: ActuatorConfig,
}

impl ActuatorNodeConfig {
    /// Defaults: real time, 200 ms watchdog, the environment's actuator limits.
    pub fn with_actuator(actuator: ActuatorConfig) -> Self {
        ActuatorNodeConfig {
            mode: ClockMode::Realtime,
            cmd_timeout_s: 0.2,
            realtime_wait_s: 0.05,
            frame_id: "world".to_string(),
            actuator,
        }
    }
}

/// What the node receives.
#[derive(Clone, Debug, PartialEq)]
pub enum Input {
    /// `/magnet/cmd_vel` linear.x, linear.y, m/s.
    Cmd([f64; 2]),
    /// `/capsule/odom` at control step `step`.
    Odom {
        /// Control-step index from the stamp.
        step: u64,
        /// Capsule centre, m.
        capsule_position: Vec3,
    },
    /// `/clock`, s.
    Clock(f64),
    /// `/magnet/initial_pose`: an episode starts at control step `step` with the magnet at `magnet_position`.
    EpisodeStart {
        /// Control step of the episode start.
        step: u64,
        /// Where the world placed the magnet, m.
        magnet_position: Vec3,
    },
}

/// What the node publishes or logs.
#[derive(Clone, Debug, PartialEq)]
pub enum Output {
    /// `/magnet/pose` for control step `step` (stamp = step time).
    Pose {
        /// Control-step index.
        step: u64,
        /// Magnet centre, m.
        position: Vec3,
    },
    /// A warning for rosout.
    Warn(String),
}

/// Counters for tests and the shutdown summary.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Stats {
    /// Commands received.
    pub commands: u64,
    /// Commands rejected as NaN/inf.
    pub rejected: u64,
    /// Steps advanced with a stop because the command stream was stale.
    pub timeouts: u64,
    /// Poses published.
    pub poses: u64,
}

/// The actuator node's state machine.
#[derive(Debug)]
pub struct ActuatorCore {
    config: ActuatorNodeConfig,
    actuator: Option<Actuator>,
    episode_start: Option<u64>,
    /// Step whose pose is the actuator's current state (pose_{step} was published).
    step: u64,
    now_s: f64,
    latest_cmd: Option<([f64; 2], f64)>,
    /// Lock-step: commands waiting for their odometry.
    cmds: VecDeque<[f64; 2]>,
    /// Odometry (step, capsule z) waiting for a command (lock-step) or for the deadline (real time).
    odoms: VecDeque<(u64, f64)>,
    /// Real time: a command arrived since the last advance.
    unused_cmd: bool,
    /// Real time: the last advance was released by a fresh command (not by the deadline).
    last_by_cmd: bool,
    stale_reported: bool,
    stats: Stats,
}

impl ActuatorCore {
    /// A core that has not placed the magnet yet.
    pub fn new(config: ActuatorNodeConfig) -> Self {
        ActuatorCore {
            config,
            actuator: None,
            episode_start: None,
            step: 0,
            now_s: 0.0,
            latest_cmd: None,
            cmds: VecDeque::new(),
            odoms: VecDeque::new(),
            unused_cmd: false,
            last_by_cmd: false,
            stale_reported: false,
            stats: Stats::default(),
        }
    }

    /// Counters so far.
    pub fn stats(&self) -> Stats {
        self.stats
    }

    /// The config.
    pub fn config(&self) -> &ActuatorNodeConfig {
        &self.config
    }

    /// Handles one input; returns what to publish, in order.
    pub fn handle(&mut self, input: Input) -> Vec<Output> {
        let mut out = Vec::new();
        match input {
            Input::EpisodeStart { step, magnet_position } => {
                if self.actuator.is_some() && self.episode_start == Some(step) {
                    return out; // the same start again (a transient-local replay)
                }
                let a = Actuator::new(self.config.actuator.clone(), magnet_position);
                self.episode_start = Some(step);
                self.step = step;
                self.stats.poses += 1;
                out.push(Output::Pose { step, position: a.state.position });
                self.actuator = Some(a);
                self.cmds.clear();
                self.odoms.retain(|(k, _)| *k >= step);
                self.latest_cmd = None;
                self.last_by_cmd = false;
                self.pump(&mut out);
            }
            Input::Clock(t) => {
                self.now_s = self.now_s.max(t);
                self.realtime_deadline(&mut out);
            }
            Input::Cmd(cmd) => {
                self.stats.commands += 1;
                let cmd = if cmd.iter().all(|c| c.is_finite()) {
                    cmd
                } else {
                    self.stats.rejected += 1;
                    out.push(Output::Warn(format!(
                        "rejected non-finite command ({}, {}) m/s (#{}); stopping the magnet",
                        cmd[0], cmd[1], self.stats.rejected
                    )));
                    [f64::NAN, f64::NAN]
                };
                match self.config.mode {
                    ClockMode::Lockstep => {
                        self.cmds.push_back(cmd);
                        self.pair_lockstep(&mut out);
                    }
                    ClockMode::Realtime => {
                        self.latest_cmd = Some((cmd, self.now_s));
                        self.stale_reported = false;
                        self.unused_cmd = true;
                        // A fresh command releases the pending step at once.
                        if self.actuator.is_some() {
                            if let Some((k, z)) = self.odoms.pop_front() {
                                self.advance(k, cmd, z, &mut out);
                                self.last_by_cmd = true;
                            }
                        }
                    }
                }
            }
            Input::Odom { step, capsule_position } => {
                self.now_s = self.now_s.max(step as f64 * magscan_ros::stamp::CONTROL_DT_S);
                if (self.actuator.is_some() && step < self.step) || self.odoms.iter().any(|(k, _)| *k == step) {
                    // A republished state (the sim is still waiting, e.g. for a late joiner): answer
                    // with the newest pose again so nobody stalls on a sample lost to discovery.
                    if let Some(a) = &self.actuator {
                        out.push(Output::Pose { step: self.step, position: a.state.position });
                    }
                    return out;
                }
                if self.config.mode == ClockMode::Realtime && self.actuator.is_some() {
                    // A step still pending is late: advance it now with what we have.
                    while let Some((k, z)) = self.odoms.pop_front() {
                        let cmd = self.current_cmd(&mut out);
                        self.advance(k, cmd, z, &mut out);
                        self.last_by_cmd = false;
                    }
                    if self.unused_cmd && self.last_by_cmd {
                        // This step's command overtook its odometry: release the step now.
                        let cmd = self.current_cmd(&mut out);
                        self.advance(step, cmd, capsule_position.z, &mut out);
                        return out;
                    }
                }
                self.odoms.push_back((step, capsule_position.z));
                self.pump(&mut out);
            }
        }
        out
    }

    /// Advances every step that is ready.
    fn pump(&mut self, out: &mut Vec<Output>) {
        match self.config.mode {
            ClockMode::Lockstep => self.pair_lockstep(out),
            ClockMode::Realtime => self.realtime_deadline(out),
        }
    }

    fn pair_lockstep(&mut self, out: &mut Vec<Output>) {
        if self.actuator.is_none() {
            return;
        }
        while !self.cmds.is_empty() && !self.odoms.is_empty() {
            let cmd = self.cmds.pop_front().unwrap_or([0.0, 0.0]);
            let (k, z) = self.odoms.pop_front().unwrap_or((self.step, 0.0));
            self.advance(k, cmd, z, out);
        }
    }

    fn realtime_deadline(&mut self, out: &mut Vec<Output>) {
        if self.config.mode != ClockMode::Realtime || self.actuator.is_none() {
            return;
        }
        while let Some(&(k, z)) = self.odoms.front() {
            let t_k = k as f64 * magscan_ros::stamp::CONTROL_DT_S;
            if self.now_s + 1e-12 < t_k + self.config.realtime_wait_s {
                break;
            }
            self.odoms.pop_front();
            let cmd = self.current_cmd(out);
            self.advance(k, cmd, z, out);
            self.last_by_cmd = false;
        }
    }

    /// The newest command, or a stop when the stream is stale.
    fn current_cmd(&mut self, out: &mut Vec<Output>) -> [f64; 2] {
        match self.latest_cmd {
            Some((c, at)) if self.now_s - at <= self.config.cmd_timeout_s + 1e-9 => c,
            last => {
                self.stats.timeouts += 1;
                if last.is_some() && !self.stale_reported {
                    self.stale_reported = true;
                    out.push(Output::Warn(format!(
                        "no command for more than {} s of sim time; stopping the magnet",
                        self.config.cmd_timeout_s
                    )));
                }
                [0.0, 0.0]
            }
        }
    }

    fn advance(&mut self, k: u64, cmd: [f64; 2], capsule_z: f64, out: &mut Vec<Output>) {
        let Some(a) = self.actuator.as_mut() else { return };
        // A non-finite command makes `advance` decelerate to a stop; it was already counted.
        let _ = a.advance(cmd, capsule_z, magscan_ros::stamp::CONTROL_DT_S);
        self.unused_cmd = false;
        self.step = k + 1;
        self.stats.poses += 1;
        out.push(Output::Pose { step: k + 1, position: a.state.position });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sim_core::actuator::HeightMode;

    fn start(core: &mut ActuatorCore, z: f64) -> Vec<Output> {
        core.handle(Input::EpisodeStart { step: 0, magnet_position: Vec3::new(0.01, -0.02, z + 0.08) })
    }

    fn limits() -> ActuatorConfig {
        ActuatorConfig {
            max_speed_mps: 0.02,
            max_accel_mps2: 0.1,
            height_mode: HeightMode::Gap,
            gap_m: 0.08,
            fixed_z_m: 0.1,
            max_vertical_speed_mps: 0.02,
            lift_gain_s: 0.0,
            lift_deadband_mps: 0.0,
            workspace_min: [-0.1, -0.1, -0.1],
            workspace_max: [0.1, 0.1, 0.2],
        }
    }

    fn config(mode: ClockMode) -> ActuatorNodeConfig {
        ActuatorNodeConfig { mode, ..ActuatorNodeConfig::with_actuator(limits()) }
    }

    fn poses(out: &[Output]) -> Vec<(u64, Vec3)> {
        out.iter()
            .filter_map(|o| match o {
                Output::Pose { step, position } => Some((*step, *position)),
                _ => None,
            })
            .collect()
    }

    fn odom(step: u64, z: f64) -> Input {
        Input::Odom { step, capsule_position: Vec3::new(0.01, -0.02, z) }
    }

    #[test]
    fn lockstep_matches_the_actuator_model_exactly_whatever_the_arrival_order() {
        let cmds: Vec<[f64; 2]> = (0..40).map(|k| [0.03 * (k as f64 * 0.3).sin(), -0.01 * k as f64 / 40.0]).collect();
        let zs: Vec<f64> = (0..41).map(|k| 0.01 * (k as f64 * 0.1).cos()).collect();
        // Reference: the model driven directly, as CapsuleEnv does.
        let mut reference = Actuator::new(limits(), Vec3::new(0.01, -0.02, zs[0] + 0.08));
        let mut expected = vec![(0, reference.state.position)];
        for k in 0..40 {
            reference.advance(cmds[k], zs[k], 0.1).unwrap();
            expected.push((k as u64 + 1, reference.state.position));
        }
        // Odometry first, then the command (the usual order).
        let mut core = ActuatorCore::new(config(ClockMode::Lockstep));
        let mut got = poses(&start(&mut core, zs[0]));
        for k in 0..40 {
            got.extend(poses(&core.handle(odom(k as u64, zs[k]))));
            got.extend(poses(&core.handle(Input::Cmd(cmds[k]))));
        }
        assert_eq!(got, expected);
        // Command overtaking its odometry (different writers): the same poses.
        let mut core = ActuatorCore::new(config(ClockMode::Lockstep));
        // ... and odometry before the episode start.
        let mut got = poses(&core.handle(odom(0, zs[0])));
        got.extend(poses(&start(&mut core, zs[0])));
        got.extend(poses(&core.handle(Input::Cmd(cmds[0]))));
        for k in 1..40 {
            got.extend(poses(&core.handle(Input::Cmd(cmds[k]))));
            got.extend(poses(&core.handle(odom(k as u64, zs[k]))));
        }
        assert_eq!(got, expected);
    }

    #[test]
    fn nan_and_inf_commands_are_rejected_counted_and_stop_the_magnet() {
        let mut core = ActuatorCore::new(config(ClockMode::Lockstep));
        start(&mut core, 0.0);
        core.handle(odom(0, 0.0));
        for k in 0..10 {
            core.handle(Input::Cmd([0.02, 0.0]));
            core.handle(odom(k + 1, 0.0));
        }
        let moving = core.actuator.as_ref().unwrap().state.velocity.x;
        assert!(moving > 0.019, "{moving}");
        let out = core.handle(Input::Cmd([f64::NAN, 0.0]));
        assert!(out.iter().any(|o| matches!(o, Output::Warn(w) if w.contains("non-finite"))));
        let mut last = poses(&out)[0].1;
        assert!(last.iter().all(|c| c.is_finite()));
        for k in 11..20 {
            core.handle(odom(k, 0.0));
            let out = core.handle(Input::Cmd([f64::INFINITY, f64::NEG_INFINITY]));
            last = poses(&out)[0].1;
            assert!(last.iter().all(|c| c.is_finite()));
        }
        assert_eq!(core.stats().rejected, 10);
        // Decelerated within the acceleration limit to a standstill (0.02 m/s at 0.1 m/s² takes 0.2 s).
        assert_eq!(core.actuator.as_ref().unwrap().state.velocity.x, 0.0);
        assert!(last.x < 0.1);
    }

    #[test]
    fn commands_are_clamped_and_the_workspace_is_never_left() {
        let mut core = ActuatorCore::new(config(ClockMode::Lockstep));
        start(&mut core, 0.0);
        core.handle(odom(0, 0.0));
        for k in 0..200 {
            let out = core.handle(Input::Cmd([5.0, -5.0]));
            let (_, p) = poses(&out)[0];
            let v = core.actuator.as_ref().unwrap().state.velocity;
            assert!((v.x * v.x + v.y * v.y).sqrt() <= 0.02 + 1e-12);
            assert!(p.x <= 0.1 && p.y >= -0.1 && p.z <= 0.2);
            core.handle(odom(k + 1, 0.0));
        }
        let p = core.actuator.as_ref().unwrap().state.position;
        assert_eq!((p.x, p.y), (0.1, -0.1));
    }

    #[test]
    fn realtime_advances_on_a_fresh_command_or_at_the_deadline() {
        let mut core = ActuatorCore::new(config(ClockMode::Realtime));
        // odom_0 places the magnet (pose_0) and waits for a command.
        assert_eq!(poses(&start(&mut core, 0.0)).len(), 1);
        assert!(poses(&core.handle(odom(0, 0.0))).is_empty());
        assert!(poses(&core.handle(Input::Clock(0.02))).is_empty());
        let out = core.handle(Input::Cmd([0.01, 0.0]));
        assert_eq!(poses(&out)[0].0, 1);
        // No command during step 1: the deadline (t_1 + 0.05 s) releases it with the newest command.
        core.handle(odom(1, 0.0));
        assert!(poses(&core.handle(Input::Clock(0.14))).is_empty());
        let out = core.handle(Input::Clock(0.15));
        assert_eq!(poses(&out)[0].0, 2);
        assert!(core.actuator.as_ref().unwrap().state.velocity.x > 0.0);
    }

    #[test]
    fn realtime_a_command_overtaking_its_odometry_releases_the_step_on_arrival() {
        let mut core = ActuatorCore::new(config(ClockMode::Realtime));
        start(&mut core, 0.0);
        core.handle(odom(0, 0.0));
        assert_eq!(poses(&core.handle(Input::Cmd([0.01, 0.0])))[0].0, 1, "step 0 released by its command");
        // cmd_1 arrives before this node's copy of odom_1: step 1 goes at once, with cmd_1.
        assert!(poses(&core.handle(Input::Cmd([0.02, 0.0]))).is_empty());
        let out = core.handle(odom(1, 0.0));
        assert_eq!(poses(&out)[0].0, 2);
        assert_eq!(core.actuator.as_ref().unwrap().state.velocity.x, 0.02);
        // A step released by the deadline: a command after it is late (for that step), so the next
        // step waits for its own command as usual.
        core.handle(odom(2, 0.0));
        assert_eq!(poses(&core.handle(Input::Clock(0.25)))[0].0, 3);
        core.handle(Input::Cmd([0.0, 0.0]));
        assert!(poses(&core.handle(odom(3, 0.0))).is_empty(), "waits for cmd_3 or the deadline");
        assert_eq!(poses(&core.handle(Input::Cmd([0.01, 0.0])))[0].0, 4);
    }

    #[test]
    fn realtime_watchdog_stops_the_magnet_after_the_timeout() {
        let mut core = ActuatorCore::new(config(ClockMode::Realtime));
        start(&mut core, 0.0);
        core.handle(odom(0, 0.0));
        core.handle(Input::Cmd([0.02, 0.0]));
        let mut warned = false;
        let mut speeds = Vec::new();
        for k in 1..12u64 {
            let t = k as f64 * 0.1;
            core.handle(Input::Clock(t));
            core.handle(odom(k, 0.0));
            let out = core.handle(Input::Clock(t + 0.05));
            warned |= out.iter().any(|o| matches!(o, Output::Warn(w) if w.contains("no command")));
            speeds.push(core.actuator.as_ref().unwrap().state.velocity.x);
        }
        assert!(warned);
        // The command (t = 0) still drives the step released at 0.15 s; from 0.25 s on it is older
        // than 0.2 s and the magnet decelerates to rest.
        assert_eq!(speeds[0], 0.02);
        assert!(speeds[1] < speeds[0]);
        assert_eq!(*speeds.last().unwrap(), 0.0);
        assert!(core.stats().timeouts >= 5);
    }

    #[test]
    fn episode_start_places_the_magnet_again() {
        let mut core = ActuatorCore::new(config(ClockMode::Lockstep));
        start(&mut core, 0.0);
        start(&mut core, 0.0);
        core.handle(odom(0, 0.0));
        core.handle(Input::Cmd([0.02, 0.0]));
        core.handle(Input::Cmd([0.02, 0.0])); // queued: its odometry never comes in this episode
        let out = core.handle(Input::EpisodeStart { step: 1500, magnet_position: Vec3::new(0.01, -0.02, 0.09) });
        assert_eq!(poses(&out), vec![(1500, Vec3::new(0.01, -0.02, 0.09))]);
        // A replay of the same start (transient local) changes nothing.
        assert!(core.handle(Input::EpisodeStart { step: 1500, magnet_position: Vec3::zeros() }).is_empty());
        let out = core.handle(odom(1500, 0.01));
        assert!(poses(&out).is_empty(), "the old episode's command must not be used");
        let out = core.handle(Input::Cmd([0.0, 0.0]));
        assert_eq!(poses(&out)[0].0, 1501);
    }

    #[test]
    fn a_republished_state_is_answered_with_the_newest_pose_again() {
        let mut core = ActuatorCore::new(config(ClockMode::Lockstep));
        start(&mut core, 0.0);
        core.handle(odom(0, 0.0));
        // Waiting for cmd_0: a repeat of odom_0 gets pose_0 again.
        assert_eq!(poses(&core.handle(odom(0, 0.0)))[0].0, 0);
        let p1 = poses(&core.handle(Input::Cmd([0.01, 0.0])))[0];
        // Advanced to pose_1 but the sim repeats odom_0 (it did not get pose_1): pose_1 again, no advance.
        assert_eq!(poses(&core.handle(odom(0, 0.0))), vec![p1]);
        assert_eq!(core.stats().poses, 2);
    }
}
