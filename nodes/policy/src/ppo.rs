//! Proximal policy optimisation (Schulman et al. 2017) with ML-Agents' semantics, in one file.
//!
//! * Policy: Gaussian with a state-independent log-std (ML-Agents' PPO: `conditional_sigma: false`,
//!   no tanh squash); the sampled action is clipped to [-1, 1] for the environment (ML-Agents clips
//!   to ±3 and divides by 3; we clip at ±1 as Stable-Baselines3 does, so a unit of action is a unit
//!   of command). Separate critic network (`shared_critic: false`).
//! * Rollout: `buffer_size` transitions over all environments, GAE(γ, λ) with bootstrapping on
//!   time-limit truncation (value of the final observation) and every `time_horizon` steps.
//! * Loss: clipped surrogate + `value_coef`·value loss − β·entropy, one Adam over both networks.
//!   Value clipping (ML-Agents' `trust_region_value_loss`: max of the clipped and unclipped squared
//!   errors, clipped by the same ε) is ON by default because ML-Agents does it; `clip_value: false`
//!   gives SB3's plain MSE. Advantages are normalised over the whole buffer (ML-Agents).
//! * Schedules: learning rate, β and ε decay linearly to 1e-10, 1e-5 and 0.1 at `max_steps`
//!   (ML-Agents' `DecayedValue` floors) or stay constant.
//! * Observation normalisation (running mean/var, `network_settings.normalize`): statistics are
//!   updated with each batch of observations before acting; normalised observations are stored, so
//!   the first epoch's ratio is exactly 1.
//! * Adam with ε = 1e-8 (PyTorch's default; burn's default is 1e-5). No gradient clipping unless
//!   `max_grad_norm` is set (then a global L2 norm over all parameters, like `clip_grad_norm_`).

use burn::module::{Module, Param};
use burn::optim::{AdamConfig, GradientsParams, ModuleOptimizer};
use burn::tensor::{Tensor, TensorData};
use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};
use sim_core::env::BatchedStep;

use crate::checkpoint::{Checkpoint, CheckpointMeta};
use crate::error::Error;
use crate::config::{Behavior, Schedule, Trainer};
use crate::fused::{FusedPpo, LossTerms, Minibatch};
use crate::networks::{self, clip_grad_norm, gaussian_log_prob, plain_device, scalar, tensor2, to_vec, Mlp, RunningNorm};
use crate::resume;
use crate::{Algorithm, UpdateStats};

/// PPO hyperparameters; field names are ML-Agents' (`hyperparameters:` block), defaults are the
/// paper's Table I where it gives them and ML-Agents' otherwise.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PpoHyperparameters {
    /// Minibatch size (Table I: 512).
    pub batch_size: usize,
    /// Transitions per update, over all environments (Table I: 4096).
    pub buffer_size: usize,
    /// Initial Adam learning rate (Table I: 1e-3).
    pub learning_rate: f64,
    /// Learning-rate schedule (Table I: linear).
    pub learning_rate_schedule: Schedule,
    /// Entropy coefficient β (Table I: 0.005).
    pub beta: f64,
    /// β schedule (ML-Agents: defaults to the learning-rate schedule).
    pub beta_schedule: Option<Schedule>,
    /// Surrogate clip ε (Table I: 0.2).
    pub epsilon: f64,
    /// ε schedule (ML-Agents: defaults to the learning-rate schedule).
    pub epsilon_schedule: Option<Schedule>,
    /// GAE λ (Table I: 0.95).
    pub lambd: f64,
    /// Passes over the buffer per update (Table I: 5).
    pub num_epoch: usize,
    /// Accepted for ML-Agents compatibility; must be false (separate critic).
    pub shared_critic: bool,
    /// Extension: clip the value loss like ML-Agents (default true).
    pub clip_value: bool,
    /// Extension: weight of the value loss (ML-Agents and SB3: 0.5).
    pub value_coef: f64,
    /// Extension: normalise advantages over the buffer (default true, ML-Agents).
    pub normalize_advantage: bool,
    /// Extension: global gradient-norm clip (default none, ML-Agents; SB3 uses 0.5).
    pub max_grad_norm: Option<f64>,
    /// Extension: initial log-std of the policy (ML-Agents and SB3: 0).
    pub log_std_init: f64,
    /// Extension: take each minibatch step with the hand-fused learner ([`crate::fused`]) instead of burn's
    /// autodiff (default false). Same loss, clipping and Adam; it rounds differently.
    pub fused_learner: bool,
}

impl Default for PpoHyperparameters {
    fn default() -> Self {
        PpoHyperparameters {
            batch_size: 512,
            buffer_size: 4096,
            learning_rate: 1e-3,
            learning_rate_schedule: Schedule::Linear,
            beta: 5e-3,
            beta_schedule: None,
            epsilon: 0.2,
            epsilon_schedule: None,
            lambd: 0.95,
            num_epoch: 5,
            shared_critic: false,
            clip_value: true,
            value_coef: 0.5,
            normalize_advantage: true,
            max_grad_norm: None,
            log_std_init: 0.0,
            fused_learner: false,
        }
    }
}

/// Floors of ML-Agents' linear schedules (`DecayedValue(..., min_value, max_steps)`).
pub const LR_FLOOR: f64 = 1e-10;
/// β floor.
pub const BETA_FLOOR: f64 = 1e-5;
/// ε floor.
pub const EPSILON_FLOOR: f64 = 0.1;
/// Adam ε (PyTorch's default, which ML-Agents and SB3 use).
pub const ADAM_EPSILON: f32 = 1e-8;

impl PpoHyperparameters {
    /// Checks ranges; the message names the key.
    pub fn validate(&self) -> crate::Result<()> {
        if self.batch_size == 0 || self.buffer_size < self.batch_size {
            fail!(Config, "batch_size ({}) must be positive and at most buffer_size ({})", self.batch_size, self.buffer_size);
        }
        if self.num_epoch == 0 {
            fail!(Config, "num_epoch must be positive");
        }
        if !(self.learning_rate > 0.0) || !(self.epsilon > 0.0) || !(0.0..=1.0).contains(&self.lambd) {
            fail!(Config, "learning_rate and epsilon must be positive, lambd in [0, 1]");
        }
        if self.shared_critic {
            fail!(Config, "shared_critic: true is not supported");
        }
        Ok(())
    }
}

