//! Trainer configuration in ML-Agents' trainer YAML shape.
//!
//! ```yaml
//! behaviors:
//!   capsule:
//!     trainer_type: ppo            # or sac
//!     hyperparameters: { batch_size: 512, buffer_size: 4096, learning_rate: 1.0e-3, ... }
//!     network_settings: { hidden_units: 128, num_layers: 2, normalize: true, activation: swish }
//!     reward_signals: { extrinsic: { gamma: 0.99, strength: 1.0 } }
//!     max_steps: 3000000
//!     time_horizon: 1024
//!     summary_freq: 10000
//! env_settings: { num_envs: 4, seed: 0, num_threads: 1 }
//! ```
//!
//! Every struct is `deny_unknown_fields`, so a misspelt key is an error that names it. Keys that
//! ML-Agents has but that change nothing here (`vis_encode_type`, `threaded`, `keep_checkpoints`,
//! `save_replay_buffer`, ...) are accepted. Keys marked "extension" are ours (ML-Agents does not
//! have them); their defaults reproduce ML-Agents' behaviour. Missing keys take the paper's Table I
//! values (see `ppo::PpoHyperparameters::default` and `sac::SacHyperparameters::default`).

use std::collections::BTreeMap;
use std::path::Path;

use crate::error::Error;
use serde::{Deserialize, Serialize};
use sim_core::env::RewardConfig;

use crate::ppo::PpoHyperparameters;
use crate::sac::SacHyperparameters;

/// Hidden-layer activation of every MLP.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Activation {
    /// x · sigmoid(x) (ML-Agents' choice; also called SiLU).
    Swish,
    /// max(0, x).
    Relu,
    /// tanh(x) (Stable-Baselines3's PPO default).
    Tanh,
}

impl Activation {
    /// Applies the activation to one value (plain-Rust inference).
    pub fn apply(self, x: f32) -> f32 {
        match self {
            Activation::Swish => x / (1.0 + (-x).exp()),
            Activation::Relu => x.max(0.0),
            Activation::Tanh => x.tanh(),
        }
    }
}

/// Learning-rate (and β, ε) schedule, ML-Agents' names.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Schedule {
    /// Decays linearly from the initial value to a floor at `max_steps` (ML-Agents' `DecayedValue`).
    Linear,
    /// Stays at the initial value.
    Constant,
}

impl Schedule {
    /// The value at `step`: linear goes `(initial − floor)·(1 − step/max_steps) + floor`, clamped at
    /// the floor after `max_steps` (ML-Agents' polynomial decay of power 1).
    pub fn value(self, initial: f64, floor: f64, step: u64, max_steps: u64) -> f64 {
        match self {
            Schedule::Constant => initial,
            Schedule::Linear => {
                let progress = (step.min(max_steps) as f64) / (max_steps.max(1) as f64);
                (initial - floor) * (1.0 - progress) + floor
            }
        }
    }
}

/// `network_settings`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NetworkSettings {
    /// Units per hidden layer.
    pub hidden_units: usize,
    /// Number of hidden layers.
    pub num_layers: usize,
    /// Running mean/variance observation normalisation.
    pub normalize: bool,
    /// Hidden activation (extension; ML-Agents always uses swish).
    pub activation: Activation,
    /// Accepted for ML-Agents compatibility; only vector observations exist here.
    pub vis_encode_type: Option<String>,
    /// Accepted for ML-Agents compatibility; must be absent or null (no recurrent networks).
    pub memory: Option<serde_norway::Value>,
    /// Accepted for ML-Agents compatibility (goal conditioning is unused).
    pub goal_conditioning_type: Option<String>,
}

impl Default for NetworkSettings {
    fn default() -> Self {
        // Paper Table I: 2 hidden layers of 128 units; ML-Agents' swish activation.
        NetworkSettings {
            hidden_units: 128,
            num_layers: 2,
            normalize: false,
            activation: Activation::Swish,
            vis_encode_type: None,
            memory: None,
            goal_conditioning_type: None,
        }
    }
}

/// `reward_signals.extrinsic`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ExtrinsicReward {
    /// Discount factor γ (Table I: 0.99).
    pub gamma: f64,
    /// Reward scale.
    pub strength: f64,
}

