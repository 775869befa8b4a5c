//! A trained checkpoint as a controller, in plain Rust (no tensor library, a few µs per action, no
//! thread pool), identical math to the training networks.
//!
//! Two ways to act ([`ActionMode`]): the distribution's mode (`Mean`, deterministic) or a sample from
//! it (`Sample`, seeded, so a run is still reproducible). ML-Agents, the paper's toolkit, samples at
//! inference unless `deterministic_inference` is set, so `Sample` is how the paper's policy ran; a
//! policy without memory (the paper's observation has no clock and no coverage) can loop forever on
//! its mean, and the noise is what moves it on.

use std::path::Path;


use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use sim_core::baselines::Policy;

use crate::checkpoint::{Checkpoint, CheckpointMeta};
use crate::config::Activation;
use crate::networks::{plain_mlp_forward, PlainLinear, RunningNorm};

/// How a loaded policy turns its action distribution into an action.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum ActionMode {
    /// The distribution's mean (PPO clip(mean, ±1), SAC tanh(mean)): deterministic.
    #[default]
    Mean,
    /// A sample (PPO clip(mean + σ·z, ±1), SAC tanh(mean + σ·z)) from a ChaCha8 stream seeded with this value.
    Sample(u64),
    /// A sample with the noise scaled (`sample:SEED:SCALE`: mean + SCALE · σ · z, the same stream as
    /// `sample:SEED`); SCALE is finite, positive and not 1 (which is `Sample`).
    ScaledSample {
        /// The stream's seed.
        seed: u64,
        /// The factor on σ.
        scale: f32,
    },
}

impl ActionMode {
    /// `(seed, noise scale)` of a sampling mode; `None` for `Mean`.
    pub fn sampling(self) -> Option<(u64, f32)> {
        match self {
            ActionMode::Mean => None,
            ActionMode::Sample(seed) => Some((seed, 1.0)),
            ActionMode::ScaledSample { seed, scale } => Some((seed, scale)),
        }
    }
}

/// An action mode that does not parse.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum ActionModeError {
    /// `sample:SEED` with a seed that is not an unsigned integer.
    #[error("action mode `{mode}`: seed `{seed}` is not an unsigned integer")]
    Seed {
        /// The whole mode.
        mode: String,
        /// The seed text.
        seed: String,
    },
    /// `sample:SEED:SCALE` with a scale that is not a finite positive number.
    #[error("action mode `{mode}`: noise scale `{scale}` is not a finite positive number")]
    Scale {
        /// The whole mode.
        mode: String,
        /// The scale text.
        scale: String,
    },
    /// Not `mean`, `sample`, `sample:SEED` or `sample:SEED:SCALE`.
    #[error("unknown action mode `{0}`, expected `mean`, `sample`, `sample:SEED` or `sample:SEED:SCALE`")]
    Unknown(String),
}

impl std::str::FromStr for ActionMode {
    type Err = ActionModeError;

    /// `mean`, or `sample` (seed 0), or `sample:SEED`, or `sample:SEED:SCALE`.
    fn from_str(s: &str) -> Result<Self, ActionModeError> {
        match s.split_once(':') {
            None if s == "mean" => Ok(ActionMode::Mean),
            None if s == "sample" => Ok(ActionMode::Sample(0)),
            Some(("sample", rest)) => {
                let (seed_text, scale_text) = match rest.split_once(':') {
                    Some((seed, scale)) => (seed, Some(scale)),
                    None => (rest, None),
                };
                let seed = seed_text.parse().map_err(|_| ActionModeError::Seed { mode: s.to_string(), seed: seed_text.to_string() })?;
                let Some(scale_text) = scale_text else { return Ok(ActionMode::Sample(seed)) };
                match scale_text.parse::<f32>() {
                    Ok(scale) if scale == 1.0 => Ok(ActionMode::Sample(seed)),
                    Ok(scale) if scale.is_finite() && scale > 0.0 => Ok(ActionMode::ScaledSample { seed, scale }),
                    _ => Err(ActionModeError::Scale { mode: s.to_string(), scale: scale_text.to_string() }),
                }
            }
            _ => Err(ActionModeError::Unknown(s.to_string())),
        }
    }
}

