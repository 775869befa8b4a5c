//! Soft actor-critic (Haarnoja et al. 2018, the twin-Q version with automatic entropy tuning), in
//! one file, with ML-Agents' update bookkeeping.
//!
//! * Actor: MLP → (mean, log-std) per action (state-dependent σ, log-std clamped to [-20, 2]),
//!   a = tanh(u), u ~ N(mean, σ); log π(a|s) = log N(u) − Σ log(1 − tanh²u) (stable form).
//!   Deterministic action: tanh(mean).
//! * Critics: two Q networks Q(s, a) with Polyak-averaged targets (τ), updated every update.
//!   Target y = r + γ·(1 − terminated)·(min Q'(s', a') − α·log π(a'|s')), a' ~ π(s'); a time-limit
//!   truncation bootstraps from the final observation. (ML-Agents' SAC also trains a separate value
//!   network; we use the twin-target-Q formulation of SAC v2 / Stable-Baselines3.)
//! * Entropy: α = exp(log α), log α trained so that E[−log π] → target entropy = −action_dim
//!   (ML-Agents' and SB3's choice), starting at `init_entcoef`.
//! * Update schedule (ML-Agents): nothing before `buffer_init_steps` environment steps (those steps
//!   act uniformly at random, as SB3's `learning_starts`); afterwards one update per
//!   `steps_per_update` environment steps (fractions give several updates per step).
//! * Order per update (SB3's): critic step with the current α, then actor and α steps; with
//!   `concurrent_actor_update` ML-Agents' instead (the actor step against the critics before the critic
//!   step), the two steps on two threads.
//! * Adam with ε = 1e-8 for actor, critics and α; no gradient clipping (ML-Agents, SB3).

use burn::module::{Module, Param};
use burn::optim::{AdamConfig, GradientsParams, ModuleOptimizer};
use burn::tensor::{Tensor, TensorData};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};
use sim_core::env::BatchedStep;

use crate::checkpoint::{Checkpoint, CheckpointMeta};
use crate::config::{Activation, Behavior, Schedule};
use crate::resume;
use crate::fused_sac::{FusedSac, SacBatch, SacTerms};
use crate::networks::{self, plain_device, scalar, squashed_log_prob, tensor2, to_vec, Mlp, PlainLinear, RunningNorm};
use crate::{Algorithm, UpdateStats};

/// SAC hyperparameters; field names are ML-Agents' (`hyperparameters:` block), defaults are the
/// paper's Table I where it gives them and ML-Agents' otherwise.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SacHyperparameters {
    /// Minibatch size (Table I: 512).
    pub batch_size: usize,
    /// Replay buffer capacity (Table I: 512000).
    pub buffer_size: usize,
    /// Initial Adam learning rate for actor, critics and α (Table I: 5e-4).
    pub learning_rate: f64,
    /// Learning-rate schedule (Table I: linear).
    pub learning_rate_schedule: Schedule,
    /// Environment steps collected before the first update (ML-Agents: 0).
    pub buffer_init_steps: u64,
    /// Target smoothing coefficient τ (Table I: 0.005).
    pub tau: f64,
    /// Environment steps per update (ML-Agents: 1).
    pub steps_per_update: f64,
    /// Initial entropy coefficient α (ML-Agents: 1.0).
    pub init_entcoef: f64,
    /// Accepted for ML-Agents compatibility (the replay buffer is always saved in `checkpoint.safetensors`,
    /// which exact resume needs).
    pub save_replay_buffer: bool,
    /// Accepted for ML-Agents compatibility (equals `steps_per_update` here).
    pub reward_signal_steps_per_update: Option<f64>,
    /// Extension: the entropy α is tuned towards, nats (default −action_dim, SB3's and ML-Agents' choice).
    /// The capsule task wants more: a memoryless policy is moved out of loops by its noise, and with −2 the
    /// SAC diagnosis runs lost coverage as the entropy fell (nodes/policy/README.md).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub target_entropy: Option<f64>,
    /// Extension: the actor and α step use the critics from before the update's critic step (ML-Agents'
    /// order; default false: SB3's, the critic step first), so the two steps are independent and run on two
    /// compute threads (`magscan train --compute-threads 2`). Same bits on one thread or two.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub concurrent_actor_update: bool,
    /// Extension: the updates due after a batch of environment steps run while the environments take the
    /// next batch (on another thread), so they do not see that next batch's transitions and the policy
    /// acting lags by one batch (default false: update, then step). In-process training only; the
    /// distributed learner updates as it ingests.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub overlap_env_steps: bool,
    /// Extension: make each update with the hand-fused learner ([`crate::fused_sac`]) instead of burn's
    /// autodiff (default false). Same formulas and optimizer, other rounding, so not bit-equal to a burn
    /// run of the same config; a checkpoint records which learner made it.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub fused_learner: bool,
}

impl Default for SacHyperparameters {
    fn default() -> Self {
        SacHyperparameters {
            batch_size: 512,
            buffer_size: 512_000,
            learning_rate: 5e-4,
            learning_rate_schedule: Schedule::Linear,
            buffer_init_steps: 0,
            tau: 0.005,
            steps_per_update: 1.0,
            init_entcoef: 1.0,
            save_replay_buffer: false,
            reward_signal_steps_per_update: None,
            target_entropy: None,
            concurrent_actor_update: false,
            overlap_env_steps: false,
            fused_learner: false,
        }
    }
}

/// Learning-rate floor of the linear schedule (ML-Agents).
pub const LR_FLOOR: f64 = 1e-10;
/// Adam ε (PyTorch's default).
pub const ADAM_EPSILON: f32 = 1e-8;
/// Log-std clamp (ML-Agents and SB3).
pub const LOG_STD_MIN: f64 = -20.0;
/// Log-std clamp upper end.
pub const LOG_STD_MAX: f64 = 2.0;

impl SacHyperparameters {
    /// Checks ranges; the message names the key.
    pub fn validate(&self) -> crate::Result<()> {
        if self.batch_size == 0 || self.buffer_size < self.batch_size {
            fail!(Config, "batch_size ({}) must be positive and at most buffer_size ({})", self.batch_size, self.buffer_size);
        }
        if !(self.tau > 0.0 && self.tau <= 1.0) {
            fail!(Config, "tau ({}) must be in (0, 1]", self.tau);
        }
        if !(self.steps_per_update > 0.0) {
            fail!(Config, "steps_per_update must be positive");
        }
        if !(self.learning_rate > 0.0) || !(self.init_entcoef > 0.0) {
            fail!(Config, "learning_rate and init_entcoef must be positive");
        }
        if self.target_entropy.is_some_and(|t| !t.is_finite()) {
            fail!(Config, "target_entropy must be a finite number of nats");
        }
        Ok(())
    }
}

