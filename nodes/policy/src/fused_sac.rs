//! SAC's update for small MLPs by hand (issue 10, item 4), when a SAC config sets `fused_learner: true`:
//! the twin critics' step, the actor and α step, and the Polyak update of the targets, over `gemm` with no
//! tensor graph, built from the same pieces as the fused PPO learner ([`crate::fused`]).
//!
//! Why: one burn SAC update at batch 512, 2×128 ReLU is 0.303 GFLOP in 6.3 ms on one core (62 % of its
//! peak) and 4.1 ms on two (47 %), the rest being the graph, allocation and copies (docs/RESULTS.md,
//! "Learner arithmetic"); capsule SAC training is bound by it.
//!
//! What it computes is [`crate::sac`]'s `critic_step` and `actor_step` (see there for the formulas) and
//! burn's Adam, in both update orders. With `concurrent_actor_update` both gradients come from the
//! networks before the update, so they are computed side by side (`rayon::join`) and then stepped; the
//! bits do not depend on the thread count. It rounds differently from burn, so a fused run is not
//! bit-equal to a burn run of the same config; `fused_sac_gradients_match_burns` and
//! `fused_sac_updates_match_burns` hold it to burn's numbers.

use crate::fused::{Adam, FusedMlp, Tape};
use crate::networks::PlainLinear;
use crate::sac::{ADAM_EPSILON, LOG_STD_MAX, LOG_STD_MIN};
use crate::config::Activation;

/// One update's minibatch, row-major, `rows` rows, observations normalised.
pub struct SacBatch<'a> {
    /// Observations `[rows, obs_dim]`.
    pub obs: &'a [f32],
    /// Actions taken `[rows, act_dim]`.
    pub actions: &'a [f32],
    /// Rewards (scaled).
    pub rewards: &'a [f32],
    /// 1 − terminated.
    pub not_terminated: &'a [f32],
    /// Next observations `[rows, obs_dim]`.
    pub next_obs: &'a [f32],
    /// Standard normal noise for the next actions `[rows, act_dim]`.
    pub noise_next: &'a [f32],
    /// Standard normal noise for the actor step's actions `[rows, act_dim]`.
    pub noise: &'a [f32],
    /// Rows.
    pub rows: usize,
}

/// The update's coefficients.
#[derive(Clone, Copy, Debug)]
pub struct SacTerms {
    /// Entropy coefficient α in force (exp of log α before the update).
    pub alpha: f64,
    /// Discount γ.
    pub gamma: f64,
    /// The entropy α is tuned towards, nats.
    pub target_entropy: f64,
    /// Adam's learning rate for every network and α.
    pub lr: f64,
    /// Target smoothing τ.
    pub tau: f64,
    /// ML-Agents' order (both steps from the networks before the update) instead of SB3's.
    pub concurrent: bool,
}

/// What one update reports (as [`crate::UpdateStats`] wants it).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SacStepped {
    /// Actor loss mean(α log π − min Q).
    pub actor_loss: f64,
    /// Critic loss ½ Σ_i mean((Q_i − y)²).
    pub critic_loss: f64,
    /// −mean log π.
    pub entropy: f64,
    /// mean Q1(s, a).
    pub q_mean: f64,
    /// mean y.
    pub y_mean: f64,
}

/// A squashed-Gaussian sample from the actor's outputs: a = tanh u, u = mean + σ·noise.
struct Squashed {
    action: Vec<f32>,
    log_prob: Vec<f32>,
    /// σ where the log-std lies inside its clamp, 0 where the clamp holds it (no gradient there).
    std_inside: Vec<f32>,
}

/// `ln(1 + eˣ)` without overflow.
fn softplus(x: f32) -> f32 {
    x.max(0.0) + (-x.abs()).exp().ln_1p()
}