/// Generalised advantage estimation over one sequence of steps.
///
/// `next_values[t]` is V(s_{t+1}) (the final observation's value for a truncated episode);
/// `terminated[t]` zeroes the bootstrap; `ends[t]` (episode over or trajectory cut) stops the
/// advantage from flowing back across t. Returns (advantages, returns = advantages + values).
pub fn gae(
    rewards: &[f32],
    values: &[f32],
    next_values: &[f32],
    terminated: &[bool],
    ends: &[bool],
    gamma: f64,
    lambda: f64,
) -> (Vec<f32>, Vec<f32>) {
    let n = rewards.len();
    let mut adv = vec![0.0f32; n];
    let mut running = 0.0f64;
    for t in (0..n).rev() {
        let bootstrap = if terminated[t] { 0.0 } else { gamma * f64::from(next_values[t]) };
        let delta = f64::from(rewards[t]) + bootstrap - f64::from(values[t]);
        if ends[t] {
            running = 0.0;
        }
        running = delta + gamma * lambda * running;
        adv[t] = running as f32;
    }
    let returns = adv.iter().zip(values).map(|(a, v)| a + v).collect();
    (adv, returns)
}

/// Actor (mean), state-independent log-std, and critic, optimised together.
#[derive(Module, Debug)]
pub struct PpoNets {
    /// obs → action mean.
    pub actor: Mlp,
    /// Log standard deviation per action component.
    pub log_std: Param<Tensor<1>>,
    /// obs → value.
    pub critic: Mlp,
}

impl PpoNets {
    /// The networks stored in a checkpoint, on the training device.
    fn from_checkpoint(ck: &Checkpoint, behavior: &Behavior) -> crate::Result<PpoNets> {
        let (o, a) = (ck.meta.obs_dim, ck.meta.action_dim);
        let device = networks::train_device();
        let act = behavior.network_settings.activation;
        Ok(PpoNets {
            actor: Mlp::import(&ck.get_layers("actor", o, a)?, act, &device),
            log_std: Param::from_tensor(Tensor::from_data(TensorData::new(ck.get("actor.log_std", &[a])?, [a]), &device)),
            critic: Mlp::import(&ck.get_layers("critic", o, 1)?, act, &device),
        })
    }
}

/// One stored step of one environment.
#[derive(Clone, Debug)]
struct Record {
    obs: Vec<f32>,
    action: Vec<f32>,
    log_prob: f32,
    value: f32,
    reward: f32,
    terminated: bool,
    done: bool,
    /// V(final obs) for a truncated step.
    final_value: Option<f32>,
}

/// Per-step scalars of a saved rollout: log π, V, reward, terminated, done, has final value, final value.
const ROLLOUT_SCALARS: usize = 7;

/// PPO's scalars in a checkpoint's training state.
#[derive(serde::Serialize, serde::Deserialize)]
struct PpoState {
    rng: resume::RngState,
    net_ids: Vec<u64>,
    rollout_lens: Vec<usize>,
    /// The fused learner's Adam step count (its moments are arrays); `None` for burn's optimizer.
    #[serde(default)]
    fused_adam_time: Option<i32>,
}

/// What `act` computed and `observe` needs, per environment acted for.
pub struct Acted {
    /// Normalised observations.
    pub obs: Vec<Vec<f32>>,
    /// Sampled actions (before clipping).
    pub actions: Vec<Vec<f32>>,
    /// log π(action).
    pub log_probs: Vec<f32>,
    /// V(observation).
    pub values: Vec<f32>,
}

/// One environment's step in a distributed rollout, as a worker reported it.
#[derive(Clone, Debug)]
pub struct WorkerStep {
    /// The observation acted on, raw.
    pub raw_obs: Vec<f32>,
    /// The sampled action (before clipping).
    pub action: Vec<f32>,
    /// log π(action).
    pub log_prob: f32,
    /// V(observation).
    pub value: f32,
    /// Unscaled reward.
    pub reward: f32,
    /// Ended by a terminal condition.
    pub terminated: bool,
    /// Ended by the time limit.
    pub truncated: bool,
    /// V(final observation) of a truncated episode.
    pub final_value: Option<f32>,
}

/// One environment's part of a distributed rollout.
#[derive(Clone, Debug)]
pub struct EnvRollout {
    /// Its steps in order.
    pub records: Vec<WorkerStep>,
    /// The observation after the last step.
    pub next_obs: Vec<f32>,
}

/// The PPO learner.
pub struct Ppo {
    h: PpoHyperparameters,
    gamma: f64,
    reward_scale: f64,
    max_steps: u64,
    time_horizon: usize,
    obs_dim: usize,
    act_dim: usize,
    nets: PpoNets,
    plain: Option<PpoNets>,
    optim: ModuleOptimizer,
    /// The hand-fused learner when `fused_learner` is set; it owns the parameters then, and `nets` is
    /// refreshed from it after every update.
    fused: Option<FusedPpo>,
    norm: RunningNorm,
    rng: ChaCha8Rng,
    steps_per_env: usize,
    rollout: Vec<Vec<Record>>,
    pending: Option<Acted>,
    behavior: Behavior,
}

impl Ppo {
    /// A fresh learner for `n_envs` environments.
    pub fn new(behavior: &Behavior, h: &PpoHyperparameters, obs_dim: usize, act_dim: usize, n_envs: usize, seed: u64) -> Self {
        let device = networks::train_device();
        let ns = &behavior.network_settings;
        // Actor, then critic: the order burn's lazy initialisation used to draw them in (shipped runs replay).
        let nets = networks::seeded_init(&device, seed, || PpoNets {
            actor: Mlp::new(obs_dim, ns.hidden_units, ns.num_layers, act_dim, ns.activation, &device),
            log_std: Param::from_tensor(Tensor::<1>::full([act_dim], h.log_std_init, &device)),
            critic: Mlp::new(obs_dim, ns.hidden_units, ns.num_layers, 1, ns.activation, &device),
        });
        Self::with_nets(behavior, h, nets, RunningNorm::new(obs_dim, ns.normalize), obs_dim, act_dim, n_envs, seed)
    }

