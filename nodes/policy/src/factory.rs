//! The one policy factory for the capsule task: `random`, `lawnmower`, `constant:AX,AY` or a checkpoint,
//! acting in an [`ActionMode`]. `magscan eval`, policy_node and the tests all build their policies here.

use crate::{load_policy, ActionMode, LoadedPolicy};
use crate::error::{Context, Error};
use sim_core::baselines::{lawnmower_for_stomach, ConstantPolicy, Policy, RandomPolicy};
use sim_core::env::ObsSet;
use sim_core::mesh::TriMesh;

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
                Box::new(p.as_ref().clone().with_mode(mode))
            }
        })
    }
}