/// [`crate::sac::sample_squashed`] on plain vectors: `out` is `[rows, 2·act_dim]` (means, then log-stds).
fn squash(out: &[f32], noise: &[f32], rows: usize, ad: usize) -> Squashed {
    let half_ln_2pi = (0.5 * (2.0 * std::f64::consts::PI).ln()) as f32;
    let ln_2 = std::f32::consts::LN_2;
    let mut s = Squashed { action: vec![0.0; rows * ad], log_prob: vec![0.0; rows], std_inside: vec![0.0; rows * ad] };
    for i in 0..rows {
        let mut lp = 0.0f32;
        for d in 0..ad {
            let (mean, raw) = (out[i * 2 * ad + d], out[i * 2 * ad + ad + d]);
            let log_std = raw.clamp(LOG_STD_MIN as f32, LOG_STD_MAX as f32);
            let std = log_std.exp();
            let u = mean + std * noise[i * ad + d];
            let z = (u - mean) * (-log_std).exp();
            // log N(u) − log(1 − tanh²u), the latter as 2·(ln 2 − u − softplus(−2u)).
            lp += -0.5 * z * z - log_std - half_ln_2pi - 2.0 * (ln_2 - u - softplus(-2.0 * u));
            s.action[i * ad + d] = u.tanh();
            let inside = (LOG_STD_MIN as f32..=LOG_STD_MAX as f32).contains(&raw);
            s.std_inside[i * ad + d] = if inside { std } else { 0.0 };
        }
        s.log_prob[i] = lp;
    }
    s
}

/// `[rows, a_cols + b_cols]` from two row-major blocks.
fn concat_columns(a: &[f32], a_cols: usize, b: &[f32], b_cols: usize, rows: usize) -> Vec<f32> {
    let mut out = Vec::with_capacity(rows * (a_cols + b_cols));
    for i in 0..rows {
        out.extend_from_slice(&a[i * a_cols..(i + 1) * a_cols]);
        out.extend_from_slice(&b[i * b_cols..(i + 1) * b_cols]);
    }
    out
}

fn mean_of(v: &[f32]) -> f64 {
    v.iter().map(|&x| f64::from(x)).sum::<f64>() / v.len().max(1) as f64
}

/// The critics' gradients (q1's parameters, then q2's) and what the step reports.
pub(crate) struct CriticGradients {
    pub(crate) grads: Vec<Vec<f32>>,
    pub(crate) loss: f64,
    pub(crate) q_mean: f64,
    pub(crate) y_mean: f64,
}

/// The actor's and log α's gradients and what the step reports.
pub(crate) struct ActorGradients {
    pub(crate) grads: Vec<Vec<f32>>,
    pub(crate) log_alpha: f32,
    pub(crate) loss: f64,
    pub(crate) entropy: f64,
}

/// Actor, critics, targets and log α with their Adam moments: the fused counterpart of [`crate::sac::Sac`]'s
/// networks and optimizers.
#[derive(Clone, Debug)]
pub struct FusedSac {
    /// obs → (mean, log-std) per action.
    pub actor: FusedMlp,
    /// Q1(obs, action).
    pub q1: FusedMlp,
    /// Q2(obs, action).
    pub q2: FusedMlp,
    /// Q1's Polyak-averaged target.
    pub target1: FusedMlp,
    /// Q2's Polyak-averaged target.
    pub target2: FusedMlp,
    /// log α, one value.
    pub log_alpha: Vec<f32>,
    actor_adam: Adam,
    critic_adam: Adam,
    alpha_adam: Adam,
}

impl FusedSac {
    /// From exported networks (`[out, in]` weights), with fresh optimizers.
    pub fn new(actor: &[PlainLinear], critics: [&[PlainLinear]; 2], targets: [&[PlainLinear]; 2], log_alpha: f32, activation: Activation) -> Self {
        let mlp = |layers: &[PlainLinear]| FusedMlp::from_plain(layers, activation);
        let mut fused = FusedSac {
            actor: mlp(actor),
            q1: mlp(critics[0]),
            q2: mlp(critics[1]),
            target1: mlp(targets[0]),
            target2: mlp(targets[1]),
            log_alpha: vec![log_alpha],
            actor_adam: Adam::default(),
            critic_adam: Adam::default(),
            alpha_adam: Adam::for_sizes(std::iter::once(1)),
        };
        fused.actor_adam = Adam::for_sizes(fused.actor.params().map(Vec::len));
        fused.critic_adam = Adam::for_sizes(fused.q1.params().chain(fused.q2.params()).map(Vec::len));
        fused
    }

    fn act_dim(&self) -> usize {
        self.actor.layers.last().map_or(0, |l| l.d_out / 2)
    }

