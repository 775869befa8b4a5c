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
    /// `/coverage` at `step` (percent so far, `sim_core::coverage::percent` of its counts).
    Coverage {
        /// Control step.
        step: u64,
        /// Percent seen.
        percent: f64,
    },
    /// `/coverage/regions` at `step`: seen fraction per coarse region.
    Regions {
        /// Control step.
        step: u64,
        /// Seen fraction of each region (`sim_core::env::COARSE_MAP_CELLS` values).
        fractions: Vec<f32>,
    },
    /// `/episode` start at `step` with `seed`.
    EpisodeStart {
        /// Control step of the start.
        step: u64,
        /// Seed of the world reset.
        seed: u64,
    },
}

/// Everything the observation of one step is built from.
#[derive(Clone, Copy, Debug)]
pub struct StepInputs<'a> {
    /// The capsule's state.
    pub capsule: &'a CapsuleObs,
    /// The magnet's position, m.
    pub magnet: &'a Vec3,
    /// Coverage, percent.
    pub coverage_pct: f64,
    /// Seen fraction per coarse region (empty unless the observation needs it).
    pub regions: &'a [f32],
    /// Control steps since the episode started.
    pub episode_step: u64,
}

/// Builds the observation from the step's inputs (the environment's own function).
pub type ObserveFn = Box<dyn Fn(&StepInputs) -> Vec<f32> + Send>;

/// One step's command: (step, cmd m/s).
pub type Command = (u64, [f64; 2]);

/// The policy node's state machine.
pub struct PolicyCore {
    mode: ClockMode,
    policy: Box<dyn Policy>,
    observe: ObserveFn,
    /// The observation uses coverage and the region map (the `extended` set): lock-step waits for
    /// those of the step too.
    needs_coverage: bool,
    max_speed_mps: f64,
    /// The running episode (first step, seed), once `/episode` announced it (the policy acts only
    /// then: its `reset(seed)` and the observation's episode time need it).
    episode: Option<(u64, u64)>,
    odom: Option<CapsuleObs>,
    magnet: Option<(u64, Vec3)>,
    coverage: Option<(u64, f64)>,
    regions: Option<(u64, Vec<f32>)>,
    last_acted: Option<u64>,
    /// Commands issued.
    pub commands: u64,
}

impl PolicyCore {
    /// A core around `policy`; `observe` turns the inputs into the observation vector, which uses
    /// the coverage and the region map when `needs_coverage`.
    pub fn new(mode: ClockMode, policy: Box<dyn Policy>, observe: ObserveFn, needs_coverage: bool, max_speed_mps: f64) -> Self {
        PolicyCore {
            mode,
            policy,
            observe,
            needs_coverage,
            max_speed_mps,
            episode: None,
            odom: None,
            magnet: None,
            coverage: None,
            regions: None,
            last_acted: None,
            commands: 0,
        }
    }

    /// Acts with `policy` from the next step on (a live `ros2 param set action_mode`); within a running
    /// episode it is reset with the episode's seed, as a policy is at the episode's start.
    pub fn replace_policy(&mut self, mut policy: Box<dyn Policy>) {
        if let Some((_, seed)) = self.episode {
            policy.reset(seed);
        }
        self.policy = policy;
    }