impl std::fmt::Display for ActionMode {
    /// The form [`ActionMode::from_str`](std::str::FromStr) reads: `mean`, `sample:SEED` or `sample:SEED:SCALE`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ActionMode::Mean => f.write_str("mean"),
            ActionMode::Sample(seed) => write!(f, "sample:{seed}"),
            ActionMode::ScaledSample { seed, scale } => write!(f, "sample:{seed}:{scale}"),
        }
    }
}

/// A checkpoint's actor, ready to act; or an ensemble of several checkpoints' actors (see
/// [`load_policy`]), acting on the average of their distributions.
#[derive(Clone, Debug)]
pub struct LoadedPolicy {
    /// The (first) member's metadata: every member shares its algorithm, task and observation set.
    meta: CheckpointMeta,
    members: Vec<Actor>,
    mode: ActionMode,
    /// `Some` in a sampling mode (`Sample`, `ScaledSample`).
    rng: Option<ChaCha8Rng>,
    /// A classifier's held decision: its action and the steps it is still held.
    held: Option<(Vec<f32>, usize)>,
}

/// One checkpoint's actor network with its observation normaliser.
#[derive(Clone, Debug)]
struct Actor {
    norm: RunningNorm,
    layers: Vec<PlainLinear>,
    activation: Activation,
    /// PPO's state-independent log σ (empty for SAC, whose actor outputs it).
    ppo_log_std: Vec<f32>,
    /// A classifier's ([`crate::imitation::CLASSES_ALGO`]) classes as actions, `action_dim` values per class
    /// (its outputs are their logits); empty for PPO and SAC.
    class_actions: Vec<f32>,
    /// Control steps a classifier holds each decision (0 for PPO and SAC).
    class_hold_steps: usize,
}

impl Actor {
    /// A classifier's class probabilities (softmax of its outputs).
    fn class_probabilities(&self, obs: &[f32]) -> Vec<f32> {
        crate::imitation::softmax(&plain_mlp_forward(&self.layers, self.activation, &self.norm.apply(obs)))
    }

    /// The Gaussian's mean and log σ before squashing (SAC's log σ clamped as in training).
    fn distribution(&self, meta: &CheckpointMeta, obs: &[f32]) -> (Vec<f32>, Vec<f32>) {
        let x = self.norm.apply(obs);
        let out = plain_mlp_forward(&self.layers, self.activation, &x);
        let n = meta.action_dim;
        if meta.algo == "sac" {
            let log_std = out[n..2 * n].iter().map(|v| v.clamp(crate::sac::LOG_STD_MIN as f32, crate::sac::LOG_STD_MAX as f32)).collect();
            (out[..n].to_vec(), log_std)
        } else {
            (out[..n].to_vec(), self.ppo_log_std.clone())
        }
    }
}

/// The file extension of an ensemble: a text file naming one checkpoint per line.
pub const ENSEMBLE_EXTENSION: &str = "ensemble";

/// Loads a checkpoint written by `magscan train`, or an ensemble: a `.ensemble` text file naming one
/// checkpoint per line (relative to the file; `#` starts a comment), all of one algorithm, task and
/// observation set. An ensemble acts on its members' average Gaussian (mean of the means, mean of
/// the σ), squashed as one policy's. Errors are one line naming the file and problem.
pub fn load_policy(path: impl AsRef<Path>) -> crate::Result<LoadedPolicy> {
    let path = path.as_ref();
    if path.extension().is_some_and(|e| e == ENSEMBLE_EXTENSION) {
        return load_ensemble(path).map_err(|e| e.context(format!("ensemble {}", path.display())));
    }
    let ck = Checkpoint::load(path)?;
    LoadedPolicy::from_checkpoint(&ck).map_err(|e| e.context(format!("checkpoint {}", path.display())))
}