    /// Actions sampled from the policy for `rows` normalised observations with standard normal `noise`.
    pub fn sample(&self, obs: &[f32], noise: &[f32], rows: usize) -> Vec<f32> {
        squash(&self.actor.forward(obs, rows), noise, rows, self.act_dim()).action
    }

    /// tanh of the action means for `rows` normalised observations.
    pub fn deterministic(&self, obs: &[f32], rows: usize) -> Vec<f32> {
        let ad = self.act_dim();
        let out = self.actor.forward(obs, rows);
        out.chunks(2 * ad).flat_map(|c| c[..ad].iter().map(|m| m.tanh())).collect()
    }

    /// The critic step's gradients: y = r + γ(1 − d)(min Q'(s', a') − α log π(a'|s')), a' ~ π(s'), then
    /// ½ Σ_i mean((Q_i(s, a) − y)²).
    pub(crate) fn critic_gradients(&self, b: &SacBatch, alpha: f32, gamma: f32) -> CriticGradients {
        let (rows, ad) = (b.rows, self.act_dim());
        let od = b.obs.len() / rows;
        let next = squash(&self.actor.forward(b.next_obs, rows), b.noise_next, rows, ad);
        let next_sa = concat_columns(b.next_obs, od, &next.action, ad, rows);
        let (t1, t2) = (self.target1.forward(&next_sa, rows), self.target2.forward(&next_sa, rows));
        let y: Vec<f32> = (0..rows)
            .map(|i| {
                let soft_q = t1[i].min(t2[i]) - next.log_prob[i] * alpha;
                b.rewards[i] + b.not_terminated[i] * (soft_q * gamma)
            })
            .collect();
        let sa = concat_columns(b.obs, od, b.actions, ad, rows);
        let (v1, tape1) = self.q1.forward_taped(sa.clone(), rows);
        let (v2, tape2) = self.q2.forward_taped(sa, rows);
        let inv_rows = 1.0 / rows as f32;
        let squared = |v: &[f32]| v.iter().zip(&y).map(|(q, y)| f64::from((q - y) * (q - y))).sum::<f64>() / rows as f64;
        let loss = 0.5 * (squared(&v1) + squared(&v2));
        let slope = |v: &[f32]| v.iter().zip(&y).map(|(q, y)| (q - y) * inv_rows).collect::<Vec<f32>>();
        let mut grads = Vec::new();
        self.q1.backward(&tape1, slope(&v1), rows, &mut grads);
        self.q2.backward(&tape2, slope(&v2), rows, &mut grads);
        CriticGradients { grads, loss, q_mean: mean_of(&v1), y_mean: mean_of(&y) }
    }

    /// The actor and α step's gradients against `critics` (their weights frozen): mean(α log π − min Q(s, a))
    /// with a ~ π(s) reparameterised, and −mean(log α · (log π + target entropy)).
    pub(crate) fn actor_gradients(&self, critics: [&FusedMlp; 2], obs: &[f32], noise: &[f32], rows: usize, alpha: f32, target_entropy: f32) -> ActorGradients {
        let ad = self.act_dim();
        let od = obs.len() / rows;
        let (out, actor_tape) = self.actor.forward_taped(obs.to_vec(), rows);
        let pi = squash(&out, noise, rows, ad);
        let sa = concat_columns(obs, od, &pi.action, ad, rows);
        let (v1, tape1): (Vec<f32>, Tape) = critics[0].forward_taped(sa.clone(), rows);
        let (v2, tape2): (Vec<f32>, Tape) = critics[1].forward_taped(sa, rows);
        let inv_rows = 1.0 / rows as f32;
        let loss = (0..rows).map(|i| f64::from(pi.log_prob[i] * alpha - v1[i].min(v2[i]))).sum::<f64>() / rows as f64;
        // min Q's slope goes to the smaller critic (burn's `min_pair` takes the second on a tie).
        let d1: Vec<f32> = (0..rows).map(|i| if v1[i] < v2[i] { -inv_rows } else { 0.0 }).collect();
        let d2: Vec<f32> = (0..rows).map(|i| if v1[i] < v2[i] { 0.0 } else { -inv_rows }).collect();
        let d_sa1 = critics[0].backward_to_input(&tape1, d1, rows);
        let d_sa2 = critics[1].backward_to_input(&tape2, d2, rows);
        // Through a = tanh u, u = mean + σ·noise, and log π = Σ (−½z² − log σ − ½ ln 2π) − log(1 − tanh²u):
        // the z term's slopes through u and directly cancel (z = noise), −log(1 − tanh²u) has slope 2 tanh u.
        let alpha_rows = alpha * inv_rows;
        let mut d_out = vec![0.0f32; rows * 2 * ad];
        for i in 0..rows {
            for d in 0..ad {
                let k = i * ad + d;
                let t = pi.action[k];
                let d_action = d_sa1[i * (od + ad) + od + d] + d_sa2[i * (od + ad) + od + d];
                let d_u = d_action * (1.0 - t * t) + alpha_rows * 2.0 * t;
                d_out[i * 2 * ad + d] = d_u;
                let std = pi.std_inside[k];
                d_out[i * 2 * ad + ad + d] = if std > 0.0 { d_u * std * noise[k] - alpha_rows } else { 0.0 };
            }
        }
        let mut grads = Vec::new();
        self.actor.backward(&actor_tape, d_out, rows, &mut grads);
        let log_prob_mean = mean_of(&pi.log_prob);
        ActorGradients { grads, log_alpha: -(log_prob_mean + f64::from(target_entropy)) as f32, loss, entropy: -log_prob_mean }
    }