/// Twin Q networks, optimised together.
#[derive(Module, Debug)]
pub struct TwinQ {
    /// First critic.
    pub q1: Mlp,
    /// Second critic.
    pub q2: Mlp,
}

impl TwinQ {
    /// (Q1, Q2) for `[batch, obs+act]` inputs.
    pub fn forward(&self, x: Tensor<2>) -> (Tensor<2>, Tensor<2>) {
        (self.q1.forward(x.clone()), self.q2.forward(x))
    }
}

/// The entropy temperature's logarithm.
#[derive(Module, Debug)]
pub struct LogAlpha {
    /// log α, shape [1].
    pub value: Param<Tensor<1>>,
}

/// A squashed-Gaussian sample: (action = tanh u, log π).
pub fn sample_squashed(actor: &Mlp, obs: Tensor<2>, noise: Tensor<2>, act_dim: usize) -> (Tensor<2>, Tensor<2>) {
    let out = actor.forward(obs);
    let mean = out.clone().narrow(1, 0, act_dim);
    let log_std = out.narrow(1, act_dim, act_dim).clamp(LOG_STD_MIN, LOG_STD_MAX);
    let u = mean.clone() + log_std.clone().exp() * noise;
    let lp = squashed_log_prob(u.clone(), mean, log_std);
    (u.tanh(), lp)
}

/// SAC's scalars in a checkpoint's training state.
#[derive(Serialize, Deserialize)]
struct SacState {
    rng: resume::RngState,
    updates_done: u64,
    start_step: Option<u64>,
    replay_len: usize,
    replay_next: usize,
    actor_ids: Vec<u64>,
    critic_ids: Vec<u64>,
    log_alpha_ids: Vec<u64>,
    /// Updates due but not yet made (`overlap_env_steps`): the update count to reach and the step they
    /// fell due at.
    #[serde(default)]
    pending: Option<(u64, u64)>,
    /// The fused learner's Adam step counts (actor, critics, α; the moments are arrays); `None` for burn's
    /// optimizers.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    fused_adam_times: Option<[i32; 3]>,
}

/// A ring buffer of transitions (raw observations; normalised when sampled).
struct Replay {
    cap: usize,
    len: usize,
    next: usize,
    obs: Vec<f32>,
    act: Vec<f32>,
    rew: Vec<f32>,
    next_obs: Vec<f32>,
    term: Vec<f32>,
}

impl Replay {
    fn new(cap: usize, od: usize, ad: usize) -> Self {
        Replay {
            cap,
            len: 0,
            next: 0,
            obs: vec![0.0; cap * od],
            act: vec![0.0; cap * ad],
            rew: vec![0.0; cap],
            next_obs: vec![0.0; cap * od],
            term: vec![0.0; cap],
        }
    }
}

/// The SAC learner.
pub struct Sac {
    h: SacHyperparameters,
    gamma: f64,
    reward_scale: f64,
    max_steps: u64,
    obs_dim: usize,
    act_dim: usize,
    target_entropy: f64,
    actor: Mlp,
    critics: TwinQ,
    targets: TwinQ,
    log_alpha: LogAlpha,
    /// The hand-fused learner when `fused_learner` is set; it owns the parameters then, and the burn
    /// networks above hold their values at the start of the run only.
    fused: Option<FusedSac>,
    actor_plain: Option<Mlp>,
    actor_opt: ModuleOptimizer,
    critic_opt: ModuleOptimizer,
    alpha_opt: ModuleOptimizer,
    norm: RunningNorm,
    replay: Replay,
    rng: ChaCha8Rng,
    updates_done: u64,
    /// Updates due but not yet made: the count to reach and the step they fell due at.
    pending: Option<(u64, u64)>,
    start_step: Option<u64>,
    last_obs: Vec<Vec<f32>>,
    last_actions: Vec<Vec<f32>>,
    behavior: Behavior,
}

impl Sac {
    /// A fresh learner.
    pub fn new(behavior: &Behavior, h: &SacHyperparameters, obs_dim: usize, act_dim: usize, seed: u64) -> Self {
        let device = networks::train_device();
        let ns = &behavior.network_settings;
        let (hu, nl, a) = (ns.hidden_units, ns.num_layers, ns.activation);
        let (actor, critics) = networks::seeded_init(&device, seed, || {
            // Critics first: the order burn's lazy initialisation used to draw them in, so the shipped
            // policies' training commands still give the same weights.
            let critics = TwinQ {
                q1: Mlp::new(obs_dim + act_dim, hu, nl, 1, a, &device),
                q2: Mlp::new(obs_dim + act_dim, hu, nl, 1, a, &device),
            };
            let actor = Mlp::new(obs_dim, hu, nl, 2 * act_dim, a, &device);
            (actor, critics)
        });
        let log_alpha = LogAlpha { value: Param::from_tensor(Tensor::<1>::full([1], h.init_entcoef.ln(), &device)) };
        let norm = RunningNorm::new(obs_dim, ns.normalize);
        Self::with_nets(behavior, h, actor, critics, None, log_alpha, norm, obs_dim, act_dim, seed)
    }

    #[allow(clippy::too_many_arguments)]
    fn with_nets(
        behavior: &Behavior,
        h: &SacHyperparameters,
        actor: Mlp,
        critics: TwinQ,
        targets: Option<TwinQ>,
        log_alpha: LogAlpha,
        norm: RunningNorm,
        obs_dim: usize,
        act_dim: usize,
        seed: u64,
    ) -> Self {
        let targets = targets.unwrap_or_else(|| critics.valid());
        let fused = h.fused_learner.then(|| {
            let (c, t) = (critics.valid(), &targets);
            let (c1, c2, t1, t2) = (c.q1.export(), c.q2.export(), t.q1.export(), t.q2.export());
            let la = to_vec(log_alpha.value.val())[0];
            FusedSac::new(&actor.valid().export(), [&c1, &c2], [&t1, &t2], la, behavior.network_settings.activation)
        });
        let adam = || AdamConfig::new().with_epsilon(ADAM_EPSILON).init();
        Sac {
            h: h.clone(),
            gamma: behavior.reward_signals.extrinsic.gamma,
            reward_scale: behavior.reward_signals.extrinsic.strength,
            max_steps: behavior.max_steps,
            obs_dim,
            act_dim,
            target_entropy: h.target_entropy.unwrap_or(-(act_dim as f64)),
            actor,
            critics,
            targets,
            log_alpha,
            fused,
            actor_plain: None,
            actor_opt: adam(),
            critic_opt: adam(),
            alpha_opt: adam(),
            norm,
            replay: Replay::new(h.buffer_size, obs_dim, act_dim),
            rng: ChaCha8Rng::seed_from_u64(seed ^ 0x5341_4300),
            updates_done: 0,
            pending: None,
            start_step: None,
            last_obs: Vec::new(),
            last_actions: Vec::new(),
            behavior: behavior.clone(),
        }
    }

