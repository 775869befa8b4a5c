//! The policy node's logic without DDS: collects odometry, magnet pose and coverage per control step,
//! builds the observation exactly as the environment does, and emits one command per step.

use magscan_ros::ClockMode;
use sim_core::baselines::Policy;
use sim_core::{UnitQuaternion, Vec3};

/// The capsule's state at a step, from `/capsule/odom` (world-frame velocities).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CapsuleObs {
    /// Control step.
    pub step: u64,
    /// Position, m.
    pub position: Vec3,
    /// Orientation.
    pub orientation: UnitQuaternion<f64>,
    /// Linear velocity (world), m/s.
    pub linvel: Vec3,
    /// Angular velocity (world), rad/s.
    pub angvel: Vec3,
    /// Linear velocity in the capsule frame, m/s, exactly as `/capsule/odom` carried it (the
    /// environment's `body_velocity`, so the observation needs no second rotation).
    pub body_linvel: Vec3,
}

/// What the node receives.
#[derive(Clone, Debug, PartialEq)]
pub enum Input {
    /// `/capsule/odom`.
    Odom(CapsuleObs),
    /// `/magnet/pose` at `step`.
    MagnetPose {
        /// Control step.
        step: u64,
        /// Magnet centre, m.
        position: Vec3,
    },
    /// `/coverage` at `step` (percent so far).
    Coverage {
        /// Control step.
        step: u64,
        /// Percent seen.
        percent: f64,
    },
    /// `/episode` start at `step` with `seed`.
    EpisodeStart {
        /// Control step of the start.
        step: u64,
        /// Seed of the world reset.
        seed: u64,
    },
}

/// Builds the observation from the step's inputs (the environment's own function).
pub type ObserveFn = Box<dyn Fn(&CapsuleObs, &Vec3, f64, u64) -> Vec<f32> + Send>;

/// One step's command: (step, cmd m/s).
pub type Command = (u64, [f64; 2]);

/// The policy node's state machine.
pub struct PolicyCore {
    mode: ClockMode,
    policy: Box<dyn Policy>,
    observe: ObserveFn,
    max_speed_mps: f64,
    /// The running episode's first step, once `/episode` announced it (the policy acts only then:
    /// its `reset(seed)` and the observation's episode time need it).
    episode_start: Option<u64>,
    odom: Option<CapsuleObs>,
    magnet: Option<(u64, Vec3)>,
    coverage_pct: f64,
    last_acted: Option<u64>,
    /// Commands issued.
    pub commands: u64,
}

impl PolicyCore {
    /// A core around `policy`; `observe` turns the inputs into the observation vector.
    pub fn new(mode: ClockMode, policy: Box<dyn Policy>, observe: ObserveFn, max_speed_mps: f64) -> Self {
        PolicyCore {
            mode,
            policy,
            observe,
            max_speed_mps,
            episode_start: None,
            odom: None,
            magnet: None,
            coverage_pct: 0.0,
            last_acted: None,
            commands: 0,
        }
    }

    /// Handles one input; returns the command to publish, if this input completed a step.
    pub fn handle(&mut self, input: Input) -> Option<Command> {
        match input {
            Input::EpisodeStart { step, seed } => {
                if self.episode_start != Some(step) || self.last_acted.is_none() {
                    self.episode_start = Some(step);
                    // As `run_episode` does after `env.reset(seed)`: a sampling policy reseeds here.
                    self.policy.reset(seed);
                    if self.last_acted.is_some_and(|k| k >= step) {
                        self.last_acted = None;
                    }
                }
            }
            Input::Odom(o) => {
                if self.odom.is_none_or(|p| o.step > p.step) {
                    self.odom = Some(o);
                }
            }
            Input::MagnetPose { step, position } => {
                if self.magnet.is_none_or(|(s, _)| step >= s) {
                    self.magnet = Some((step, position));
                }
            }
            Input::Coverage { percent, .. } => self.coverage_pct = percent,
        }
        self.try_act()
    }

    fn try_act(&mut self) -> Option<Command> {
        let odom = self.odom?;
        let (pose_step, magnet) = self.magnet?;
        let episode_start = self.episode_start?;
        if self.last_acted.is_some_and(|k| odom.step <= k) || odom.step < episode_start {
            return None; // already acted on this step (a republished state)
        }
        let ready = match self.mode {
            ClockMode::Lockstep => pose_step == odom.step,
            ClockMode::Realtime => true,
        };
        if !ready {
            return None;
        }
        let obs = (self.observe)(&odom, &magnet, self.coverage_pct, odom.step - episode_start);
        let action = self.policy.act(&obs);
        self.last_acted = Some(odom.step);
        self.commands += 1;
        Some((odom.step, action_to_command(&action, self.max_speed_mps)))
    }
}

