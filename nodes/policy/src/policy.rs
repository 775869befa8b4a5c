//! A trained checkpoint as a controller: deterministic actions computed in plain Rust (no tensor
//! library, a few µs per action, no thread pool), identical math to the training networks.

use std::path::Path;

use anyhow::bail;
use sim_core::baselines::Policy;

use crate::checkpoint::{Checkpoint, CheckpointMeta};
use crate::config::Activation;
use crate::networks::{plain_mlp_forward, PlainLinear, RunningNorm};

/// A checkpoint's actor, ready to act.
#[derive(Clone, Debug)]
pub struct LoadedPolicy {
    meta: CheckpointMeta,
    norm: RunningNorm,
    actor: Vec<PlainLinear>,
    activation: Activation,
}

/// Loads a checkpoint written by `magscan train`; errors are one line naming the file and problem.
pub fn load_policy(path: impl AsRef<Path>) -> anyhow::Result<LoadedPolicy> {
    let path = path.as_ref();
    let ck = Checkpoint::load(path)?;
    LoadedPolicy::from_checkpoint(&ck).map_err(|e| anyhow::anyhow!("checkpoint {}: {e:#}", path.display()))
}

impl LoadedPolicy {
    /// The actor of an in-memory checkpoint.
    pub fn from_checkpoint(ck: &Checkpoint) -> anyhow::Result<Self> {
        let m = &ck.meta;
        let outputs = match m.algo.as_str() {
            "ppo" => m.action_dim,
            "sac" => 2 * m.action_dim,
            other => bail!("unknown algorithm `{other}`"),
        };
        let actor = ck.get_layers("actor", m.obs_dim, outputs)?;
        Ok(LoadedPolicy { meta: m.clone(), norm: ck.norm.clone(), actor, activation: ck.activation() })
    }

    /// Environment kind it was trained on ("capsule", "pendulum").
    pub fn env_kind(&self) -> &str {
        &self.meta.env_kind
    }

    /// Observation set it was trained on ("paper", "extended", or "pendulum").
    pub fn obs_set(&self) -> &str {
        &self.meta.obs_set
    }

    /// "ppo" or "sac".
    pub fn algo(&self) -> &str {
        &self.meta.algo
    }

    /// Observation length it expects.
    pub fn obs_dim(&self) -> usize {
        self.meta.obs_dim
    }

    /// Action length it produces.
    pub fn action_dim(&self) -> usize {
        self.meta.action_dim
    }

    /// Everything the checkpoint says about itself.
    pub fn meta(&self) -> &CheckpointMeta {
        &self.meta
    }

    /// Fails with one line when the policy does not fit an environment's dimensions.
    pub fn check_dims(&self, obs_dim: usize, action_dim: usize) -> anyhow::Result<()> {
        if self.meta.obs_dim != obs_dim || self.meta.action_dim != action_dim {
            bail!(
                "policy expects {} observations and {} actions, the environment has {obs_dim} and {action_dim}",
                self.meta.obs_dim,
                self.meta.action_dim
            );
        }
        Ok(())
    }

    /// The deterministic action: PPO clip(mean, ±1), SAC tanh(mean).
    pub fn action(&self, obs: &[f32]) -> Vec<f32> {
        let x = self.norm.apply(obs);
        let out = plain_mlp_forward(&self.actor, self.activation, &x);
        let n = self.meta.action_dim;
        if self.meta.algo == "sac" {
            out[..n].iter().map(|m| m.tanh()).collect()
        } else {
            out[..n].iter().map(|m| m.clamp(-1.0, 1.0)).collect()
        }
    }
}

impl Policy for LoadedPolicy {
    fn act(&mut self, obs: &[f32]) -> Vec<f32> {
        self.action(obs)
    }

    fn name(&self) -> String {
        self.meta.algo.clone()
    }
}