    #[allow(clippy::too_many_arguments)]
    fn with_nets(behavior: &Behavior, h: &PpoHyperparameters, nets: PpoNets, norm: RunningNorm, obs_dim: usize, act_dim: usize, n_envs: usize, seed: u64) -> Self {
        let fused = h.fused_learner.then(|| {
            FusedPpo::new(&nets.actor.export(), to_vec(nets.log_std.val()), &nets.critic.export(), behavior.network_settings.activation)
        });
        Ppo {
            h: h.clone(),
            gamma: behavior.reward_signals.extrinsic.gamma,
            reward_scale: behavior.reward_signals.extrinsic.strength,
            max_steps: behavior.max_steps,
            time_horizon: behavior.time_horizon,
            obs_dim,
            act_dim,
            nets,
            plain: None,
            optim: AdamConfig::new().with_epsilon(ADAM_EPSILON).init(),
            fused,
            norm,
            rng: ChaCha8Rng::seed_from_u64(seed ^ 0x5050_4f00),
            steps_per_env: h.buffer_size.div_ceil(n_envs),
            rollout: vec![Vec::new(); n_envs],
            pending: None,
            behavior: behavior.clone(),
        }
    }

    /// Restores the networks and normalisation from a checkpoint and, when it carries a training state
    /// ([`crate::resume`]), the Adam moments, the RNG and the partial rollout, so training continues
    /// exactly; an older checkpoint without one starts with a fresh optimizer.
    pub fn from_checkpoint(ck: &Checkpoint, behavior: &Behavior, h: &PpoHyperparameters, n_envs: usize, seed: u64) -> crate::Result<Self> {
        let (o, a) = (ck.meta.obs_dim, ck.meta.action_dim);
        let nets = PpoNets::from_checkpoint(ck, behavior)?;
        let Some(state) = resume::get_part::<PpoState>(ck, true)? else {
            return Ok(Self::with_nets(behavior, h, nets, ck.norm.clone(), o, a, n_envs, seed));
        };
        let nets = resume::with_param_ids(nets, &state.net_ids)?;
        let mut ppo = Self::with_nets(behavior, h, nets, ck.norm.clone(), o, a, n_envs, seed);
        ppo.optim = resume::get_optimizer(ck, "adam", ppo.optim)?;
        match (ppo.fused.as_mut(), state.fused_adam_time) {
            (Some(fused), Some(time)) => {
                let (_, first) = resume::get_array(ck, "fused_adam.first", 1)?;
                let (_, second) = resume::get_array(ck, "fused_adam.second", 1)?;
                fused.set_adam_state(time, &first, &second)?;
            }
            (None, None) => {}
            (Some(_), None) => fail!(TrainingState, "the checkpoint's run did not use the fused learner; resume it without `fused_learner: true`"),
            (None, Some(_)) => fail!(TrainingState, "the checkpoint's run used the fused learner; resume it with `fused_learner: true`"),
        }
        ppo.rng = state.rng.restore()?;
        ensure!(state.rollout_lens.len() == n_envs, TrainingState, "training state has {} environments' rollouts, the run {n_envs}", state.rollout_lens.len());
        for (i, &n) in state.rollout_lens.iter().enumerate() {
            let (_, obs) = resume::get_array(ck, &format!("rollout{i}.obs"), o)?;
            let (_, actions) = resume::get_array(ck, &format!("rollout{i}.action"), a)?;
            let (_, scalars) = resume::get_array(ck, &format!("rollout{i}.scalars"), ROLLOUT_SCALARS)?;
            ensure!(obs.len() == n * o && actions.len() == n * a && scalars.len() == n * ROLLOUT_SCALARS, TrainingState, "training state rollout {i} is inconsistent");
            ppo.rollout[i] = (0..n)
                .map(|t| {
                    let c = &scalars[t * ROLLOUT_SCALARS..(t + 1) * ROLLOUT_SCALARS];
                    Record {
                        obs: obs[t * o..(t + 1) * o].to_vec(),
                        action: actions[t * a..(t + 1) * a].to_vec(),
                        log_prob: c[0],
                        value: c[1],
                        reward: c[2],
                        terminated: c[3] != 0.0,
                        done: c[4] != 0.0,
                        final_value: (c[5] != 0.0).then_some(c[6]),
                    }
                })
                .collect();
        }
        Ok(ppo)
    }

    fn plain_nets(&mut self) -> &PpoNets {
        if self.plain.is_none() {
            self.plain = Some(self.nets.valid());
        }
        self.plain.as_ref().expect("just set")
    }

    fn beta(&self, step: u64) -> f64 {
        self.h.beta_schedule.unwrap_or(self.h.learning_rate_schedule).value(self.h.beta, BETA_FLOOR, step, self.max_steps)
    }

    fn epsilon(&self, step: u64) -> f64 {
        self.h.epsilon_schedule.unwrap_or(self.h.learning_rate_schedule).value(self.h.epsilon, EPSILON_FLOOR, step, self.max_steps)
    }

    /// (means, values) for a batch of normalised observations, on the plain device.
    fn forward_plain(&mut self, norm_obs: &[Vec<f32>]) -> (Vec<f32>, Vec<f32>, Vec<f32>) {
        let n = norm_obs.len();
        if let Some(fused) = &self.fused {
            return fused.forward(&norm_obs.concat(), n);
        }
        let od = self.obs_dim;
        let nets = self.plain_nets();
        let x = tensor2(norm_obs.concat(), n, od, &plain_device());
        let mean = to_vec(nets.actor.forward(x.clone()));
        let value = to_vec(nets.critic.forward(x));
        let log_std = to_vec(nets.log_std.val());
        (mean, value, log_std)
    }