fn load_ensemble(path: &Path) -> crate::Result<LoadedPolicy> {
    let text = std::fs::read_to_string(path).map_err(|e| crate::error::Error::Checkpoint(format!("cannot read it: {e}")))?;
    let dir = path.parent().unwrap_or(Path::new(""));
    let mut ensemble: Option<LoadedPolicy> = None;
    for (i, line) in text.lines().enumerate() {
        let member = line.split('#').next().unwrap_or("").trim();
        if member.is_empty() {
            continue;
        }
        if Path::new(member).extension().is_some_and(|e| e == ENSEMBLE_EXTENSION) {
            fail!(Checkpoint, "line {}: {member} is an ensemble; members are checkpoints", i + 1);
        }
        let p = load_policy(dir.join(member)).map_err(|e| e.context(format!("line {}", i + 1)))?;
        match &mut ensemble {
            None => ensemble = Some(p),
            Some(first) => {
                let (a, b) = (&first.meta, &p.meta);
                if (&a.algo, &a.env_kind, &a.obs_set, a.obs_dim, a.action_dim) != (&b.algo, &b.env_kind, &b.obs_set, b.obs_dim, b.action_dim) {
                    fail!(Checkpoint, "line {}: {member} is {} on {} with observation `{}`, the first member {} on {} with `{}`", i + 1, b.algo, b.env_kind, b.obs_set, a.algo, a.env_kind, a.obs_set);
                }
                let hold = |m: &CheckpointMeta| m.behavior.env_settings.waypoint_hold_steps;
                if hold(a) != hold(b) {
                    fail!(Checkpoint, "line {}: {member} acts with waypoint_hold_steps {}, the first member with {}", i + 1, hold(b), hold(a));
                }
                let classes = |m: &Actor| (m.class_actions.clone(), m.class_hold_steps);
                if classes(&p.members[0]) != classes(&first.members[0]) {
                    fail!(Checkpoint, "line {}: {member}'s classes are not the first member's", i + 1);
                }
                first.members.extend(p.members);
            }
        }
    }
    ensemble.ok_or_else(|| crate::error::Error::Checkpoint("names no checkpoint".into()))
}

impl LoadedPolicy {
    /// The actor of an in-memory checkpoint.
    pub fn from_checkpoint(ck: &Checkpoint) -> crate::Result<Self> {
        let m = &ck.meta;
        let (mut class_actions, mut class_hold_steps) = (Vec::new(), 0);
        let outputs = match m.algo.as_str() {
            "ppo" => m.action_dim,
            "sac" => 2 * m.action_dim,
            crate::imitation::CLASSES_ALGO => {
                if !m.obs_set.parse::<sim_core::env::ObsSet>().is_ok_and(|o| o.uses_stomach_frame()) {
                    fail!(Checkpoint, "a {} policy acts on a stomach-frame observation (relative or frontier), not `{}`", m.algo, m.obs_set);
                }
                let name = crate::imitation::CLASS_ACTIONS_TENSOR;
                let classes = match ck.tensors.get(name) {
                    Some((shape, _)) if shape.len() == 2 && shape[0] > 0 && shape[1] == m.action_dim => shape[0],
                    Some((shape, _)) => fail!(Checkpoint, "tensor `{name}` has shape {shape:?}, expected [classes, {}]", m.action_dim),
                    None => fail!(Checkpoint, "tensor `{name}` is missing"),
                };
                class_actions = ck.get(name, &[classes, m.action_dim])?;
                let hold = ck.get(crate::imitation::HOLD_TENSOR, &[1])?[0];
                if !(hold >= 1.0 && hold.fract() == 0.0) {
                    fail!(Checkpoint, "tensor `{}` is {hold}, expected a whole number of control steps ≥ 1", crate::imitation::HOLD_TENSOR);
                }
                class_hold_steps = hold as usize;
                classes
            }
            other => fail!(Checkpoint, "unknown algorithm `{other}`"),
        };
        let layers = ck.get_layers("actor", m.obs_dim, outputs)?;
        let ppo_log_std = if m.algo == "ppo" { ck.get("actor.log_std", &[m.action_dim])? } else { Vec::new() };
        let actor = Actor { norm: ck.norm.clone(), layers, activation: ck.activation(), ppo_log_std, class_actions, class_hold_steps };
        Ok(LoadedPolicy { meta: m.clone(), members: vec![actor], mode: ActionMode::Mean, rng: None, held: None })
    }