    /// Restores actor, critics, targets, α and normalisation, and, when the checkpoint carries a
    /// training state ([`crate::resume`]), everything else: Adam moments, the RNG, the update counters and
    /// the replay buffer, so training continues exactly as if it had never stopped. An older checkpoint
    /// without one starts with fresh optimizers and an empty buffer (`buffer_init_steps` applies again).
    pub fn from_checkpoint(ck: &Checkpoint, behavior: &Behavior, h: &SacHyperparameters, seed: u64) -> crate::Result<Self> {
        let (o, a) = (ck.meta.obs_dim, ck.meta.action_dim);
        let d = networks::train_device();
        let p = plain_device();
        let act = behavior.network_settings.activation;
        let actor = Mlp::import(&ck.get_layers("actor", o, 2 * a)?, act, &d);
        let twin = |prefix: &str, dev| -> crate::Result<TwinQ> {
            Ok(TwinQ {
                q1: Mlp::import(&ck.get_layers(&format!("{prefix}1"), o + a, 1)?, act, dev),
                q2: Mlp::import(&ck.get_layers(&format!("{prefix}2"), o + a, 1)?, act, dev),
            })
        };
        let critics = twin("q", &d)?;
        let targets = twin("q_target", &p)?;
        let la = ck.get("log_alpha", &[1])?;
        let log_alpha = LogAlpha { value: Param::from_tensor(Tensor::from_data(TensorData::new(la, [1]), &d)) };
        let Some(state) = resume::get_part::<SacState>(ck, true)? else {
            return Ok(Self::with_nets(behavior, h, actor, critics, Some(targets), log_alpha, ck.norm.clone(), o, a, seed));
        };
        let actor = resume::with_param_ids(actor, &state.actor_ids)?;
        let critics = resume::with_param_ids(critics, &state.critic_ids)?;
        let log_alpha = resume::with_param_ids(log_alpha, &state.log_alpha_ids)?;
        let mut sac = Self::with_nets(behavior, h, actor, critics, Some(targets), log_alpha, ck.norm.clone(), o, a, seed);
        sac.actor_opt = resume::get_optimizer(ck, "actor_adam", sac.actor_opt)?;
        sac.critic_opt = resume::get_optimizer(ck, "critic_adam", sac.critic_opt)?;
        sac.alpha_opt = resume::get_optimizer(ck, "alpha_adam", sac.alpha_opt)?;
        match (sac.fused.as_mut(), state.fused_adam_times) {
            (Some(fused), Some(times)) => {
                let get = |name: &str, time: i32| -> crate::Result<(i32, Vec<f32>, Vec<f32>)> {
                    let (_, first) = resume::get_array(ck, &format!("fused_{name}_adam.first"), 1)?;
                    let (_, second) = resume::get_array(ck, &format!("fused_{name}_adam.second"), 1)?;
                    Ok((time, first, second))
                };
                fused.set_adam_states([get("actor", times[0])?, get("critic", times[1])?, get("alpha", times[2])?])?;
            }
            (None, None) => {}
            (Some(_), None) => fail!(TrainingState, "the checkpoint's run did not use the fused learner; resume it without `fused_learner: true`"),
            (None, Some(_)) => fail!(TrainingState, "the checkpoint's run used the fused learner; resume it with `fused_learner: true`"),
        }
        sac.rng = state.rng.restore()?;
        sac.updates_done = state.updates_done;
        sac.pending = state.pending;
        sac.start_step = state.start_step;
        let r = &mut sac.replay;
        ensure!(state.replay_len <= r.cap, TrainingState, "training state holds {} transitions, buffer_size is {}", state.replay_len, r.cap);
        let n = state.replay_len;
        let fill = |name: &str, cols: usize, dst: &mut Vec<f32>| -> crate::Result<()> {
            let (rows, v) = resume::get_array(ck, name, cols)?;
            ensure!(rows == n, TrainingState, "training state `{name}` has {rows} rows, expected {n}");
            dst[..n * cols].copy_from_slice(&v);
            Ok(())
        };
        fill("replay.obs", o, &mut r.obs)?;
        fill("replay.act", a, &mut r.act)?;
        fill("replay.rew", 1, &mut r.rew)?;
        fill("replay.next_obs", o, &mut r.next_obs)?;
        fill("replay.term", 1, &mut r.term)?;
        r.len = n;
        r.next = state.replay_next % r.cap;
        Ok(sac)
    }

    fn plain_actor(&mut self) -> &Mlp {
        if self.actor_plain.is_none() {
            self.actor_plain = Some(self.actor.valid());
        }
        self.actor_plain.as_ref().expect("just set")
    }

    fn noise(&mut self, rows: usize) -> Vec<f32> {
        (0..rows * self.act_dim).map(|_| StandardNormal.sample(&mut self.rng)).collect()
    }

    /// Current α.
    pub fn alpha(&self) -> f64 {
        match &self.fused {
            Some(fused) => f64::from(fused.log_alpha[0]).exp(),
            None => scalar(self.log_alpha.value.val()).exp(),
        }
    }