    fn values_of(&mut self, raw_obs: &[Vec<f32>]) -> Vec<f32> {
        let normed: Vec<Vec<f32>> = raw_obs.iter().map(|o| self.norm.apply(o)).collect();
        self.forward_plain(&normed).1
    }

    /// Acts for environments `first..first + obs.len()` of a set of `n_total` (in-process: all of
    /// them). The exploration noise is drawn for the whole set in environment order, so a rollout
    /// worker holding a share draws exactly the numbers the whole set would: synchronous distributed
    /// PPO equals in-process PPO. The normaliser is not updated here.
    pub fn act_rows(&mut self, obs: &[Vec<f32>], first: usize, n_total: usize) -> Vec<Vec<f32>> {
        let normed: Vec<Vec<f32>> = obs.iter().map(|o| self.norm.apply(o)).collect();
        let (mean, values, log_std) = self.forward_plain(&normed);
        let ad = self.act_dim;
        let ln_2pi = (2.0 * std::f64::consts::PI).ln();
        let mut actions = Vec::with_capacity(obs.len());
        let mut log_probs = Vec::with_capacity(obs.len());
        for g in 0..n_total {
            let mine = g >= first && g < first + obs.len();
            let mut a = Vec::with_capacity(ad);
            let mut lp = 0.0f64;
            for d in 0..ad {
                let z: f64 = StandardNormal.sample(&mut self.rng);
                if mine {
                    let ls = f64::from(log_std[d]);
                    a.push((f64::from(mean[(g - first) * ad + d]) + ls.exp() * z) as f32);
                    lp += -0.5 * z * z - ls - 0.5 * ln_2pi;
                }
            }
            if mine {
                actions.push(a);
                log_probs.push(lp as f32);
            }
        }
        let env_actions = actions.iter().map(|a| a.iter().map(|v| v.clamp(-1.0, 1.0)).collect()).collect();
        self.pending = Some(Acted { obs: normed, actions, log_probs, values });
        env_actions
    }

    /// What the last `act_rows` computed for the environments that then made `steps`, and V(final
    /// observation) of each episode the steps truncated.
    pub fn finish_step(&mut self, steps: &[BatchedStep]) -> (Acted, Vec<Option<f32>>) {
        let p = self.pending.take().expect("act before observe");
        let finals: Vec<(usize, Vec<f32>)> = steps
            .iter()
            .enumerate()
            .filter(|(_, s)| s.step.truncated && !s.step.terminated)
            .filter_map(|(i, s)| s.final_obs.clone().map(|o| (i, o)))
            .collect();
        let final_values = if finals.is_empty() {
            Vec::new()
        } else {
            self.values_of(&finals.iter().map(|(_, o)| o.clone()).collect::<Vec<_>>())
        };
        let per_env = (0..steps.len()).map(|i| finals.iter().position(|(j, _)| *j == i).map(|k| final_values[k])).collect();
        (p, per_env)
    }

    /// The distributed learner's update: the rollout its workers made with the policy whose
    /// normaliser was `acting_norm`, given per environment (`None` for environments whose worker was
    /// dropped). Replays what in-process acting does to the learner's state step by step (normaliser
    /// statistics, the exploration noise drawn for every environment), stores the rollout and, when
    /// it is complete, updates. Returns the update's statistics.
    pub fn ingest_rollout(&mut self, rollout: &[Option<EnvRollout>], acting_norm: &RunningNorm, step: u64) -> Option<UpdateStats> {
        let n_total = rollout.len();
        let steps = rollout.iter().flatten().map(|r| r.records.len()).max().unwrap_or(0);
        for t in 0..steps {
            let obs_t: Vec<Vec<f32>> = rollout.iter().flatten().filter_map(|r| r.records.get(t).map(|s| s.raw_obs.clone())).collect();
            self.norm.update(&obs_t);
            for _ in 0..n_total * self.act_dim {
                let _: f64 = StandardNormal.sample(&mut self.rng);
            }
            for (i, r) in rollout.iter().enumerate() {
                let Some(s) = r.as_ref().and_then(|r| r.records.get(t)) else { continue };
                self.rollout[i].push(Record {
                    obs: acting_norm.apply(&s.raw_obs),
                    action: s.action.clone(),
                    log_prob: s.log_prob,
                    value: s.value,
                    reward: (f64::from(s.reward) * self.reward_scale) as f32,
                    terminated: s.terminated,
                    done: s.terminated || s.truncated,
                    final_value: s.final_value,
                });
            }
        }
        if steps < self.steps_per_env {
            return None;
        }
        let next: Vec<Vec<f32>> = rollout.iter().map(|r| r.as_ref().map(|r| r.next_obs.clone()).unwrap_or_else(|| vec![0.0; self.obs_dim])).collect();
        Some(self.update(&next, step))
    }

    /// Environment steps per environment in one rollout (`buffer_size / num_envs`, rounded up).
    pub fn steps_per_env(&self) -> usize {
        self.steps_per_env
    }

    /// The normaliser in force.
    pub fn norm(&self) -> &RunningNorm {
        &self.norm
    }

    /// What a rollout worker acts with: the networks, the normaliser and the sampling RNG's position
    /// (no optimizer, no rollout).
    pub fn worker_checkpoint(&self, meta: CheckpointMeta) -> Checkpoint {
        let mut ck = self.checkpoint(meta).policy_only();
        let state = PpoState { rng: resume::RngState::of(&self.rng), net_ids: Vec::new(), rollout_lens: Vec::new(), fused_adam_time: None };
        resume::set_part(&mut ck, true, serde_json::to_value(state).expect("plain data serialises"));
        ck
    }

    /// A rollout worker's PPO (acting only) for `n_total` environments, from [`Ppo::worker_checkpoint`].
    pub fn for_worker(ck: &Checkpoint, behavior: &Behavior, h: &PpoHyperparameters, n_total: usize) -> crate::Result<Self> {
        let (o, a) = (ck.meta.obs_dim, ck.meta.action_dim);
        let nets = PpoNets::from_checkpoint(ck, behavior)?;
        let state = resume::get_part::<PpoState>(ck, true)?.ok_or_else(|| Error::Checkpoint(format!("policy weights lack the sampling RNG")))?;
        let mut ppo = Self::with_nets(behavior, h, nets, ck.norm.clone(), o, a, n_total, behavior.env_settings.seed);
        ppo.rng = state.rng.restore()?;
        Ok(ppo)
    }

