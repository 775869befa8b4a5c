//! `policy_node`: closes the loop. Subscribes `/capsule/odom`, `/magnet/pose`, `/coverage` and
//! `/episode` (and `/coverage/regions` for the `extended`, `relative` and `frontier` observations), builds the observation
//! exactly as the in-process environment does, and publishes one
//! `/magnet/cmd_vel` per control step from a checkpoint (`magscan_policy::load_policy`) or a
//! scripted baseline (`random`, `lawnmower`). [`run`] is the node behind a [`PolicyIo`]; [`dds`] is
//! the ROS 2 transport.
#![warn(missing_docs)]

pub mod core;
pub mod dds;

use std::time::Duration;

use magscan_policy::{ActionMode, PolicySpec};
use magscan_ros::ClockMode;
use serde::{Deserialize, Serialize};
use sim_core::baselines::Policy;
use sim_core::env::{layout, observe, ObsInputs, ObsSet, StomachFrame};
use sim_core::physics::CapsuleState;
use sim_core::world::{WorldConfig, CONTROL_DT};

pub use crate::core::{CapsuleObs, Command, Input, ObserveFn, PolicyCore, StepInputs};

/// The node's name.
pub const NODE_NAME: &str = "policy_node";

/// Parameters (`--ros-args -p policy:=nodes/policy/trained/ppo/policy.safetensors ...`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PolicyNodeConfig {
    /// A checkpoint file, or `random` / `lawnmower`.
    pub policy: String,
    /// How a checkpoint acts: `mean` (deterministic), `sample` or `sample:SEED` (a seeded sample
    /// from the policy's distribution, reseeded every episode from SEED and the episode's seed on
    /// /episode, as `magscan eval --action-mode` does), or `sample:SEED:SCALE` (its σ times SCALE).
    /// Scripted policies take `mean` only.
    pub action_mode: String,
    /// `realtime` or `lockstep` (lock-step waits for the magnet pose of the same step).
    pub mode: ClockMode,
    /// Observation set for the scripted baselines (`paper`, `extended`, `relative` or `frontier`; a checkpoint carries its own).
    pub obs_set: String,
    /// Control steps per episode, as the sim's `steps` (the extended observation's time fraction is
    /// the episode time over this length).
    pub steps: u64,
    /// The world the sim runs: `world.actuator.max_speed_mps` scales actions (±1 → ± that speed, the
    /// environment's mapping) and the lawnmower needs the stomach's footprint.
    pub world: WorldConfig,
}

impl Default for PolicyNodeConfig {
    fn default() -> Self {
        PolicyNodeConfig {
            policy: "lawnmower".to_string(),
            action_mode: "mean".to_string(),
            mode: ClockMode::Realtime,
            obs_set: "paper".to_string(),
            steps: sim_core::env::EnvConfig::default().max_steps,
            world: WorldConfig::default(),
        }
    }
}

/// The transport.
pub trait PolicyIo {
    /// The next input within `timeout`; [`magscan_ros::Stopped`] to stop.
    fn recv(&mut self, timeout: Duration) -> Result<Option<Input>, magscan_ros::Stopped>;
    /// True once a command would reach a subscriber (so no command is lost to discovery).
    fn command_ready(&mut self) -> bool {
        true
    }
    /// Publishes a command (m/s).
    fn publish(&mut self, cmd: &Command);
    /// A policy to act with from now on (`ros2 param set action_mode`, already checked), if one came.
    fn new_policy(&mut self) -> Option<Box<dyn Policy>> {
        None
    }
    /// Logs a line (stderr and /rosout).
    fn log(&mut self, _msg: &str) {}
}