    /// One gradient update on a sampled minibatch; public for the benchmark.
    pub fn update_once(&mut self, step: u64) -> UpdateStats {
        let (b, od, ad) = (self.h.batch_size, self.obs_dim, self.act_dim);
        let idx: Vec<usize> = (0..b).map(|_| self.rng.random_range(0..self.replay.len)).collect();
        let norm_rows = |src: &[f32], norm: &RunningNorm| -> Vec<f32> {
            idx.iter().flat_map(|&i| norm.apply(&src[i * od..(i + 1) * od])).collect()
        };
        let obs = norm_rows(&self.replay.obs, &self.norm);
        let next_obs = norm_rows(&self.replay.next_obs, &self.norm);
        let act: Vec<f32> = idx.iter().flat_map(|&i| self.replay.act[i * ad..(i + 1) * ad].iter().copied()).collect();
        let rew: Vec<f32> = idx.iter().map(|&i| self.replay.rew[i]).collect();
        let not_term: Vec<f32> = idx.iter().map(|&i| 1.0 - self.replay.term[i]).collect();
        let lr = self.learning_rate(step);
        let alpha = self.alpha();
        let d = networks::train_device();
        // Both noises first, in the order the sequential update drew them (nothing else draws between).
        let noise_next = self.noise(b);
        let noise = self.noise(b);
        let (gamma, target_entropy) = (self.gamma, self.target_entropy);
        if let Some(fused) = self.fused.as_mut() {
            let batch = SacBatch { obs: &obs, actions: &act, rewards: &rew, not_terminated: &not_term, next_obs: &next_obs, noise_next: &noise_next, noise: &noise, rows: b };
            let terms = SacTerms { alpha, gamma, target_entropy, lr, tau: self.h.tau, concurrent: self.h.concurrent_actor_update };
            let out = fused.update(&batch, terms);
            self.updates_done += 1;
            return UpdateStats {
                policy_loss: out.actor_loss,
                value_loss: out.critic_loss,
                entropy: out.entropy,
                value_mean: out.q_mean,
                value_target_mean: out.y_mean,
                entropy_coef: alpha,
            };
        }
        let actor_plain = self.plain_actor().clone();
        let x = tensor2(obs, b, od, &d);
        let batch = CriticBatch { x: x.clone(), act, rew, not_term, next_obs, noise_next };
        let Sac { critics, critic_opt, targets, actor, actor_opt, log_alpha, alpha_opt, .. } = self;
        let (critic, actor_out) = if self.h.concurrent_actor_update {
            // ML-Agents' order: the actor and α step see the critics from before this update's critic
            // step, so the two steps are independent and run on two compute threads.
            let critics_before = critics.clone().no_grad();
            rayon::join(
                || critic_step(critics, critic_opt, targets, &actor_plain, batch, lr, alpha, gamma),
                || actor_step(actor, actor_opt, log_alpha, alpha_opt, critics_before, x, noise, lr, alpha, target_entropy),
            )
        } else {
            // SB3's order: critic step first, then the actor and α step against the updated critics.
            let critic = critic_step(critics, critic_opt, targets, &actor_plain, batch, lr, alpha, gamma);
            let critics_after = critics.clone().no_grad();
            (critic, actor_step(actor, actor_opt, log_alpha, alpha_opt, critics_after, x, noise, lr, alpha, target_entropy))
        };
        self.actor_plain = None;

        // Polyak update of the targets.
        let online = self.critics.valid();
        self.targets.q1.soft_update_from(&online.q1, self.h.tau);
        self.targets.q2.soft_update_from(&online.q2, self.h.tau);
        self.updates_done += 1;
        UpdateStats {
            policy_loss: actor_out.loss,
            value_loss: critic.loss,
            entropy: actor_out.entropy,
            value_mean: critic.q_mean,
            value_target_mean: critic.y_mean,
            entropy_coef: alpha,
        }
    }

    /// Fills the replay buffer with random transitions (for the benchmark).
    pub fn fill_random(&mut self, n: usize) {
        for _ in 0..n {
            let o: Vec<f32> = (0..self.obs_dim).map(|_| self.rng.random_range(-1.0..1.0)).collect();
            let a: Vec<f32> = (0..self.act_dim).map(|_| self.rng.random_range(-1.0..1.0)).collect();
            let r = self.rng.random_range(-1.0..0.0);
            self.push(&o, &a, r, &o.clone(), false);
        }
    }

    fn push(&mut self, obs: &[f32], act: &[f32], rew: f32, next_obs: &[f32], terminated: bool) {
        let (od, ad, i) = (self.obs_dim, self.act_dim, self.replay.next);
        let r = &mut self.replay;
        r.obs[i * od..(i + 1) * od].copy_from_slice(obs);
        r.act[i * ad..(i + 1) * ad].copy_from_slice(act);
        r.rew[i] = rew;
        r.next_obs[i * od..(i + 1) * od].copy_from_slice(next_obs);
        r.term[i] = if terminated { 1.0 } else { 0.0 };
        r.next = (i + 1) % r.cap;
        r.len = (r.len + 1).min(r.cap);
    }
}

/// One update's minibatch as the critic step needs it (observations normalised).
struct CriticBatch {
    x: Tensor<2>,
    act: Vec<f32>,
    rew: Vec<f32>,
    not_term: Vec<f32>,
    next_obs: Vec<f32>,
    noise_next: Vec<f32>,
}

/// What one critic step reports.
struct CriticStepped {
    loss: f64,
    q_mean: f64,
    y_mean: f64,
}

/// What one actor and α step reports.
struct ActorStepped {
    loss: f64,
    entropy: f64,
}

/// The critic step: the target y on the plain device (no graph), then one Adam step on ½ Σ_i MSE(Q_i, y).
#[allow(clippy::too_many_arguments)]
fn critic_step(
    critics: &mut TwinQ,
    opt: &mut ModuleOptimizer,
    targets: &TwinQ,
    actor_plain: &Mlp,
    batch: CriticBatch,
    lr: f64,
    alpha: f64,
    gamma: f64,
) -> CriticStepped {
    let (critic_loss, q_mean, y_mean) = critic_loss(critics, targets, actor_plain, batch, alpha, gamma);
    let loss = scalar(critic_loss.clone());
    let grads = GradientsParams::from_grads(critic_loss.backward(), &*critics);
    let stepped = std::mem::replace(critics, empty_twin());
    *critics = opt.step(lr, stepped, grads);
    CriticStepped { loss, q_mean, y_mean }
}