    fn update(&mut self, next_raw_obs: &[Vec<f32>], step: u64) -> UpdateStats {
        // Bootstrap values for the last step of every environment's rollout.
        let last_values = self.values_of(next_raw_obs);
        let (mut obs, mut actions, mut old_logp, mut old_values, mut advs, mut rets) =
            (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for (env, recs) in self.rollout.iter().enumerate() {
            let n = recs.len();
            let rewards: Vec<f32> = recs.iter().map(|r| r.reward).collect();
            let values: Vec<f32> = recs.iter().map(|r| r.value).collect();
            let next_values: Vec<f32> = (0..n)
                .map(|t| match recs[t].final_value {
                    Some(v) => v,
                    None if t + 1 < n => recs[t + 1].value,
                    None => last_values[env],
                })
                .collect();
            let terminated: Vec<bool> = recs.iter().map(|r| r.terminated).collect();
            let ends: Vec<bool> = (0..n).map(|t| recs[t].done || (t + 1) % self.time_horizon == 0).collect();
            let (a, r) = gae(&rewards, &values, &next_values, &terminated, &ends, self.gamma, self.h.lambd);
            advs.extend(a);
            rets.extend(r);
            for rec in recs {
                obs.push(rec.obs.clone());
                actions.push(rec.action.clone());
                old_logp.push(rec.log_prob);
                old_values.push(rec.value);
            }
        }
        for r in &mut self.rollout {
            r.clear();
        }
        if self.h.normalize_advantage {
            let n = advs.len() as f64;
            let mean = advs.iter().map(|&a| f64::from(a)).sum::<f64>() / n;
            let std = (advs.iter().map(|&a| (f64::from(a) - mean).powi(2)).sum::<f64>() / n).sqrt();
            advs.iter_mut().for_each(|a| *a = ((f64::from(*a) - mean) / (std + 1e-8)) as f32);
        }

        let lr = self.learning_rate(step);
        let beta = self.beta(step);
        let eps = self.epsilon(step);
        let device = networks::train_device();
        let total = obs.len();
        let mut order: Vec<usize> = (0..total).collect();
        let (mut sum_p, mut sum_v, mut sum_e, mut batches) = (0.0, 0.0, 0.0, 0usize);
        for _ in 0..self.h.num_epoch {
            order.shuffle(&mut self.rng);
            for chunk in order.chunks(self.h.batch_size) {
                let b = chunk.len();
                let gather = |src: &[Vec<f32>]| chunk.iter().flat_map(|&i| src[i].iter().copied()).collect::<Vec<f32>>();
                let pick = |src: &[f32]| chunk.iter().map(|&i| src[i]).collect::<Vec<f32>>();
                if let Some(fused) = self.fused.as_mut() {
                    let (x, act, old_lp, old_v, adv, ret) = (gather(&obs), gather(&actions), pick(&old_logp), pick(&old_values), pick(&advs), pick(&rets));
                    let mb = Minibatch { obs: &x, actions: &act, old_log_probs: &old_lp, old_values: &old_v, advantages: &adv, returns: &ret, rows: b };
                    let terms = LossTerms { epsilon: eps, beta, value_coef: self.h.value_coef, clip_value: self.h.clip_value };
                    let [p, v, e] = fused.step(&mb, terms, self.h.max_grad_norm, lr);
                    (sum_p, sum_v, sum_e, batches) = (sum_p + p, sum_v + v, sum_e + e, batches + 1);
                    continue;
                }
                let x = tensor2(gather(&obs), b, self.obs_dim, &device);
                let act = tensor2(gather(&actions), b, self.act_dim, &device);
                let old_lp = tensor2(pick(&old_logp), b, 1, &device);
                let old_v = tensor2(pick(&old_values), b, 1, &device);
                let adv = tensor2(pick(&advs), b, 1, &device);
                let ret = tensor2(pick(&rets), b, 1, &device);
                let (p_loss, v_loss, entropy) = self.losses(x, act, old_lp, old_v, adv, ret, eps);
                let loss = p_loss.clone() + v_loss.clone().mul_scalar(self.h.value_coef) - entropy.clone().mul_scalar(beta);
                let mut grads = GradientsParams::from_grads(loss.backward(), &self.nets);
                if let Some(max) = self.h.max_grad_norm {
                    clip_grad_norm(&mut grads, &self.nets, max);
                }
                let nets = std::mem::replace(&mut self.nets, placeholder_nets());
                self.nets = self.optim.step(lr, nets, grads);
                sum_p += scalar(p_loss);
                sum_v += scalar(v_loss);
                sum_e += scalar(entropy);
                batches += 1;
            }
        }
        if let Some(fused) = &self.fused {
            self.nets = fused_nets(fused, &device);
        }
        self.plain = None;
        let k = batches.max(1) as f64;
        let mean_of = |v: &[f32]| v.iter().map(|&x| f64::from(x)).sum::<f64>() / v.len().max(1) as f64;
        UpdateStats {
            policy_loss: sum_p / k,
            value_loss: sum_v / k,
            entropy: sum_e / k,
            value_mean: mean_of(&old_values),
            value_target_mean: mean_of(&rets),
            entropy_coef: beta,
        }
    }

    /// Clipped-surrogate policy loss, (clipped) value loss and mean entropy for one minibatch.
    #[allow(clippy::too_many_arguments)]
    pub fn losses(
        &self,
        x: Tensor<2>,
        act: Tensor<2>,
        old_lp: Tensor<2>,
        old_v: Tensor<2>,
        adv: Tensor<2>,
        ret: Tensor<2>,
        eps: f64,
    ) -> (Tensor<1>, Tensor<1>, Tensor<1>) {
        let [b, _] = x.dims();
        let mean = self.nets.actor.forward(x.clone());
        let log_std = self.nets.log_std.val().unsqueeze::<2>().expand([b, self.act_dim]);
        let lp = gaussian_log_prob(act, mean, log_std);
        let ratio = (lp - old_lp).exp();
        let surr1 = ratio.clone() * adv.clone();
        let surr2 = ratio.clamp(1.0 - eps, 1.0 + eps) * adv;
        let p_loss = surr1.min_pair(surr2).mean().neg();
        let v = self.nets.critic.forward(x);
        let err = (ret.clone() - v.clone()).powi_scalar(2);
        let v_loss = if self.h.clip_value {
            let v_clipped = old_v.clone() + (v - old_v).clamp(-eps, eps);
            err.max_pair((ret - v_clipped).powi_scalar(2)).mean()
        } else {
            err.mean()
        };
        // Entropy of a diagonal Gaussian: Σ (log σ + ½ ln(2πe)).
        let half_ln_2pi_e = 0.5 * (2.0 * std::f64::consts::PI * std::f64::consts::E).ln();
        let entropy = self.nets.log_std.val().add_scalar(half_ln_2pi_e).sum();
        (p_loss, v_loss, entropy)
    }
}

/// burn networks holding the fused learner's parameters (for checkpoints and the burn code paths).
fn fused_nets(fused: &FusedPpo, device: &burn::tensor::Device) -> PpoNets {
    let n = fused.log_std.len();
    PpoNets {
        actor: Mlp::import(&fused.actor.to_plain(), fused.actor.activation, device),
        log_std: Param::from_tensor(Tensor::from_data(TensorData::new(fused.log_std.clone(), [n]), device)),
        critic: Mlp::import(&fused.critic.to_plain(), fused.critic.activation, device),
    }
}

/// A zero-size stand-in used while the optimizer consumes the networks.
fn placeholder_nets() -> PpoNets {
    let d = plain_device();
    PpoNets {
        actor: Mlp { layers: Vec::new(), activation: crate::config::Activation::Relu },
        log_std: Param::from_tensor(Tensor::<1>::zeros([1], &d)),
        critic: Mlp { layers: Vec::new(), activation: crate::config::Activation::Relu },
    }
}

impl Algorithm for Ppo {
    fn act(&mut self, obs: &[Vec<f32>], _total_steps: u64) -> Vec<Vec<f32>> {
        self.norm.update(obs);
        self.act_rows(obs, 0, obs.len())
    }