/// Runs until the transport says stop; returns the number of commands published.
pub fn run(mut core: PolicyCore, io: &mut impl PolicyIo) -> u64 {
    let mut held: Vec<Input> = Vec::new();
    while let Ok(next) = io.recv(Duration::from_millis(50)) {
        if let Some(policy) = io.new_policy() {
            io.log(&format!("acting with {} from the next step on", policy.name()));
            core.replace_policy(policy);
        }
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

/// Why a policy or observer could not be made (one line).
#[derive(Debug, thiserror::Error)]
pub enum PolicyNodeError {
    /// The action mode does not parse.
    #[error(transparent)]
    ActionMode(#[from] magscan_policy::policy::ActionModeError),
    /// An observation set or stomach name does not parse.
    #[error(transparent)]
    Parse(#[from] sim_core::error::ParseError),
    /// The policy spec or checkpoint was refused (the whole context chain, on one line).
    #[error(transparent)]
    Policy(#[from] magscan_policy::Error),
    /// The stomach could not be built.
    #[error("world: stomach: {0}")]
    Stomach(sim_core::mesh::MeshError),
}

/// The policy named by `spec` acting in `action_mode` (`mean`, `sample`, `sample:SEED`, `sample:SEED:SCALE`), and the
/// name of its observation set (a checkpoint's own; `obs_set` for the scripted ones): the project's one
/// factory (`magscan_policy::PolicySpec`) on the stomach of `world` (the lawnmower sweeps its footprint).
pub fn make_policy(spec: &str, obs_set: &str, action_mode: &str, world: &WorldConfig) -> Result<(Box<dyn Policy>, String), PolicyNodeError> {
    let mode: ActionMode = action_mode.parse()?;
    let spec = PolicySpec::parse(spec, mode)?;
    let observation = spec.observation(obs_set)?;
    // Only the stomach's mesh: no physics world is needed for the footprint.
    let stomach = stomach_mesh(world)?;
    let policy = spec.build(observation, mode, &stomach, world.actuator.max_speed_mps)?;
    Ok((policy, observation.name().to_string()))
}

/// The stomach mesh of `world`, built once per process for the last stomach asked for: the policy (the
/// lawnmower's footprint), the relative observation's frame and a live action-mode change all want it, and a
/// build takes tens of milliseconds.
fn stomach_mesh(world: &WorldConfig) -> Result<std::sync::Arc<sim_core::mesh::TriMesh>, PolicyNodeError> {
    type Built = ((String, u64), std::sync::Arc<sim_core::mesh::TriMesh>);
    static LAST: std::sync::Mutex<Option<Built>> = std::sync::Mutex::new(None);
    let key = (world.stomach.clone(), world.stomach_scale.to_bits());
    let mut last = LAST.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
    if let Some((k, mesh)) = last.as_ref() {
        if *k == key {
            return Ok(mesh.clone());
        }
    }
    let source: sim_core::stomach::StomachSource = world.stomach.parse()?;
    let mesh = std::sync::Arc::new(sim_core::stomach::build(&source, world.stomach_scale).map_err(PolicyNodeError::Stomach)?);
    *last = Some((key, mesh.clone()));
    Ok(mesh)
}

/// The environment's observation function for `obs_set` in episodes of `steps` control steps on the stomach
/// of `world`, and whether it needs the coverage and the region map (`extended`, `relative`, `frontier`):
/// `sim_core::env::observe` on the state from the subscriptions, with the body-frame velocity taken as
/// transmitted (bit-identical to the environment's `body_velocity`), the episode time from `/episode`'s
/// start, the coverage from `/coverage`'s counts, the map from `/coverage/regions`, and for `relative` and `frontier` the
/// stomach's extent and wall distances from the node's own copy of the stomach mesh.
pub fn observer(obs_set: &str, steps: u64, world: &WorldConfig) -> Result<(ObserveFn, bool), PolicyNodeError> {
    let set: ObsSet = obs_set.parse()?;
    let episode_s = steps as f64 * CONTROL_DT;
    let frame = match set {
        ObsSet::Relative | ObsSet::Frontier => Some(StomachFrame::of_mesh(&*stomach_mesh(world)?)),
        ObsSet::Paper | ObsSet::Extended => None,
    };
    let f: ObserveFn = Box::new(move |i: &StepInputs| {
        let c = i.capsule;
        let inputs = ObsInputs {
            capsule: CapsuleState { position: c.position, orientation: c.orientation, linvel: c.linvel, angvel: c.angvel },
            magnet: *i.magnet,
            time_s: i.episode_step as f64 * CONTROL_DT,
            episode_s,
            coverage_pct: i.coverage_pct,
            coarse_map: i.regions,
            stomach: frame.as_ref(),
        };
        let mut obs = observe(&inputs, set);
        for (slot, v) in obs[layout::BODY_VELOCITY].iter_mut().zip([c.body_linvel.x, c.body_linvel.y, c.body_linvel.z]) {
            *slot = v as f32;
        }
        obs
    });
    Ok((f, set.uses_coverage()))
}

/// Coverage in percent from `/coverage`'s counts (`sim_core::coverage::percent`, so the observation's
/// coverage is the environment's bit for bit).
pub fn coverage_percent(seen: u32, total: u32) -> f64 {
    sim_core::coverage::percent(seen as usize, total as usize)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn missing_or_corrupt_checkpoints_are_one_line_errors() {
        let w = WorldConfig::default();
        let e = make_policy("/nonexistent/policy.safetensors", "paper", "mean", &w).err().unwrap().to_string();
        assert!(e.contains("/nonexistent/policy.safetensors") && !e.contains('\n'), "{e}");
        let dir = std::env::temp_dir().join(format!("magscan_policy_node_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let bad = dir.join("bad.safetensors");
        std::fs::write(&bad, b"not a checkpoint").unwrap();
        let e = make_policy(bad.to_str().unwrap(), "paper", "mean", &w).err().unwrap().to_string();
        assert!(e.contains("bad.safetensors") && !e.contains('\n'), "{e}");
        let _ = std::fs::remove_dir_all(&dir);
        assert!(make_policy("constant:1", "paper", "mean", &w).is_err());
        assert!(observer("full", 1500, &WorldConfig::default()).is_err());
    }

    fn shipped(name: &str) -> String {
        format!("{}/../policy/trained/{name}/policy.safetensors", env!("CARGO_MANIFEST_DIR"))
    }

    #[test]
    fn action_modes_are_parsed_and_refused_for_scripted_policies() {
        let w = WorldConfig::default();
        for bad in ["sample:x", "median", "sample:-1"] {
            let e = make_policy(&shipped("ppo"), "paper", bad, &w).err().unwrap().to_string();
            assert!(e.contains(bad) && !e.contains('\n'), "{e}");
        }
        let e = make_policy("lawnmower", "paper", "sample:3", &w).err().unwrap().to_string();
        assert!(e.contains("lawnmower") && e.contains("checkpoints"), "{e}");
        assert!(make_policy("lawnmower", "paper", "mean", &w).is_ok());
        // A sampling policy: reseeded per episode, so the same episode seed gives the same actions.
        let (mut p, obs) = make_policy(&shipped("ppo"), "ignored", "sample:5", &w).unwrap();
        assert_eq!(obs, "paper");
        assert_eq!(p.name(), "ppo-sample");
        use sim_core::env::{CapsuleEnv, EnvConfig, Environment};
        let mut env = CapsuleEnv::new(EnvConfig::default()).unwrap();
        let o = env.reset(3);
        let act = |p: &mut Box<dyn Policy>, seed| {
            p.reset(seed);
            (0..5).map(|_| p.act(&o)).collect::<Vec<_>>()
        };
        let a = act(&mut p, 7);
        assert_eq!(act(&mut p, 7), a);
        assert_ne!(act(&mut p, 8), a);
        let (mut m, _) = make_policy(&shipped("ppo"), "paper", "mean", &w).unwrap();
        let mean = act(&mut m, 7);
        assert!(mean.windows(2).all(|w| w[0] == w[1]), "mean is deterministic");
        assert!(a.windows(2).any(|w| w[0] != w[1]), "samples vary: {a:?}");
    }

    #[test]
    fn observation_equals_the_environments() {
        for (name, set) in [("paper", ObsSet::Paper), ("extended", ObsSet::Extended), ("relative", ObsSet::Relative), ("frontier", ObsSet::Frontier)] {
            assert_observation_equals_the_environments(name, set, 1500);
        }
    }

    #[test]
    fn regression_the_extended_observation_uses_the_sims_episode_length() {
        // sim_node -p steps:=600 runs 60 s episodes: the time fraction is over 600 steps, as in an
        // environment with max_steps 600 (policy_node used to assume 1500).
        assert_observation_equals_the_environments("extended", ObsSet::Extended, 600);
    }

    fn assert_observation_equals_the_environments(name: &str, set: ObsSet, steps: u64) {
        use sim_core::env::{coarse_map, coarse_regions, CapsuleEnv, EnvConfig, Environment};
        {
            let mut env = CapsuleEnv::new(EnvConfig { observation: set, max_steps: steps, ..EnvConfig::default() }).unwrap();
            env.reset(3);
            for _ in 0..5 {
                env.step(&[0.7, -0.2]);
            }
            let w = env.world();
            let s = w.capsule_state();
            let c = CapsuleObs {
                step: 25,
                position: s.position,
                orientation: s.orientation,
                linvel: s.linvel,
                angvel: s.angvel,
                body_linvel: sim_core::env::body_velocity(&s),
            };
            let cov = w.coverage();
            // What sim_node publishes on /coverage/regions, through the message.
            let cloud = magscan_ros::regions::regions_cloud(25, "world", &[[0.0; 3]; 32], &coarse_map(&coarse_regions(w.mesh()), cov.seen()));
            let regions = magscan_ros::regions::fractions_from_cloud(&cloud, sim_core::env::COARSE_MAP_CELLS).unwrap();
            let (f, needs_coverage) = observer(name, steps, &WorldConfig::default()).unwrap();
            assert_eq!(needs_coverage, set != ObsSet::Paper);
            let inputs = StepInputs {
                capsule: &c,
                magnet: &w.magnet_position(),
                coverage_pct: coverage_percent(cov.seen_count() as u32, cov.total() as u32),
                regions: if needs_coverage { &regions } else { &[] },
                episode_step: 5,
            };
            let obs = f(&inputs);
            assert_eq!(obs.len(), set.dim());
            assert_eq!(obs.iter().map(|v| v.to_bits()).collect::<Vec<_>>(), env.observation().iter().map(|v| v.to_bits()).collect::<Vec<_>>(), "{set:?}");
        }
    }
}