/// Action in [-1, 1]² → horizontal velocity command, m/s (the environment's mapping: clamp, then
/// scale by the actuator's speed limit). A non-finite action becomes a stop.
pub fn action_to_command(action: &[f32], max_speed_mps: f64) -> [f64; 2] {
    // Same expression as `CapsuleEnv::action_to_velocity`.
    let c = |i: usize| {
        let x = action.get(i).copied().unwrap_or(0.0) as f64;
        if x.is_finite() { x.clamp(-1.0, 1.0) * max_speed_mps } else { 0.0 }
    };
    [c(0), c(1)]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Acts obs[0] and 2 (clamped to 1) and records the seeds it was reset with.
    struct Echo(std::sync::Arc<std::sync::Mutex<Vec<u64>>>);
    impl Policy for Echo {
        fn reset(&mut self, seed: u64) {
            self.0.lock().unwrap().push(seed);
        }
        fn act(&mut self, obs: &[f32]) -> Vec<f32> {
            vec![obs[0], 2.0]
        }
        fn name(&self) -> String {
            "echo".into()
        }
    }

    fn bare_core(mode: ClockMode) -> (PolicyCore, std::sync::Arc<std::sync::Mutex<Vec<u64>>>) {
        let observe: ObserveFn = Box::new(|c: &CapsuleObs, _m: &Vec3, _cov: f64, _k: u64| vec![c.step as f32 / 10.0]);
        let seeds = std::sync::Arc::new(std::sync::Mutex::new(Vec::new()));
        (PolicyCore::new(mode, Box::new(Echo(seeds.clone())), observe, 0.05), seeds)
    }

    /// A core whose episode (step 0, seed 0) has started.
    fn core(mode: ClockMode) -> PolicyCore {
        let (mut c, _) = bare_core(mode);
        assert_eq!(c.handle(Input::EpisodeStart { step: 0, seed: 0 }), None);
        c
    }

    #[test]
    fn it_acts_only_once_the_episode_started_and_resets_the_policy_with_its_seed() {
        let (mut c, seeds) = bare_core(ClockMode::Lockstep);
        // The state of step 0 overtook /episode (late joiner, transient local): wait for the start.
        assert_eq!(c.handle(odom(0)), None);
        assert_eq!(c.handle(pose(0)), None);
        assert_eq!(c.handle(Input::EpisodeStart { step: 0, seed: 42 }), Some((0, [0.0, 0.05])));
        assert_eq!(*seeds.lock().unwrap(), vec![42]);
        // The next episode starts where the last one ended (step 30), with its own seed.
        assert_eq!(c.handle(Input::EpisodeStart { step: 30, seed: 43 }), None);
        assert_eq!(*seeds.lock().unwrap(), vec![42, 43]);
        assert_eq!(c.handle(odom(30)), None);
        assert_eq!(c.handle(pose(30)), Some((30, [0.05, 0.05])));
    }

    fn odom(step: u64) -> Input {
        let z = Vec3::zeros();
        Input::Odom(CapsuleObs { step, position: z, orientation: UnitQuaternion::identity(), linvel: z, angvel: z, body_linvel: z })
    }

    fn pose(step: u64) -> Input {
        Input::MagnetPose { step, position: Vec3::zeros() }
    }

    #[test]
    fn lockstep_acts_once_per_step_when_odometry_and_pose_of_that_step_are_in() {
        let mut c = core(ClockMode::Lockstep);
        assert_eq!(c.handle(odom(0)), None);
        assert_eq!(c.handle(pose(0)), Some((0, [0.0, 0.05])));
        // Republished state (the sim waits for a late joiner): no second command.
        assert_eq!(c.handle(odom(0)), None);
        assert_eq!(c.handle(pose(0)), None);
        // Odometry of step 1 before its pose: wait for pose_1.
        assert_eq!(c.handle(odom(1)), None);
        let (k, cmd) = c.handle(pose(1)).unwrap();
        assert_eq!(k, 1);
        assert!((cmd[0] - 0.1f32 as f64 * 0.05).abs() < 1e-12, "action clamped to 1 → max speed: {cmd:?}");
        assert_eq!(c.commands, 2);
    }

    #[test]
    fn realtime_acts_on_each_new_odometry_with_the_newest_pose() {
        let mut c = core(ClockMode::Realtime);
        c.handle(pose(0));
        assert!(c.handle(odom(0)).is_some());
        assert!(c.handle(odom(1)).is_some(), "does not wait for pose_1");
        assert!(c.handle(odom(1)).is_none());
    }

    #[test]
    fn actions_map_like_the_environment() {
        assert_eq!(action_to_command(&[0.5, -2.0], 0.05), [0.025, -0.05]);
        assert_eq!(action_to_command(&[f32::NAN, f32::INFINITY], 0.05), [0.0, 0.0]);
        assert_eq!(action_to_command(&[], 0.05), [0.0, 0.0]);
    }
}