    fn observe(&mut self, steps: &[BatchedStep], total_steps: u64) -> Option<UpdateStats> {
        let (p, final_values) = self.finish_step(steps);
        for (i, s) in steps.iter().enumerate() {
            self.rollout[i].push(Record {
                obs: p.obs[i].clone(),
                action: p.actions[i].clone(),
                log_prob: p.log_probs[i],
                value: p.values[i],
                reward: (f64::from(s.step.reward) * self.reward_scale) as f32,
                terminated: s.step.terminated,
                done: s.step.terminated || s.step.truncated,
                final_value: final_values[i],
            });
        }
        if self.rollout[0].len() >= self.steps_per_env {
            let next: Vec<Vec<f32>> = steps.iter().map(|s| s.step.obs.clone()).collect();
            Some(self.update(&next, total_steps))
        } else {
            None
        }
    }

    fn learning_rate(&self, step: u64) -> f64 {
        self.h.learning_rate_schedule.value(self.h.learning_rate, LR_FLOOR, step, self.max_steps)
    }

    fn deterministic(&mut self, obs: &[Vec<f32>]) -> Vec<Vec<f32>> {
        let normed: Vec<Vec<f32>> = obs.iter().map(|o| self.norm.apply(o)).collect();
        let (mean, _, _) = self.forward_plain(&normed);
        mean.chunks(self.act_dim).map(|c| c.iter().map(|v| v.clamp(-1.0, 1.0)).collect()).collect()
    }