    /// How many checkpoints act together (1 for a checkpoint).
    pub fn members(&self) -> usize {
        self.members.len()
    }

    /// The same policy acting in `mode` (a `Sample` mode restarts its random stream from the seed).
    pub fn with_mode(mut self, mode: ActionMode) -> Self {
        self.set_mode(mode);
        self
    }

    /// Switches to `mode` (a `Sample` mode restarts its random stream from the seed).
    pub fn set_mode(&mut self, mode: ActionMode) {
        self.mode = mode;
        self.held = None;
        self.rng = mode.sampling().map(|(seed, _)| ChaCha8Rng::seed_from_u64(seed));
    }

    /// How it acts.
    pub fn mode(&self) -> ActionMode {
        self.mode
    }

    /// Environment kind it was trained on ("capsule", "pendulum").
    pub fn env_kind(&self) -> &str {
        &self.meta.env_kind
    }

    /// Observation set it was trained on (an `ObsSet` name, or "pendulum").
    pub fn obs_set(&self) -> &str {
        &self.meta.obs_set
    }

    /// "ppo", "sac" or [`crate::imitation::CLASSES_ALGO`].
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
    pub fn check_dims(&self, obs_dim: usize, action_dim: usize) -> crate::Result<()> {
        if self.meta.obs_dim != obs_dim || self.meta.action_dim != action_dim {
            fail!(Checkpoint, 
                "policy expects {} observations and {} actions, the environment has {obs_dim} and {action_dim}",
                self.meta.obs_dim,
                self.meta.action_dim
            );
        }
        Ok(())
    }

    /// The deterministic action: PPO clip(mean, ±1), SAC tanh(mean), a classifier's most likely class (a
    /// decision for this observation alone: [`LoadedPolicy::next_action`] holds a classifier's decisions).
    pub fn action(&self, obs: &[f32]) -> Vec<f32> {
        let (mean, _) = self.distribution(obs);
        self.squash(mean)
    }

    /// A classifier's class probabilities (an ensemble's: the mean of its members'); `None` for PPO and SAC.
    pub fn class_probabilities(&self, obs: &[f32]) -> Option<Vec<f32>> {
        if self.meta.algo != crate::imitation::CLASSES_ALGO {
            return None;
        }
        let mut p = self.members[0].class_probabilities(obs);
        for m in &self.members[1..] {
            p.iter_mut().zip(m.class_probabilities(obs)).for_each(|(a, b)| *a += b);
        }
        let k = self.members.len() as f32;
        Some(p.into_iter().map(|v| v / k).collect())
    }

    /// The action of class `class`.
    fn class_action(&self, class: usize) -> Vec<f32> {
        let n = self.meta.action_dim;
        self.members[0].class_actions[class * n..(class + 1) * n].to_vec()
    }

    /// The action in the policy's mode: `action` in `Mean`, one sample in `Sample` (its noise scaled in
    /// `ScaledSample`; a classifier samples a class, `ScaledSample`'s scale its temperature). A classifier
    /// decides on every `class_hold_steps`-th call from the last reset and repeats its decision in between,
    /// stopping at the edge of the planner's workspace ([`crate::imitation::within_workspace`]).
    pub fn next_action(&mut self, obs: &[f32]) -> Vec<f32> {
        if let Some((action, left)) = &mut self.held {
            if *left > 0 {
                *left -= 1;
                return crate::imitation::within_workspace(obs, action);
            }
        }
        if let Some(p) = self.class_probabilities(obs) {
            let action = self.decide(&p, obs);
            self.held = Some((action.clone(), self.members[0].class_hold_steps - 1));
            return crate::imitation::within_workspace(obs, &action);
        }
        let (mut u, log_std) = self.distribution(obs);
        let scale = self.mode.sampling().map_or(1.0, |(_, scale)| scale);
        if let Some(rng) = &mut self.rng {
            for (u, ls) in u.iter_mut().zip(&log_std) {
                let z: f32 = StandardNormal.sample(rng);
                // × 1.0 is exact, so `sample:SEED` acts bit for bit as before the scale existed.
                *u += scale * ls.exp() * z;
            }
        }
        self.squash(u)
    }