/// The critic step's loss ½ Σ_i MSE(Q_i, y) (with its graph), mean Q1 and mean y.
fn critic_loss(critics: &TwinQ, targets: &TwinQ, actor_plain: &Mlp, batch: CriticBatch, alpha: f64, gamma: f64) -> (Tensor<1>, f64, f64) {
    let CriticBatch { x, act, rew, not_term, next_obs, noise_next } = batch;
    let b = rew.len();
    let (od, ad) = (next_obs.len() / b, act.len() / b);
    let (p, d) = (plain_device(), networks::train_device());
    let next_x = tensor2(next_obs, b, od, &p);
    let (next_a, next_lp) = sample_squashed(actor_plain, next_x.clone(), tensor2(noise_next, b, ad, &p), ad);
    let (t1, t2) = targets.forward(Tensor::cat(vec![next_x, next_a], 1));
    let soft_q = t1.min_pair(t2) - next_lp.mul_scalar(alpha);
    let y = tensor2(rew, b, 1, &p) + tensor2(not_term, b, 1, &p) * soft_q.mul_scalar(gamma);
    let y_mean = scalar(y.clone().mean());
    let y = Tensor::<2>::from_data(y.into_data(), &d);
    let sa = Tensor::cat(vec![x, tensor2(act, b, ad, &d)], 1);
    let (q1, q2) = critics.forward(sa);
    let q_mean = scalar(q1.clone().detach().mean());
    let critic_loss = ((q1 - y.clone()).powi_scalar(2).mean() + (q2 - y).powi_scalar(2).mean()).mul_scalar(0.5);
    (critic_loss, q_mean, y_mean)
}

/// The actor and α step from one sample of π(s), against `critics` (a frozen copy: their weights get no
/// gradient, which saves the backward pass their weight gradients would cost and changes no bit).
#[allow(clippy::too_many_arguments)]
fn actor_step(
    actor: &mut Mlp,
    actor_opt: &mut ModuleOptimizer,
    log_alpha: &mut LogAlpha,
    alpha_opt: &mut ModuleOptimizer,
    critics: TwinQ,
    x: Tensor<2>,
    noise: Vec<f32>,
    lr: f64,
    alpha: f64,
    target_entropy: f64,
) -> ActorStepped {
    let p = plain_device();
    let (actor_loss, alpha_loss, lp_detached) = actor_losses(actor, log_alpha, critics, x, noise, alpha, target_entropy);
    let mut grads = (actor_loss.clone() + alpha_loss).backward();
    let actor_grads = GradientsParams::from_module(&mut grads, &*actor);
    let alpha_grads = GradientsParams::from_module(&mut grads, &*log_alpha);
    let stepped = std::mem::replace(actor, Mlp { layers: Vec::new(), activation: Activation::Relu });
    *actor = actor_opt.step(lr, stepped, actor_grads);
    let la = std::mem::replace(log_alpha, LogAlpha { value: Param::from_tensor(Tensor::zeros([1], &p)) });
    *log_alpha = alpha_opt.step(lr, la, alpha_grads);
    ActorStepped { loss: scalar(actor_loss), entropy: -scalar(lp_detached.mean()) }
}

/// The actor loss mean(α log π − min Q) and the α loss (with their graphs), and log π detached.
fn actor_losses(actor: &Mlp, log_alpha: &LogAlpha, critics: TwinQ, x: Tensor<2>, noise: Vec<f32>, alpha: f64, target_entropy: f64) -> (Tensor<1>, Tensor<1>, Tensor<2>) {
    let b = x.dims()[0];
    let ad = noise.len() / b;
    let d = networks::train_device();
    let (a_pi, lp) = sample_squashed(actor, x.clone(), tensor2(noise, b, ad, &d), ad);
    let (qp1, qp2) = critics.forward(Tensor::cat(vec![x, a_pi], 1));
    let actor_loss = (lp.clone().mul_scalar(alpha) - qp1.min_pair(qp2)).mean();
    let lp_detached = lp.detach();
    let alpha_loss = (log_alpha.value.val().unsqueeze::<2>().expand([b, 1]) * lp_detached.clone().add_scalar(target_entropy)).mean().neg();
    (actor_loss, alpha_loss, lp_detached)
}

fn empty_twin() -> TwinQ {
    TwinQ { q1: Mlp { layers: Vec::new(), activation: Activation::Relu }, q2: Mlp { layers: Vec::new(), activation: Activation::Relu } }
}

impl Algorithm for Sac {
    fn act(&mut self, obs: &[Vec<f32>], total_steps: u64) -> Vec<Vec<f32>> {
        let start = *self.start_step.get_or_insert(total_steps);
        self.norm.update(obs);
        let actions: Vec<Vec<f32>> = if total_steps < start + self.h.buffer_init_steps {
            uniform_actions(&mut self.rng, obs.len(), self.act_dim)
        } else {
            let noise = self.noise(obs.len());
            match &self.fused {
                Some(fused) => {
                    let normed: Vec<f32> = obs.iter().flat_map(|o| self.norm.apply(o)).collect();
                    fused.sample(&normed, &noise, obs.len()).chunks(self.act_dim).map(<[f32]>::to_vec).collect()
                }
                None => {
                    let actor = self.plain_actor().clone();
                    squashed_actions(&actor, &self.norm, obs, noise, self.act_dim)
                }
            }
        };
        self.last_obs = obs.to_vec();
        self.last_actions = actions.clone();
        actions
    }

    fn observe(&mut self, steps: &[BatchedStep], total_steps: u64) -> Option<UpdateStats> {
        let obs = std::mem::take(&mut self.last_obs);
        let acts = std::mem::take(&mut self.last_actions);
        for (i, s) in steps.iter().enumerate() {
            let next = s.final_obs.as_ref().unwrap_or(&s.step.obs);
            let r = (f64::from(s.step.reward) * self.reward_scale) as f32;
            self.push(&obs[i], &acts[i], r, next, s.step.terminated);
        }
        let start = self.start_step.unwrap_or(0);
        let since = total_steps.saturating_sub(start);
        if since < self.h.buffer_init_steps.max(1) || self.replay.len < self.h.batch_size.min(self.replay.cap) {
            return None;
        }
        let due = ((since - self.h.buffer_init_steps) as f64 / self.h.steps_per_update).floor() as u64;
        self.pending = Some((due, total_steps));
        if self.h.overlap_env_steps {
            return None;
        }
        self.run_pending_updates()
    }

    fn overlaps_env_steps(&self) -> bool {
        self.h.overlap_env_steps
    }

    fn run_pending_updates(&mut self) -> Option<UpdateStats> {
        let (due, step) = self.pending.take()?;
        let (mut sum, mut k) = (UpdateStats::default(), 0u64);
        while self.updates_done < due {
            sum.accumulate(&self.update_once(step));
            k += 1;
        }
        (k > 0).then(|| sum.divided(k as f64))
    }