    fn checkpoint(&self, mut meta: CheckpointMeta) -> Checkpoint {
        meta.algo = "ppo".into();
        meta.behavior = self.behavior.clone();
        let mut ck = Checkpoint::new(meta, self.norm.clone());
        let plain = self.nets.valid();
        ck.put_layers("actor", &plain.actor.export());
        ck.put("actor.log_std", vec![self.act_dim], to_vec(plain.log_std.val()));
        ck.put_layers("critic", &plain.critic.export());
        // The training state (crate::resume).
        resume::put_optimizer(&mut ck, "adam", &self.optim);
        for (i, recs) in self.rollout.iter().enumerate() {
            let n = recs.len();
            resume::put_array(&mut ck, &format!("rollout{i}.obs"), n, self.obs_dim, recs.iter().flat_map(|r| r.obs.iter().copied()).collect());
            resume::put_array(&mut ck, &format!("rollout{i}.action"), n, self.act_dim, recs.iter().flat_map(|r| r.action.iter().copied()).collect());
            let flag = |b: bool| if b { 1.0 } else { 0.0 };
            let scalars = recs
                .iter()
                .flat_map(|r| [r.log_prob, r.value, r.reward, flag(r.terminated), flag(r.done), flag(r.final_value.is_some()), r.final_value.unwrap_or(0.0)])
                .collect();
            resume::put_array(&mut ck, &format!("rollout{i}.scalars"), n, ROLLOUT_SCALARS, scalars);
        }
        let fused_adam_time = self.fused.as_ref().map(|fused| {
            let (time, first, second) = fused.adam_state();
            resume::put_array(&mut ck, "fused_adam.first", first.len(), 1, first);
            resume::put_array(&mut ck, "fused_adam.second", second.len(), 1, second);
            time
        });
        let state = PpoState {
            rng: resume::RngState::of(&self.rng),
            net_ids: resume::param_ids(&self.nets),
            rollout_lens: self.rollout.iter().map(Vec::len).collect(),
            fused_adam_time,
        };
        resume::set_part(&mut ck, true, serde_json::to_value(state).expect("plain data serialises"));
        ck
    }
}

/// Median wall time (ms) of one minibatch step of the fused learner ([`crate::fused`]) at batch `batch`,
/// `hidden`×2 networks: what [`bench_minibatch`] times, without burn.
pub fn bench_minibatch_fused(obs_dim: usize, act_dim: usize, reps: usize, activation: &str, batch: usize, hidden: usize) -> f64 {
    use std::time::Instant;
    let text = format!("behaviors:\n  b:\n    trainer_type: ppo\n    hyperparameters: {{fused_learner: true, batch_size: {batch}, buffer_size: {}}}\n    network_settings: {{activation: {activation}, hidden_units: {hidden}}}\n", batch.max(4096));
    let behavior = crate::config::parse_config(&text, "bench").expect("valid");
    let Trainer::Ppo(h) = &behavior.trainer else { unreachable!() };
    let mut fused = Ppo::new(&behavior, h, obs_dim, act_dim, 1, 0).fused.expect("fused_learner");
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let mut rand_vec = |n: usize| -> Vec<f32> { (0..n).map(|_| StandardNormal.sample(&mut rng)).collect() };
    let b = batch;
    let data = [rand_vec(b * obs_dim), rand_vec(b * act_dim), rand_vec(b), rand_vec(b), rand_vec(b), rand_vec(b)];
    let terms = LossTerms { epsilon: 0.2, beta: 0.005, value_coef: 0.5, clip_value: true };
    let mut times = Vec::new();
    for k in 0..reps + 5 {
        let t = Instant::now();
        let mb = Minibatch { obs: &data[0], actions: &data[1], old_log_probs: &data[2], old_values: &data[3], advantages: &data[4], returns: &data[5], rows: b };
        std::hint::black_box(fused.step(&mb, terms, None, 1e-4));
        if k >= 5 {
            times.push(t.elapsed().as_secs_f64() * 1e3);
        }
    }
    times.sort_by(|a, b| a.total_cmp(b));
    times[times.len() / 2]
}

/// Median wall time (ms) of one PPO minibatch (batch 512, Table I networks) — for `bench`.
pub fn bench_minibatch(obs_dim: usize, act_dim: usize, reps: usize, activation: &str) -> f64 {
    bench_minibatch_sized(obs_dim, act_dim, reps, activation, 512, 128)
}

/// [`bench_minibatch`] at batch `batch` with `hidden`×2 networks.
pub fn bench_minibatch_sized(obs_dim: usize, act_dim: usize, reps: usize, activation: &str, batch: usize, hidden: usize) -> f64 {
    use std::time::Instant;
    let text = format!("behaviors:\n  b:\n    trainer_type: ppo\n    hyperparameters: {{batch_size: {batch}, buffer_size: {}}}\n    network_settings: {{activation: {activation}, hidden_units: {hidden}}}\n", batch.max(4096));
    let behavior = crate::config::parse_config(&text, "bench").expect("valid");
    let Trainer::Ppo(h) = &behavior.trainer else { unreachable!() };
    let mut ppo = Ppo::new(&behavior, h, obs_dim, act_dim, 1, 0);
    let b = h.batch_size;
    let d = networks::train_device();
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let mut rand_vec = |n: usize| -> Vec<f32> { (0..n).map(|_| StandardNormal.sample(&mut rng)).collect() };
    let data = (rand_vec(b * obs_dim), rand_vec(b * act_dim), rand_vec(b), rand_vec(b), rand_vec(b), rand_vec(b));
    let mut times = Vec::new();
    for k in 0..reps + 5 {
        let t = Instant::now();
        let (p, v, e) = ppo.losses(
            tensor2(data.0.clone(), b, obs_dim, &d),
            tensor2(data.1.clone(), b, act_dim, &d),
            tensor2(data.2.clone(), b, 1, &d),
            tensor2(data.3.clone(), b, 1, &d),
            tensor2(data.4.clone(), b, 1, &d),
            tensor2(data.5.clone(), b, 1, &d),
            0.2,
        );
        let loss = p + v.mul_scalar(0.5) - e.mul_scalar(0.005);
        let grads = GradientsParams::from_grads(loss.backward(), &ppo.nets);
        let nets = std::mem::replace(&mut ppo.nets, placeholder_nets());
        ppo.nets = ppo.optim.step(1e-4, nets, grads);
        let _ = to_vec(ppo.nets.log_std.val());
        if k >= 5 {
            times.push(t.elapsed().as_secs_f64() * 1e3);
        }
    }
    times.sort_by(|a, b| a.total_cmp(b));
    times[times.len() / 2]
}

#[cfg(test)]
mod fused_tests {
    //! The fused learner ([`crate::fused`]) against burn's autodiff and optimizer on the same networks.
    use super::*;
    use crate::fused::test_support::{assert_close, layer_grads};
    use crate::fused::{fast_exp, fast_tanh};

    fn learner(activation: &str, clip_value: bool, max_grad_norm: &str) -> Ppo {
        let text = format!(
            "behaviors:\n  b:\n    trainer_type: ppo\n    hyperparameters: {{batch_size: 37, buffer_size: 512, clip_value: {clip_value}{max_grad_norm}}}\n    network_settings: {{hidden_units: 16, num_layers: 2, activation: {activation}}}\n"
        );
        let behavior = crate::config::parse_config(&text, "test").expect("valid");
        let Trainer::Ppo(h) = &behavior.trainer else { unreachable!() };
        Ppo::new(&behavior, h, 5, 2, 1, 7)
    }

    /// A minibatch whose ratios fall inside and outside the clip range and whose values move by more and
    /// less than ε from the old ones.
    fn minibatch(fused: &FusedPpo, rows: usize) -> [Vec<f32>; 6] {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let mut normal = |n: usize, s: f32| -> Vec<f32> { (0..n).map(|_| { let z: f64 = StandardNormal.sample(&mut rng); s * z as f32 }).collect() };
        let obs = normal(rows * 5, 1.0);
        let actions = normal(rows * 2, 1.0);
        let (mean, values, log_std) = fused.forward(&obs, rows);
        let half_ln_2pi = 0.5 * (2.0 * std::f32::consts::PI).ln();
        let shift = normal(rows, 0.3);
        let old_lp = (0..rows)
            .map(|i| {
                let lp: f32 = (0..2).map(|d| { let z = (actions[i * 2 + d] - mean[i * 2 + d]) * (-log_std[d]).exp(); -0.5 * z * z - log_std[d] - half_ln_2pi }).sum();
                lp + shift[i]
            })
            .collect();
        let old_v = values.iter().zip(normal(rows, 0.3)).map(|(v, s)| v + s).collect();
        [obs, actions, old_lp, old_v, normal(rows, 1.0), normal(rows, 1.0)]
    }