    /// A classifier's decision from its class probabilities `p` among the headings allowed for `obs`
    /// ([`crate::imitation::heading_allowed`]): the most likely, or in a sampling mode one drawn with
    /// probability ∝ p^(1 / scale).
    fn decide(&mut self, p: &[f32], obs: &[f32]) -> Vec<f32> {
        let classes = &self.members[0].class_actions;
        let best = crate::imitation::best_allowed(p, classes, obs);
        let n = self.meta.action_dim;
        let allowed = |k: usize| crate::imitation::heading_allowed(obs, &classes[k * n..(k + 1) * n]);
        let temperature = self.mode.sampling().map_or(1.0, |(_, scale)| scale);
        let Some(rng) = &mut self.rng else { return self.class_action(best) };
        let mut weights: Vec<f32> = p.iter().enumerate().map(|(k, &q)| if allowed(k) { q.powf(1.0 / temperature) } else { 0.0 }).collect();
        if weights.iter().all(|&w| w == 0.0) {
            weights = p.to_vec();
        }
        let mut u = rng.random::<f32>() * weights.iter().sum::<f32>();
        // Rounding can leave u at the sum: then the last class with weight.
        let mut class = weights.iter().rposition(|&w| w > 0.0).unwrap_or(weights.len() - 1);
        for (i, w) in weights.iter().enumerate() {
            if u < *w {
                class = i;
                break;
            }
            u -= w;
        }
        self.class_action(class)
    }

    /// The Gaussian's mean and log σ before squashing (SAC's log σ clamped as in training); an
    /// ensemble's: the mean of its members' means, and the log of the mean of their σ.
    ///
    /// A classifier's: its most likely allowed class's action, and log σ −∞ (its randomness is over classes).
    pub fn distribution(&self, obs: &[f32]) -> (Vec<f32>, Vec<f32>) {
        if let Some(p) = self.class_probabilities(obs) {
            let best = crate::imitation::best_allowed(&p, &self.members[0].class_actions, obs);
            return (self.class_action(best), vec![f32::NEG_INFINITY; self.meta.action_dim]);
        }
        if let [one] = self.members.as_slice() {
            return one.distribution(&self.meta, obs);
        }
        let n = self.meta.action_dim;
        let (mut mean, mut std) = (vec![0.0f32; n], vec![0.0f32; n]);
        for m in &self.members {
            let (mu, log_std) = m.distribution(&self.meta, obs);
            for i in 0..n {
                mean[i] += mu[i];
                std[i] += log_std[i].exp();
            }
        }
        let k = self.members.len() as f32;
        (mean.into_iter().map(|v| v / k).collect(), std.into_iter().map(|v| (v / k).ln()).collect())
    }

    fn squash(&self, u: Vec<f32>) -> Vec<f32> {
        if self.meta.algo == "sac" {
            u.into_iter().map(f32::tanh).collect()
        } else {
            u.into_iter().map(|v| v.clamp(-1.0, 1.0)).collect()
        }
    }
}

impl Policy for LoadedPolicy {
    /// In `Sample` mode, restarts the noise from (mode seed, episode seed), so an episode's actions do not
    /// depend on which episodes ran before it.
    fn reset(&mut self, episode_seed: u64) {
        self.held = None;
        if let Some((seed, _)) = self.mode.sampling() {
            // Odd multiplier (golden ratio) spreads nearby episode seeds; distinct from the env's stream.
            self.rng = Some(ChaCha8Rng::seed_from_u64(seed ^ episode_seed.wrapping_mul(0x9E37_79B9_7F4A_7C15)));
        }
    }

    fn act(&mut self, obs: &[f32]) -> Vec<f32> {
        self.next_action(obs)
    }

    fn name(&self) -> String {
        let algo = match self.members.len() {
            1 => self.meta.algo.clone(),
            k => format!("{}-ensemble{k}", self.meta.algo),
        };
        match self.mode {
            ActionMode::Mean => algo,
            ActionMode::Sample(_) => format!("{algo}-sample"),
            ActionMode::ScaledSample { scale, .. } => format!("{algo}-sample-x{scale}"),
        }
    }
}