    fn learning_rate(&self, step: u64) -> f64 {
        self.h.learning_rate_schedule.value(self.h.learning_rate, LR_FLOOR, step, self.max_steps)
    }

    fn deterministic(&mut self, obs: &[Vec<f32>]) -> Vec<Vec<f32>> {
        let n = obs.len();
        let normed: Vec<f32> = obs.iter().flat_map(|o| self.norm.apply(o)).collect();
        if let Some(fused) = &self.fused {
            return fused.deterministic(&normed, n).chunks(self.act_dim).map(<[f32]>::to_vec).collect();
        }
        let actor = self.plain_actor().clone();
        let out = to_vec(actor.forward(tensor2(normed, n, self.obs_dim, &plain_device())));
        out.chunks(2 * self.act_dim).map(|c| c[..self.act_dim].iter().map(|m| m.tanh()).collect()).collect()
    }

    fn checkpoint(&self, mut meta: CheckpointMeta) -> Checkpoint {
        meta.algo = "sac".into();
        meta.behavior = self.behavior.clone();
        let mut ck = Checkpoint::new(meta, self.norm.clone());
        let [actor, q1, q2, target1, target2] = self.exported();
        ck.put_layers("actor", &actor);
        ck.put_layers("q1", &q1);
        ck.put_layers("q2", &q2);
        ck.put_layers("q_target1", &target1);
        ck.put_layers("q_target2", &target2);
        let log_alpha = self.fused.as_ref().map_or_else(|| to_vec(self.log_alpha.value.val()), |f| f.log_alpha.clone());
        ck.put("log_alpha", vec![1], log_alpha);
        // The training state (crate::resume).
        let r = &self.replay;
        let (n, od, ad) = (r.len, self.obs_dim, self.act_dim);
        resume::put_array(&mut ck, "replay.obs", n, od, r.obs[..n * od].to_vec());
        resume::put_array(&mut ck, "replay.act", n, ad, r.act[..n * ad].to_vec());
        resume::put_array(&mut ck, "replay.rew", n, 1, r.rew[..n].to_vec());
        resume::put_array(&mut ck, "replay.next_obs", n, od, r.next_obs[..n * od].to_vec());
        resume::put_array(&mut ck, "replay.term", n, 1, r.term[..n].to_vec());
        resume::put_optimizer(&mut ck, "actor_adam", &self.actor_opt);
        resume::put_optimizer(&mut ck, "critic_adam", &self.critic_opt);
        resume::put_optimizer(&mut ck, "alpha_adam", &self.alpha_opt);
        let fused_adam_times = self.fused.as_ref().map(|fused| {
            let states = fused.adam_states();
            let mut times = [0; 3];
            for (k, (name, (time, first, second))) in ["actor", "critic", "alpha"].into_iter().zip(states).enumerate() {
                resume::put_array(&mut ck, &format!("fused_{name}_adam.first"), first.len(), 1, first);
                resume::put_array(&mut ck, &format!("fused_{name}_adam.second"), second.len(), 1, second);
                times[k] = time;
            }
            times
        });
        let state = SacState {
            rng: resume::RngState::of(&self.rng),
            updates_done: self.updates_done,
            pending: self.pending,
            start_step: self.start_step,
            replay_len: r.len,
            replay_next: r.next,
            actor_ids: resume::param_ids(&self.actor),
            critic_ids: resume::param_ids(&self.critics),
            log_alpha_ids: resume::param_ids(&self.log_alpha),
            fused_adam_times,
        };
        resume::set_part(&mut ck, true, serde_json::to_value(state).expect("plain data serialises"));
        ck
    }
}


/// Uniform random actions in [-1, 1] (SAC's `buffer_init_steps`).
fn uniform_actions(rng: &mut ChaCha8Rng, rows: usize, act_dim: usize) -> Vec<Vec<f32>> {
    (0..rows).map(|_| (0..act_dim).map(|_| rng.random_range(-1.0f32..1.0)).collect()).collect()
}

/// Actions sampled from the squashed Gaussian policy for raw observations `obs` with standard
/// normal `noise` (`obs.len() × act_dim`).
fn squashed_actions(actor: &Mlp, norm: &RunningNorm, obs: &[Vec<f32>], noise: Vec<f32>, act_dim: usize) -> Vec<Vec<f32>> {
    let n = obs.len();
    let od = obs.first().map(Vec::len).unwrap_or(0);
    let normed: Vec<f32> = obs.iter().flat_map(|o| norm.apply(o)).collect();
    let p = plain_device();
    let (a, _) = sample_squashed(actor, tensor2(normed, n, od, &p), tensor2(noise, n, act_dim, &p), act_dim);
    to_vec(a).chunks(act_dim).map(|c| c.to_vec()).collect()
}

/// What a SAC rollout worker's weights carry besides the actor and the normaliser.
#[derive(Serialize, Deserialize)]
struct ExplorerState {
    /// Uniform random actions below this many environment steps (the learner's `buffer_init_steps`).
    random_until: u64,
}

/// A SAC rollout worker's exploration: the actor and normaliser of the newest weights it received and
/// its own RNG (asynchronous SAC does not replay the learner's noise).
pub struct SacExplorer {
    actor: Mlp,
    norm: RunningNorm,
    rng: ChaCha8Rng,
    act_dim: usize,
    random_until: u64,
}

impl SacExplorer {
    /// An explorer acting with the weights `ck` ([`Sac::worker_checkpoint`]) and noise from `seed`.
    pub fn new(ck: &Checkpoint, seed: u64) -> crate::Result<Self> {
        let mut e = SacExplorer {
            actor: Mlp { layers: Vec::new(), activation: Activation::Relu },
            norm: ck.norm.clone(),
            rng: ChaCha8Rng::seed_from_u64(seed ^ 0x5341_4357),
            act_dim: ck.meta.action_dim,
            random_until: 0,
        };
        e.set_weights(ck)?;
        Ok(e)
    }

    /// Acts with newer weights from now on (the RNG goes on).
    pub fn set_weights(&mut self, ck: &Checkpoint) -> crate::Result<()> {
        let (o, a) = (ck.meta.obs_dim, ck.meta.action_dim);
        self.actor = Mlp::import(&ck.get_layers("actor", o, 2 * a)?, ck.activation(), &plain_device());
        self.norm = ck.norm.clone();
        self.act_dim = a;
        let state = resume::get_part::<ExplorerState>(ck, true)?.ok_or_else(|| crate::Error::Checkpoint("policy weights lack the exploration state".into()))?;
        self.random_until = state.random_until;
        Ok(())
    }

