//! The one policy factory for the capsule task: `random`, `lawnmower`, `constant:AX,AY` or a checkpoint,
//! acting in an [`ActionMode`]. `magscan eval`, policy_node and the tests all build their policies here.

use crate::{load_policy, ActionMode, LoadedPolicy};
use crate::error::{Context, Error};
use sim_core::baselines::{lawnmower_for_stomach, ConstantPolicy, Policy, RandomPolicy};
use sim_core::env::ObsSet;
use sim_core::mesh::TriMesh;
use sim_core::waypoint::WaypointDriver;

/// A policy named on a command line or in a parameter.
#[derive(Clone)]
pub enum PolicySpec {
    /// `random`: uniform actions.
    Random,
    /// `lawnmower`: the scripted sweep of the stomach's footprint.
    Lawnmower,
    /// `constant:AX,AY`: the same action every step (demos and tests).
    Constant(ConstantPolicy),
    /// A `.safetensors` checkpoint of the capsule task.
    Checkpoint(Box<LoadedPolicy>),
}

impl PolicySpec {
    /// Parses `spec` (loading a checkpoint) for acting in `mode`: a one-line error for a missing or
    /// corrupt checkpoint, one trained on another task, or a sampling mode asked of a scripted policy.
    pub fn parse(spec: &str, mode: ActionMode) -> crate::Result<PolicySpec> {
        let p = match spec {
            "random" => PolicySpec::Random,
            "lawnmower" => PolicySpec::Lawnmower,
            s if s.starts_with("constant:") => PolicySpec::Constant(ConstantPolicy::parse(s)?),
            path => {
                let p = load_policy(path)?;
                if p.env_kind() != "capsule" {
                    fail!(Checkpoint, "checkpoint {path} was trained on `{}`, not capsule", p.env_kind());
                }
                PolicySpec::Checkpoint(Box::new(p))
            }
        };
        if !matches!(p, PolicySpec::Checkpoint(_)) && mode != ActionMode::Mean {
            fail!(Config, "action mode `{mode}` applies to checkpoints, not to the scripted policy `{spec}`");
        }
        Ok(p)
    }

    /// The observation the policy acts on: a checkpoint's own (`scripted` is then not read, as
    /// policy_node's `observation` parameter is ignored for checkpoints), the set named `scripted` for the
    /// others.
    pub fn observation(&self, scripted: &str) -> crate::Result<ObsSet> {
        match self {
            PolicySpec::Checkpoint(p) => p.obs_set().parse().map_err(|e: sim_core::error::ParseError| Error::from(e).context("checkpoint")),
            _ => Ok(scripted.parse()?),
        }
    }

    /// The policy, acting in `mode` on `observation`, for a stomach `stomach` and an actuator of top
    /// speed `max_speed_mps` (the lawnmower sweeps that stomach's footprint at that speed).
    pub fn build(&self, observation: ObsSet, mode: ActionMode, stomach: &TriMesh, max_speed_mps: f64) -> crate::Result<Box<dyn Policy>> {
        Ok(match self {
            PolicySpec::Random => Box::new(RandomPolicy::new(2)),
            PolicySpec::Lawnmower => Box::new(lawnmower_for_stomach(stomach, max_speed_mps)),
            PolicySpec::Constant(c) => Box::new(c.clone()),
            PolicySpec::Checkpoint(p) => {
                p.check_dims(observation.dim(), 2).context("checkpoint")?;
                let policy = p.as_ref().clone().with_mode(mode);
                match p.meta().behavior.env_settings.waypoint_hold_steps {
                    0 => Box::new(policy),
                    hold => Box::new(WaypointPolicy::new(policy, hold, max_speed_mps)),
                }
            }
        })
    }
}

/// A policy trained on waypoint actions (`env_settings.waypoint_hold_steps`), acting every control step:
/// asked for a waypoint every `hold_steps` control steps, with [`WaypointDriver`] steering the magnet in
/// between, exactly as the training environment stepped it.
pub struct WaypointPolicy {
    policy: LoadedPolicy,
    driver: WaypointDriver,
}

impl WaypointPolicy {
    /// `policy` deciding every `hold_steps` control steps, for an actuator of top speed `max_speed_mps`,
    /// with the magnet bound it was trained with.
    pub fn new(policy: LoadedPolicy, hold_steps: u64, max_speed_mps: f64) -> WaypointPolicy {
        let bound = policy.meta().behavior.env_settings.reward.clone().unwrap_or_default().magnet_bounds_m;
        WaypointPolicy { policy, driver: WaypointDriver::new(hold_steps, max_speed_mps, bound) }
    }
}

impl Policy for WaypointPolicy {
    fn reset(&mut self, seed: u64) {
        self.policy.reset(seed);
        self.driver.reset();
    }

    fn act(&mut self, obs: &[f32]) -> Vec<f32> {
        if self.driver.wants_decision() {
            let waypoint = self.policy.act(obs);
            self.driver.decide(&waypoint, obs);
        }
        self.driver.velocity_action(obs).to_vec()
    }

    fn name(&self) -> String {
        format!("{}-waypoint{}", self.policy.name(), self.driver.hold_steps())
    }
}