    /// Handles one input; returns the command to publish, if this input completed a step.
    pub fn handle(&mut self, input: Input) -> Option<Command> {
        if self.is_from_an_earlier_episode(&input) {
            return None;
        }
        match input {
            Input::EpisodeStart { step, seed } => {
                if self.episode != Some((step, seed)) {
                    self.episode = Some((step, seed));
                    // As `run_episode` does after `env.reset(seed)`: a sampling policy reseeds here.
                    self.policy.reset(seed);
                    if self.last_acted.is_some_and(|k| k >= step) {
                        self.last_acted = None;
                    }
                    // Forget what belongs to earlier episodes (stamped before this start); keep what
                    // of this episode overtook its /episode message.
                    self.odom.take_if(|o| o.step < step);
                    self.magnet.take_if(|(s, _)| *s < step);
                    self.coverage.take_if(|(s, _)| *s < step);
                    self.regions.take_if(|(s, _)| *s < step);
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
            Input::Coverage { step, percent } => {
                if self.coverage.is_none_or(|(s, _)| step >= s) {
                    self.coverage = Some((step, percent));
                }
            }
            Input::Regions { step, fractions } => {
                if self.regions.as_ref().is_none_or(|(s, _)| step >= *s) {
                    self.regions = Some((step, fractions));
                }
            }
        }
        self.try_act()
    }

    /// A state, pose or coverage stamped before the running episode's start (a late or republished
    /// message of the last episode: the actuator's answer to its last command is stamped one step
    /// before the next start).
    fn is_from_an_earlier_episode(&self, input: &Input) -> bool {
        let step = match input {
            Input::EpisodeStart { .. } => return false,
            Input::Odom(o) => o.step,
            Input::MagnetPose { step, .. } | Input::Coverage { step, .. } | Input::Regions { step, .. } => *step,
        };
        self.episode.is_some_and(|(start, _)| step < start)
    }

    fn try_act(&mut self) -> Option<Command> {
        let odom = self.odom?;
        let (pose_step, magnet) = self.magnet?;
        let (episode_start, _) = self.episode?;
        if self.last_acted.is_some_and(|k| odom.step <= k) || odom.step < episode_start {
            return None; // already acted on this step (a republished state)
        }
        if self.mode == ClockMode::Lockstep && odom.step != episode_start && self.last_acted.is_some_and(|k| odom.step > k + 1) {
            // In lock-step an episode's states are consecutive; a gap means the next episode has
            // started and its /episode (the seed to reset with) has not arrived yet.
            return None;
        }
        let step_of = |s: Option<u64>| s == Some(odom.step);
        let ready = match self.mode {
            ClockMode::Lockstep => {
                pose_step == odom.step
                    && (!self.needs_coverage || (step_of(self.coverage.map(|c| c.0)) && step_of(self.regions.as_ref().map(|r| r.0))))
            }
            ClockMode::Realtime => !self.needs_coverage || (self.coverage.is_some() && self.regions.is_some()),
        };
        if !ready {
            return None;
        }
        let inputs = StepInputs {
            capsule: &odom,
            magnet: &magnet,
            coverage_pct: self.coverage.map_or(0.0, |c| c.1),
            regions: self.regions.as_ref().map_or(&[][..], |r| r.1.as_slice()),
            episode_step: odom.step - episode_start,
        };
        let obs = (self.observe)(&inputs);
        let action = self.policy.act(&obs);
        self.last_acted = Some(odom.step);
        self.commands += 1;
        Some((odom.step, sim_core::env::action_to_velocity(&action, self.max_speed_mps)))
    }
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
        let observe: ObserveFn = Box::new(|i: &StepInputs| vec![i.capsule.step as f32 / 10.0]);
        let seeds = std::sync::Arc::new(std::sync::Mutex::new(Vec::new()));
        (PolicyCore::new(mode, Box::new(Echo(seeds.clone())), observe, false, 0.05), seeds)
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
        // The state of step 0 overtook /episode (late joiner, transient local): act once the start
        // (and so the seed) is known, and only once.
        assert_eq!(c.handle(odom(0)), None);
        assert_eq!(c.handle(pose(0)), None);
        assert_eq!(c.handle(Input::EpisodeStart { step: 0, seed: 42 }), Some((0, [0.0, 0.05])));
        assert_eq!(*seeds.lock().unwrap(), vec![42]);
        assert_eq!(c.handle(odom(0)), None);
        assert_eq!(c.handle(pose(0)), None);
        // A replay of the same start changes nothing.
        assert_eq!(c.handle(Input::EpisodeStart { step: 0, seed: 42 }), None);
        assert_eq!(c.handle(odom(0)), None);
        assert_eq!(*seeds.lock().unwrap(), vec![42]);
        // The last state of the episode (step 1), then the next episode starting at 3 with its own
        // seed. The old episode's late messages (the actuator's answer to the last command, stamped
        // 2, a republished last state) are not used for the new episode.
        assert!(c.handle(odom(1)).is_none());
        assert!(c.handle(pose(1)).is_some());
        assert_eq!(c.handle(Input::EpisodeStart { step: 3, seed: 43 }), None);
        assert_eq!(*seeds.lock().unwrap(), vec![42, 43]);
        assert_eq!(c.handle(pose(2)), None);
        assert_eq!(c.handle(odom(1)), None);
        assert_eq!(c.handle(odom(3)), None);
        assert_eq!(c.handle(pose(2)), None);
        assert!(matches!(c.handle(pose(3)), Some((3, _))));
    }

    #[test]
    fn regression_a_state_that_overtakes_its_episode_start_waits_for_it() {
        let (mut c, seeds) = bare_core(ClockMode::Lockstep);
        c.handle(Input::EpisodeStart { step: 0, seed: 42 });
        assert!(c.handle(odom(0)).is_none());
        assert!(c.handle(pose(0)).is_some());
        assert!(c.handle(odom(1)).is_none());
        assert!(c.handle(pose(1)).is_some());
        // The episode ended at step 1; the next one starts at 3, and its first state and pose arrive
        // before its /episode: acting now would use the old episode's policy state and clock.
        assert_eq!(c.handle(odom(3)), None);
        assert_eq!(c.handle(pose(3)), None);
        assert_eq!(*seeds.lock().unwrap(), vec![42]);
        assert!(matches!(c.handle(Input::EpisodeStart { step: 3, seed: 43 }), Some((3, _))));
        assert_eq!(*seeds.lock().unwrap(), vec![42, 43]);
    }

    #[test]
    fn an_extended_observation_waits_in_lockstep_for_the_coverage_and_regions_of_the_step() {
        let observe: ObserveFn = Box::new(|i: &StepInputs| {
            let mut o = vec![i.coverage_pct as f32, i.episode_step as f32];
            o.extend_from_slice(i.regions);
            o
        });
        let seen = std::sync::Arc::new(std::sync::Mutex::new(Vec::new()));
        struct Record(std::sync::Arc<std::sync::Mutex<Vec<Vec<f32>>>>);
        impl Policy for Record {
            fn act(&mut self, obs: &[f32]) -> Vec<f32> {
                self.0.lock().unwrap().push(obs.to_vec());
                vec![0.0, 0.0]
            }
            fn name(&self) -> String {
                "record".into()
            }
        }
        let mut c = PolicyCore::new(ClockMode::Lockstep, Box::new(Record(seen.clone())), observe, true, 0.05);
        c.handle(Input::EpisodeStart { step: 10, seed: 1 });
        c.handle(Input::Coverage { step: 10, percent: 1.5 });
        c.handle(Input::Regions { step: 10, fractions: vec![0.25, 0.5] });
        assert!(c.handle(odom(10)).is_none());
        assert!(c.handle(pose(10)).is_some());
        // Step 11: odometry and pose first; the command waits for coverage and regions of step 11.
        assert!(c.handle(odom(11)).is_none());
        assert!(c.handle(pose(11)).is_none());
        assert!(c.handle(Input::Regions { step: 11, fractions: vec![0.5, 0.75] }).is_none());
        assert!(c.handle(Input::Coverage { step: 11, percent: 2.5 }).is_some());
        assert_eq!(*seen.lock().unwrap(), vec![vec![1.5, 0.0, 0.25, 0.5], vec![2.5, 1.0, 0.5, 0.75]]);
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
        // Echo acts [step / 10, 2]: the environment's own mapping of that action.
        assert_eq!(cmd, sim_core::env::action_to_velocity(&[0.1, 2.0], 0.05));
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

}