    fn fused_of(ppo: &Ppo) -> FusedPpo {
        FusedPpo::new(&ppo.nets.actor.export(), to_vec(ppo.nets.log_std.val()), &ppo.nets.critic.export(), ppo.nets.actor.activation)
    }

    /// burn's gradients in the fused learner's parameter order, and the three loss terms.
    fn burn_gradients(ppo: &Ppo, data: &[Vec<f32>; 6], rows: usize, terms: LossTerms) -> (Vec<Vec<f32>>, [f64; 3], GradientsParams) {
        let d = networks::train_device();
        let t = |v: &Vec<f32>, cols: usize| tensor2(v.clone(), rows, cols, &d);
        let (p, v, e) = ppo.losses(t(&data[0], 5), t(&data[1], 2), t(&data[2], 1), t(&data[3], 1), t(&data[4], 1), t(&data[5], 1), terms.epsilon);
        let terms_out = [scalar(p.clone()), scalar(v.clone()), scalar(e.clone())];
        let loss = p + v.mul_scalar(terms.value_coef) - e.mul_scalar(terms.beta);
        let grads = GradientsParams::from_grads(loss.backward(), &ppo.nets);
        let mut out = Vec::new();
        layer_grads(&grads, &ppo.nets.actor, &mut out);
        out.push(to_vec(grads.get::<1>(ppo.nets.log_std.id).expect("log-std gradient")));
        layer_grads(&grads, &ppo.nets.critic, &mut out);
        (out, terms_out, grads)
    }

    #[test]
    fn fused_gradients_match_burns() {
        for activation in ["tanh", "swish", "relu"] {
            for clip_value in [false, true] {
                let ppo = learner(activation, clip_value, "");
                let fused = fused_of(&ppo);
                let rows = 37;
                let data = minibatch(&fused, rows);
                let terms = LossTerms { epsilon: 0.2, beta: 0.01, value_coef: 0.5, clip_value };
                let mb = Minibatch { obs: &data[0], actions: &data[1], old_log_probs: &data[2], old_values: &data[3], advantages: &data[4], returns: &data[5], rows };
                let (ours, our_terms) = fused.gradients(&mb, terms);
                let (theirs, their_terms, _) = burn_gradients(&ppo, &data, rows, terms);
                assert_eq!(ours.len(), theirs.len());
                for (i, (a, b)) in ours.iter().zip(&theirs).enumerate() {
                    assert_close(&format!("{activation}, clip_value {clip_value}, parameter {i}"), a, b, 2e-5);
                }
                for (a, b) in our_terms.iter().zip(their_terms) {
                    assert!((a - b).abs() <= 1e-5 * (1.0 + b.abs()), "{activation}: loss terms {our_terms:?} against {their_terms:?}");
                }
            }
        }
    }

    #[test]
    fn a_fused_step_matches_burns() {
        // Three Adam steps with the global-norm clip active (0.05 is far below these gradients' norm).
        let mut ppo = learner("tanh", false, ", max_grad_norm: 0.05");
        let mut fused = fused_of(&ppo);
        let rows = 37;
        let data = minibatch(&fused, rows);
        let terms = LossTerms { epsilon: 0.2, beta: 0.01, value_coef: 0.5, clip_value: false };
        for _ in 0..3 {
            let mb = Minibatch { obs: &data[0], actions: &data[1], old_log_probs: &data[2], old_values: &data[3], advantages: &data[4], returns: &data[5], rows };
            fused.step(&mb, terms, Some(0.05), 1e-3);
            let (_, _, mut grads) = burn_gradients(&ppo, &data, rows, terms);
            let norm = clip_grad_norm(&mut grads, &ppo.nets, 0.05);
            assert!(norm > 0.05, "the clip must be active (norm {norm})");
            let nets = std::mem::replace(&mut ppo.nets, placeholder_nets());
            ppo.nets = ppo.optim.step(1e-3, nets, grads);
        }
        let theirs = fused_of(&ppo);
        for (a, b) in fused.actor.to_plain().iter().chain(&fused.critic.to_plain()).zip(theirs.actor.to_plain().iter().chain(&theirs.critic.to_plain())) {
            assert_close("weights after three steps", &a.weight, &b.weight, 1e-5);
            assert_close("biases after three steps", &a.bias, &b.bias, 1e-5);
        }
        assert_close("log-std after three steps", &fused.log_std, &theirs.log_std, 1e-5);
    }

    #[test]
    fn fast_tanh_is_within_a_few_ulp_of_tanh() {
        let worst = (-12_000..=12_000).map(|i| i as f32 * 1e-3).map(|x| (f64::from(fast_tanh(x)) - f64::from(x).tanh()).abs()).fold(0.0, f64::max);
        assert!(worst < 5e-7, "off by {worst}");
        assert_eq!(fast_tanh(0.0), 0.0);
        assert!(fast_tanh(1e4) <= 1.0 && fast_tanh(-1e4) >= -1.0 && fast_tanh(-0.3) == -fast_tanh(0.3));
    }

    #[test]
    fn fast_exp_is_within_a_few_ulp_of_exp() {
        let worst = (-8_700..=8_800).map(|i| i as f32 * 1e-2).map(|x| ((f64::from(fast_exp(x)) - f64::from(x).exp()) / f64::from(x).exp()).abs()).fold(0.0, f64::max);
        assert!(worst < 3e-7, "off by {worst} relative");
        assert_eq!(fast_exp(0.0), 1.0);
        assert!(fast_exp(-1e4) > 0.0 && fast_exp(1e4).is_finite());
    }
}