impl Default for ExtrinsicReward {
    fn default() -> Self {
        ExtrinsicReward { gamma: 0.99, strength: 1.0 }
    }
}

/// `reward_signals` (only the extrinsic signal exists here).
#[derive(Clone, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RewardSignals {
    /// The environment's reward.
    pub extrinsic: ExtrinsicReward,
}

/// `env_settings`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EnvSettings {
    /// Environments stepped in parallel.
    pub num_envs: usize,
    /// Base seed (environment episodes, network initialisation, sampling).
    pub seed: u64,
    /// Threads that step the environments (extension; the networks always get one thread).
    pub num_threads: usize,
    /// Capsule reward and termination rules (extension; absent = the paper's Algorithm 2 constants).
    /// Saved with the config in every checkpoint, so the run can be told apart from a paper-reward run.
    pub reward: Option<RewardConfig>,
    /// Capsule stomach of each environment, environment i getting `stomachs[i % len]`, num_envs a multiple of len (extension;
    /// empty = every environment uses the world's stomach): `builtin`, `builtin:SEED`, `family:[FORM:]SEED`, `freeform:SEED` or a mesh file.
    /// Training on several shapes is for a policy that must cope with stomachs it has not seen.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub stomachs: Vec<String>,
    /// Capsule waypoint actions (extension; 0 = the paper's magnet-velocity actions): each action is a
    /// waypoint for the magnet in units of the stomach's extent, held for this many control steps
    /// (`sim_core::env::EnvConfig::waypoint_hold_steps`, `sim_core::waypoint`). `max_steps`, `time_horizon`
    /// and the discount then count decisions, not control steps. A policy trained so acts so wherever it
    /// is loaded (`magscan eval`, policy_node).
    #[serde(skip_serializing_if = "is_zero")]
    pub waypoint_hold_steps: u64,
}

fn is_zero(v: &u64) -> bool {
    *v == 0
}

impl Default for EnvSettings {
    fn default() -> Self {
        EnvSettings { num_envs: 1, seed: 0, num_threads: 1, reward: None, stomachs: Vec::new(), waypoint_hold_steps: 0 }
    }
}

/// The algorithm and its hyperparameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "trainer_type", content = "hyperparameters", rename_all = "lowercase")]
pub enum Trainer {
    /// Proximal policy optimisation.
    Ppo(PpoHyperparameters),
    /// Soft actor-critic.
    Sac(SacHyperparameters),
}

impl Trainer {
    /// "ppo" or "sac".
    pub fn name(&self) -> &'static str {
        match self {
            Trainer::Ppo(_) => "ppo",
            Trainer::Sac(_) => "sac",
        }
    }
}