    fn step_critics(&mut self, g: &CriticGradients, lr: f64) {
        let FusedSac { q1, q2, critic_adam, .. } = self;
        critic_adam.step(q1.params_mut().chain(q2.params_mut()), &g.grads, lr, ADAM_EPSILON);
    }

    fn step_actor(&mut self, g: &ActorGradients, lr: f64) {
        let FusedSac { actor, actor_adam, log_alpha, alpha_adam, .. } = self;
        actor_adam.step(actor.params_mut(), &g.grads, lr, ADAM_EPSILON);
        alpha_adam.step(std::iter::once(log_alpha), &[vec![g.log_alpha]], lr, ADAM_EPSILON);
    }

    /// One SAC update: the critic step, the actor and α step (in the order `terms.concurrent` names), then
    /// the targets' Polyak update.
    pub fn update(&mut self, b: &SacBatch, terms: SacTerms) -> SacStepped {
        let (alpha, gamma, te) = (terms.alpha as f32, terms.gamma as f32, terms.target_entropy as f32);
        let (critic, actor) = if terms.concurrent {
            let this = &*self;
            let (c, a) = rayon::join(
                || this.critic_gradients(b, alpha, gamma),
                || this.actor_gradients([&this.q1, &this.q2], b.obs, b.noise, b.rows, alpha, te),
            );
            self.step_critics(&c, terms.lr);
            (c, a)
        } else {
            let c = self.critic_gradients(b, alpha, gamma);
            self.step_critics(&c, terms.lr);
            (c, self.actor_gradients([&self.q1, &self.q2], b.obs, b.noise, b.rows, alpha, te))
        };
        self.step_actor(&actor, terms.lr);
        let tau = terms.tau as f32;
        self.target1.soft_update_from(&self.q1, tau);
        self.target2.soft_update_from(&self.q2, tau);
        SacStepped { actor_loss: actor.loss, critic_loss: critic.loss, entropy: actor.entropy, q_mean: critic.q_mean, y_mean: critic.y_mean }
    }

    /// The three optimizers' states (actor, critics, α) for a checkpoint: step count and both moments.
    pub fn adam_states(&self) -> [(i32, Vec<f32>, Vec<f32>); 3] {
        [self.actor_adam.state(), self.critic_adam.state(), self.alpha_adam.state()]
    }

    /// Restores what [`FusedSac::adam_states`] gave; an error names a size that does not fit.
    pub fn set_adam_states(&mut self, states: [(i32, Vec<f32>, Vec<f32>); 3]) -> crate::Result<()> {
        let [a, c, l] = states;
        self.actor_adam.set_state(a.0, &a.1, &a.2)?;
        self.critic_adam.set_state(c.0, &c.1, &c.2)?;
        self.alpha_adam.set_state(l.0, &l.1, &l.2)
    }
}