    /// Exploration actions for `obs` when the whole run has made `total_steps` environment steps.
    pub fn act(&mut self, obs: &[Vec<f32>], total_steps: u64) -> Vec<Vec<f32>> {
        if total_steps < self.random_until {
            return uniform_actions(&mut self.rng, obs.len(), self.act_dim);
        }
        let noise = (0..obs.len() * self.act_dim).map(|_| StandardNormal.sample(&mut self.rng)).collect();
        squashed_actions(&self.actor, &self.norm, obs, noise, self.act_dim)
    }
}

impl Sac {
    /// What a rollout worker acts with: the actor, the normaliser and when random exploration ends.
    pub fn worker_checkpoint(&self, meta: CheckpointMeta) -> Checkpoint {
        let mut meta = meta;
        meta.algo = "sac".into();
        meta.behavior = self.behavior.clone();
        let mut ck = Checkpoint::new(meta, self.norm.clone());
        let [actor, ..] = self.exported();
        ck.put_layers("actor", &actor);
        let random_until = self.start_step.unwrap_or(0) + self.h.buffer_init_steps;
        resume::set_part(&mut ck, true, serde_json::to_value(ExplorerState { random_until }).expect("plain data serialises"));
        ck
    }

    /// Sets the run's first step if no checkpoint did (the distributed learner never calls `act`).
    pub fn begin_at(&mut self, step: u64) {
        self.start_step.get_or_insert(step);
    }

    /// The distributed learner's intake of one time step of a worker's environments: stores the
    /// transitions (`obs` raw, the actions the environments got, then `steps`) and makes the updates
    /// now due, exactly as `act` + `observe` would in process.
    pub fn ingest(&mut self, obs: &[Vec<f32>], actions: &[Vec<f32>], steps: &[BatchedStep], total_steps: u64) -> Option<UpdateStats> {
        self.norm.update(obs);
        self.last_obs = obs.to_vec();
        self.last_actions = actions.to_vec();
        let overlapped = self.observe(steps, total_steps);
        // `overlap_env_steps` does not apply here: the updates are made as the steps come in.
        overlapped.or_else(|| self.run_pending_updates())
    }

    /// Gradient updates made so far.
    pub fn updates_done(&self) -> u64 {
        self.updates_done
    }

    /// Actor, critics and targets as checkpoints store them, from whichever learner holds them.
    fn exported(&self) -> [Vec<PlainLinear>; 5] {
        match &self.fused {
            Some(f) => [f.actor.to_plain(), f.q1.to_plain(), f.q2.to_plain(), f.target1.to_plain(), f.target2.to_plain()],
            None => {
                let critics = self.critics.valid();
                [self.actor.valid().export(), critics.q1.export(), critics.q2.export(), self.targets.q1.export(), self.targets.q2.export()]
            }
        }
    }
}

#[cfg(test)]
mod fused_tests {
    //! The fused SAC learner ([`crate::fused_sac`]) against burn's autodiff and optimizer on the same
    //! networks.
    use super::*;
    use crate::config::Trainer;
    use crate::checkpoint::CheckpointMeta;
    use crate::fused::test_support::{assert_close, layer_grads};

    fn learner(activation: &str, concurrent: bool, fused: bool) -> Sac {
        let text = format!(
            "behaviors:\n  b:\n    trainer_type: sac\n    hyperparameters: {{batch_size: 37, buffer_size: 512, init_entcoef: 0.3, target_entropy: 0.5, concurrent_actor_update: {concurrent}, fused_learner: {fused}}}\n    network_settings: {{hidden_units: 16, num_layers: 2, activation: {activation}}}\n    reward_signals: {{extrinsic: {{gamma: 0.97, strength: 1.0}}}}\n"
        );
        let behavior = crate::config::parse_config(&text, "test").expect("valid");
        let Trainer::Sac(h) = &behavior.trainer else { unreachable!() };
        let mut sac = Sac::new(&behavior, h, 5, 2, 7);
        sac.fill_random(300);
        // Some terminal transitions, so the (1 − d) factor is exercised.
        for i in (0..300).step_by(7) {
            sac.replay.term[i] = 1.0;
        }
        sac
    }

    fn fused_of(sac: &Sac) -> FusedSac {
        let [actor, q1, q2, t1, t2] = sac.exported();
        FusedSac::new(&actor, [&q1, &q2], [&t1, &t2], to_vec(sac.log_alpha.value.val())[0], sac.actor.activation)
    }

    /// Targets that differ from the critics (a fresh learner's are equal), so the test sees which is used.
    fn move_targets(sac: &mut Sac) {
        for mlp in [&mut sac.targets.q1, &mut sac.targets.q2] {
            for l in &mut mlp.layers {
                l.weight = Param::from_tensor(l.weight.val().mul_scalar(0.9).add_scalar(0.01)).set_require_grad(false);
            }
        }
    }

    struct Data {
        obs: Vec<f32>,
        act: Vec<f32>,
        rew: Vec<f32>,
        not_term: Vec<f32>,
        next_obs: Vec<f32>,
        noise_next: Vec<f32>,
        noise: Vec<f32>,
    }

    fn data(rows: usize) -> Data {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let mut normal = |n: usize, s: f32| -> Vec<f32> { (0..n).map(|_| { let z: f64 = StandardNormal.sample(&mut rng); s * z as f32 }).collect() };
        let act = normal(rows * 2, 0.5).into_iter().map(f32::tanh).collect();
        Data {
            obs: normal(rows * 5, 1.0),
            act,
            rew: normal(rows, 1.0),
            not_term: (0..rows).map(|i| if i % 5 == 0 { 0.0 } else { 1.0 }).collect(),
            next_obs: normal(rows * 5, 1.0),
            noise_next: normal(rows * 2, 1.0),
            noise: normal(rows * 2, 1.0),
        }
    }