/// One behaviour: everything one training run needs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Behavior {
    /// The behaviour's name (the key under `behaviors`).
    pub name: String,
    /// Algorithm and hyperparameters.
    pub trainer: Trainer,
    /// Network sizes and normalisation.
    pub network_settings: NetworkSettings,
    /// Reward signal settings.
    pub reward_signals: RewardSignals,
    /// Total environment steps (summed over environments).
    pub max_steps: u64,
    /// Trajectory length after which PPO bootstraps with the value estimate.
    pub time_horizon: usize,
    /// Environment steps between CSV rows.
    pub summary_freq: u64,
    /// Environment steps between checkpoints.
    pub checkpoint_interval: u64,
    /// Environment settings.
    pub env_settings: EnvSettings,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFile {
    behaviors: BTreeMap<String, RawBehavior>,
    #[serde(default)]
    env_settings: EnvSettings,
    #[serde(default)]
    default_settings: Option<serde_norway::Value>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawBehavior {
    trainer_type: String,
    #[serde(default)]
    hyperparameters: Option<serde_norway::Value>,
    #[serde(default)]
    network_settings: NetworkSettings,
    #[serde(default)]
    reward_signals: RewardSignals,
    #[serde(default = "default_max_steps")]
    max_steps: u64,
    #[serde(default = "default_time_horizon")]
    time_horizon: usize,
    #[serde(default = "default_summary_freq")]
    summary_freq: u64,
    #[serde(default)]
    checkpoint_interval: Option<u64>,
    // ML-Agents keys without effect here.
    #[serde(default)]
    keep_checkpoints: Option<u64>,
    #[serde(default)]
    threaded: Option<bool>,
    #[serde(default)]
    even_checkpoints: Option<bool>,
}

fn default_max_steps() -> u64 {
    3_000_000 // the paper's training length
}
fn default_time_horizon() -> usize {
    1024 // Table I
}
fn default_summary_freq() -> u64 {
    10_000
}

/// Parses a trainer YAML text; `origin` names it in errors.
pub fn parse_config(text: &str, origin: &str) -> crate::Result<Behavior> {
    let raw: RawFile = serde_norway::from_str(text).map_err(|e| Error::Config(format!("{origin}: {e}")))?;
    if raw.default_settings.is_some() {
        fail!(Config, "{origin}: default_settings is not supported; put the settings under the behaviour");
    }
    if raw.behaviors.len() != 1 {
        fail!(Config, "{origin}: expected exactly one behaviour under `behaviors`, found {}", raw.behaviors.len());
    }
    let (name, b) = raw.behaviors.into_iter().next().expect("one behaviour");
    let at = format!("{origin}: behaviors.{name}");
    let hyper = b.hyperparameters.unwrap_or(serde_norway::Value::Mapping(Default::default()));
    let trainer = match b.trainer_type.as_str() {
        "ppo" => Trainer::Ppo(
            serde_norway::from_value(hyper).map_err(|e| Error::Config(format!("{at}.hyperparameters: {e}")))?,
        ),
        "sac" => Trainer::Sac(
            serde_norway::from_value(hyper).map_err(|e| Error::Config(format!("{at}.hyperparameters: {e}")))?,
        ),
        other => fail!(Config, "{at}.trainer_type: unknown trainer `{other}`, expected `ppo` or `sac`"),
    };
    if b.network_settings.memory.as_ref().is_some_and(|m| !m.is_null()) {
        fail!(Config, "{at}.network_settings.memory: recurrent networks are not supported");
    }
    if b.network_settings.hidden_units == 0 || b.network_settings.num_layers == 0 {
        fail!(Config, "{at}.network_settings: hidden_units and num_layers must be positive");
    }
    if b.max_steps == 0 || b.summary_freq == 0 || b.time_horizon == 0 {
        fail!(Config, "{at}: max_steps, summary_freq and time_horizon must be positive");
    }
    if raw.env_settings.num_envs == 0 || raw.env_settings.num_threads == 0 {
        fail!(Config, "{origin}: env_settings.num_envs and num_threads must be positive");
    }
    if let Some((key, value)) = raw.env_settings.reward.as_ref().and_then(RewardConfig::first_non_finite) {
        fail!(Config, "{origin}: env_settings.reward.{key} must be a finite number, not {value}");
    }
    let (shapes, envs) = (raw.env_settings.stomachs.len(), raw.env_settings.num_envs);
    if shapes > envs {
        fail!(Config, "{origin}: env_settings.stomachs lists {shapes} shapes but num_envs is {envs}: every shape needs an environment");
    }
    // Environment i gets stomachs[i % len]: a list that does not divide the environments would give its
    // first shapes one environment more than the others, a weighting nobody wrote down.
    if shapes > 0 && envs % shapes != 0 {
        fail!(Config, "{origin}: env_settings.stomachs lists {shapes} shapes for num_envs {envs}, which is not a multiple of it: the shapes would get unequal shares of the environments (list one entry per environment to weight them)");
    }
    match &trainer {
        Trainer::Ppo(h) => h.validate().map_err(|e| Error::Config(format!("{at}.hyperparameters: {e}")))?,
        Trainer::Sac(h) => h.validate().map_err(|e| Error::Config(format!("{at}.hyperparameters: {e}")))?,
    }
    let _ = (b.keep_checkpoints, b.threaded, b.even_checkpoints);
    Ok(Behavior {
        name,
        trainer,
        network_settings: b.network_settings,
        reward_signals: b.reward_signals,
        max_steps: b.max_steps,
        time_horizon: b.time_horizon,
        summary_freq: b.summary_freq,
        checkpoint_interval: b.checkpoint_interval.unwrap_or(b.max_steps / 10).max(1),
        env_settings: raw.env_settings,
    })
}

/// Reads and parses a trainer YAML file.
pub fn load_config(path: &Path) -> crate::Result<Behavior> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| Error::file("cannot read config", &path, e))?;
    parse_config(&text, &path.display().to_string())
}