    #[test]
    fn fused_sac_gradients_match_burns() {
        let rows = 37;
        for activation in ["relu", "swish", "tanh"] {
            let mut sac = learner(activation, false, false);
            move_targets(&mut sac);
            let fused = fused_of(&sac);
            let dt = data(rows);
            let (alpha, gamma, te) = (0.3f64, 0.97f64, 0.5f64);
            let d = networks::train_device();

            // Critics.
            let batch = CriticBatch {
                x: tensor2(dt.obs.clone(), rows, 5, &d),
                act: dt.act.clone(),
                rew: dt.rew.clone(),
                not_term: dt.not_term.clone(),
                next_obs: dt.next_obs.clone(),
                noise_next: dt.noise_next.clone(),
            };
            let (loss, q_mean, y_mean) = critic_loss(&sac.critics, &sac.targets, &sac.actor.valid(), batch, alpha, gamma);
            let their_loss = scalar(loss.clone());
            let grads = GradientsParams::from_grads(loss.backward(), &sac.critics);
            let mut theirs = Vec::new();
            layer_grads(&grads, &sac.critics.q1, &mut theirs);
            layer_grads(&grads, &sac.critics.q2, &mut theirs);
            let sb = crate::fused_sac::SacBatch {
                obs: &dt.obs,
                actions: &dt.act,
                rewards: &dt.rew,
                not_terminated: &dt.not_term,
                next_obs: &dt.next_obs,
                noise_next: &dt.noise_next,
                noise: &dt.noise,
                rows,
            };
            let ours = fused.critic_gradients(&sb, alpha as f32, gamma as f32);
            assert_eq!(ours.grads.len(), theirs.len());
            for (i, (a, b)) in ours.grads.iter().zip(&theirs).enumerate() {
                assert_close(&format!("{activation}: critic parameter {i}"), a, b, 2e-5);
            }
            for (what, a, b) in [("critic loss", ours.loss, their_loss), ("mean Q", ours.q_mean, q_mean), ("mean y", ours.y_mean, y_mean)] {
                assert!((a - b).abs() <= 1e-5 * (1.0 + b.abs()), "{activation}: {what} {a} against {b}");
            }

            // Actor and α, against the critics frozen.
            let (actor_loss, alpha_loss, lp) = actor_losses(&sac.actor, &sac.log_alpha, sac.critics.clone().no_grad(), tensor2(dt.obs.clone(), rows, 5, &d), dt.noise.clone(), alpha, te);
            let (their_loss, their_entropy) = (scalar(actor_loss.clone()), -scalar(lp.mean()));
            let mut grads = (actor_loss + alpha_loss).backward();
            let actor_grads = GradientsParams::from_module(&mut grads, &sac.actor);
            let alpha_grads = GradientsParams::from_module(&mut grads, &sac.log_alpha);
            let mut theirs = Vec::new();
            layer_grads(&actor_grads, &sac.actor, &mut theirs);
            let their_alpha = to_vec(alpha_grads.get::<1>(sac.log_alpha.value.id).expect("log α gradient"))[0];
            let ours = fused.actor_gradients([&fused.q1, &fused.q2], &dt.obs, &dt.noise, rows, alpha as f32, te as f32);
            for (i, (a, b)) in ours.grads.iter().zip(&theirs).enumerate() {
                assert_close(&format!("{activation}: actor parameter {i}"), a, b, 2e-5);
            }
            assert!((ours.log_alpha - their_alpha).abs() <= 1e-5 * (1.0 + their_alpha.abs()), "{activation}: log α gradient {} against {their_alpha}", ours.log_alpha);
            assert!((ours.loss - their_loss).abs() <= 1e-5 * (1.0 + their_loss.abs()), "{activation}: actor loss {} against {their_loss}", ours.loss);
            assert!((ours.entropy - their_entropy).abs() <= 1e-5 * (1.0 + their_entropy.abs()), "{activation}: entropy");
        }
    }

    #[test]
    fn fused_sac_updates_match_burns() {
        // Three whole updates (critics, actor, α, targets) in both orders, from the same replay and RNG.
        for concurrent in [false, true] {
            let mut burn = learner("relu", concurrent, false);
            let mut fused = learner("relu", concurrent, true);
            for step in 0..3 {
                let (a, b) = (burn.update_once(step), fused.update_once(step));
                assert!((a.value_loss - b.value_loss).abs() <= 1e-4 * (1.0 + a.value_loss.abs()), "critic loss {a:?} against {b:?}");
                assert!((a.policy_loss - b.policy_loss).abs() <= 1e-4 * (1.0 + a.policy_loss.abs()), "actor loss {a:?} against {b:?}");
            }
            for (k, (a, b)) in burn.exported().iter().zip(fused.exported().iter()).enumerate() {
                for (la, lb) in a.iter().zip(b) {
                    assert_close(&format!("concurrent {concurrent}: network {k} weights"), &lb.weight, &la.weight, 1e-5);
                    assert_close(&format!("concurrent {concurrent}: network {k} biases"), &lb.bias, &la.bias, 1e-5);
                }
            }
            assert!((burn.alpha() - fused.alpha()).abs() < 1e-6, "α {} against {}", burn.alpha(), fused.alpha());
        }
    }

    #[test]
    fn resuming_with_the_other_learner_is_an_error_naming_the_key() {
        let meta = |sac: &Sac| CheckpointMeta { algo: String::new(), env_kind: "test".into(), obs_set: "test".into(), obs_dim: 5, action_dim: 2, step: 3, behavior: sac.behavior.clone() };
        for (made_fused, resumed_fused) in [(true, false), (false, true)] {
            let mut made = learner("relu", false, made_fused);
            made.update_once(0);
            let ck = made.checkpoint(meta(&made));
            let other = learner("relu", false, resumed_fused);
            let Err(e) = Sac::from_checkpoint(&ck, &other.behavior, &other.h, 7) else { panic!("resumed a {made_fused} run with fused_learner {resumed_fused}") };
            assert!(e.to_string().contains("fused_learner"), "{e}");
        }
        // The same learner resumes, with the fused Adam moments.
        let mut made = learner("relu", false, true);
        made.update_once(0);
        let ck = made.checkpoint(meta(&made));
        let mut resumed = Sac::from_checkpoint(&ck, &made.behavior, &made.h, 7).expect("resumes");
        assert_eq!(made.update_once(1), resumed.update_once(1));
    }

    #[test]
    fn fused_sac_gives_the_same_bits_on_one_thread_or_two() {
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("pool");
            let mut sac = learner("relu", true, true);
            pool.install(|| (0..3).for_each(|s| { sac.update_once(s); }));
            sac.exported().iter().flatten().flat_map(|l| l.weight.iter().chain(&l.bias).map(|x| x.to_bits())).collect::<Vec<u32>>()
        };
        assert_eq!(run(1), run(2));
    }
}
