//! PPO's minibatch step for small MLPs by hand (issue 10, item 4): forward, backward, global-norm clipping
//! and Adam in plain Rust over `gemm` (the GEMM crate burn's flex backend multiplies with), with no tensor
//! graph, when a config sets `fused_learner: true`. tanh and swish's sigmoid go through [`fast_tanh`] and
//! [`fast_exp`], branch-free so their loops vectorise, where libm is a call per element.
//!
//! Why: at Pendulum's sizes (batch 64, 2×64 tanh) one burn minibatch is ≈ 1 ms, almost none of it
//! arithmetic: perf put half of a Pendulum PPO run in libm's `tanhf`/`expm1f` called one element at a time,
//! and most of the rest in allocation, copies and the autodiff graph (docs/RESULTS.md, "Learner
//! arithmetic"). Here the products are three `gemm` calls per layer and everything else is one pass over
//! plain vectors.
//!
//! What it computes is [`crate::ppo::Ppo::losses`] and its gradients, the same clipping
//! ([`crate::networks::clip_grad_norm`]) and burn's Adam (`burn-optim` 0.22.1's `AdaptiveMomentum`, whose
//! ε is scaled by √(1 − β₂ᵗ)), in the same order of parameters. It rounds differently from burn, so a fused
//! run is not bit-equal to a burn run of the same config; it is bit-equal to itself (one thread, fixed
//! order), and `fused_gradients_match_burns` / `a_fused_step_matches_burns` hold it to burn's numbers.

use crate::config::Activation;
use crate::networks::{transpose, PlainLinear};

/// Adam's β₁ and β₂ (burn's and PyTorch's defaults, which ML-Agents and SB3 use).
const ADAM_BETAS: (f32, f32) = (0.9, 0.999);

/// `c = a·b`, or `c += a·b` with `accumulate`: `c` row-major `[m, n]`, `a` `[m, k]` and `b` `[k, n]` given by
/// their row and column strides, so a transposed operand is only other strides.
#[allow(clippy::too_many_arguments)]
fn matmul(m: usize, n: usize, k: usize, a: &[f32], a_rs: usize, a_cs: usize, b: &[f32], b_rs: usize, b_cs: usize, c: &mut [f32], accumulate: bool) {
    assert!(c.len() >= m * n, "output too small");
    if m == 0 || n == 0 {
        return;
    }
    if k == 0 {
        if !accumulate {
            c[..m * n].fill(0.0);
        }
        return;
    }
    assert!((m - 1) * a_rs + (k - 1) * a_cs < a.len() && (k - 1) * b_rs + (n - 1) * b_cs < b.len(), "operand too small");
    // SAFETY: the asserts above keep every element gemm reads (a, b) or writes (c) inside its slice, and the
    // three slices cannot overlap (one is borrowed mutably).
    unsafe {
        gemm::gemm(
            m,
            n,
            k,
            c.as_mut_ptr(),
            1,
            n as isize,
            accumulate,
            a.as_ptr(),
            a_cs as isize,
            a_rs as isize,
            b.as_ptr(),
            b_cs as isize,
            b_rs as isize,
            1.0,
            1.0,
            false,
            false,
            false,
            gemm::Parallelism::None,
        );
    }
}

/// A linear layer `y = x·W + b` with `W` stored `[d_in, d_out]` row-major (burn's layout; [`PlainLinear`],
/// the checkpoints' form, stores `[d_out, d_in]`).
#[derive(Clone, Debug, PartialEq)]
pub struct Dense {
    /// `[d_in, d_out]` row-major.
    pub weight: Vec<f32>,
    /// `[d_out]`.
    pub bias: Vec<f32>,
    /// Input size.
    pub d_in: usize,
    /// Output size.
    pub d_out: usize,
}

/// tanh by Eigen's rational approximation (`generic_fast_tanh_float`: a degree-13/6 odd/even pair, clamped
/// at ±7.9): within 3e-7 of tanh (`fast_tanh_is_within_a_few_ulp_of_tanh`), and a loop of it vectorises,
/// where libm's `tanhf` is a call per element (half of a Pendulum PPO run's time in burn).
pub fn fast_tanh(x: f32) -> f32 {
    const CLAMP: f32 = 7.905_311;
    const ALPHA: [f32; 7] = [4.893_524_6e-3, 6.372_619_3e-4, 1.485_722_4e-5, 5.122_297e-8, -8.604_671_5e-11, 2.000_187_9e-13, -2.760_768_5e-16];
    const BETA: [f32; 4] = [4.893_525e-3, 2.268_434_6e-3, 1.185_347_1e-4, 1.198_258_4e-6];
    let x = x.clamp(-CLAMP, CLAMP);
    let x2 = x * x;
    let mut p = ALPHA[6];
    for &a in ALPHA[..6].iter().rev() {
        p = x2 * p + a;
    }
    let mut q = BETA[3];
    for &b in BETA[..3].iter().rev() {
        q = x2 * q + b;
    }
    x * p / q
}

/// e^x by Cephes' `expf` scheme (x = n·ln 2 + r, |r| ≤ ½ ln 2, a degree-6 polynomial for e^r, 2^n into the
/// exponent bits), branch-free so a loop of it vectorises: within 3e-7 relative of exp
/// (`fast_exp_is_within_a_few_ulp_of_exp`). Clamped to [−87, 88], where e^x is a normal f32.
pub fn fast_exp(x: f32) -> f32 {
    const LOG2_E: f32 = std::f32::consts::LOG2_E;
    // ln 2 split so n·LN2_HI is exact for |n| < 2^9.
    const LN2_HI: f32 = 0.693_359_4;
    const LN2_LO: f32 = -2.121_944_4e-4;
    // Rounds to the nearest integer by the float adder (1.5 · 2^23).
    const ROUND: f32 = 12_582_912.0;
    const P: [f32; 6] = [1.987_569_1e-4, 1.398_199_9e-3, 8.333_452e-3, 4.166_579_6e-2, 1.666_666_5e-1, 5.000_000_1e-1];
    let x = x.clamp(-87.0, 88.0);
    let rounded = x * LOG2_E + ROUND;
    let n = rounded - ROUND;
    // The integer n sits in the low mantissa bits of `rounded` (no float-to-int conversion in the loop).
    let n_bits = rounded.to_bits().wrapping_sub(ROUND.to_bits());
    let r = x - n * LN2_HI - n * LN2_LO;
    let mut p = P[0];
    for &c in &P[1..] {
        p = p * r + c;
    }
    let e_r = p * r * r + r + 1.0;
    e_r * f32::from_bits(n_bits.wrapping_add(127) << 23)
}

/// Applies the activation to a layer's outputs in place and writes its slope at each unit into `slopes`
/// (tanh by [`fast_tanh`], the sigmoid of swish by [`fast_exp`]); one loop per activation, so each
/// vectorises.
fn activate_with_slopes(a: Activation, y: &mut [f32], slopes: &mut Vec<f32>) {
    slopes.clear();
    slopes.resize(y.len(), 0.0);
    let pairs = y.iter_mut().zip(slopes.iter_mut());
    match a {
        Activation::Tanh => pairs.for_each(|(v, s)| {
            let t = fast_tanh(*v);
            *v = t;
            *s = 1.0 - t * t;
        }),
        Activation::Relu => pairs.for_each(|(v, s)| {
            let positive = *v > 0.0;
            *s = if positive { 1.0 } else { 0.0 };
            *v = if positive { *v } else { 0.0 };
        }),
        Activation::Swish => pairs.for_each(|(v, s)| {
            let x = *v;
            let sigmoid = 1.0 / (1.0 + fast_exp(-x));
            *v = x * sigmoid;
            *s = sigmoid * (1.0 + x * (1.0 - sigmoid));
        }),
    }
}

/// Applies the activation to a layer's outputs in place (one loop per activation).
fn activate(a: Activation, y: &mut [f32]) {
    match a {
        Activation::Tanh => y.iter_mut().for_each(|v| *v = fast_tanh(*v)),
        Activation::Relu => y.iter_mut().for_each(|v| *v = v.max(0.0)),
        Activation::Swish => y.iter_mut().for_each(|v| *v /= 1.0 + fast_exp(-*v)),
    }
}

/// What a backward pass needs from the forward one: each layer's input and the activation's slope at each
/// hidden unit.
pub(crate) struct Tape {
    inputs: Vec<Vec<f32>>,
    slopes: Vec<Vec<f32>>,
}

/// A multilayer perceptron (hidden layers with the activation, then a linear output), as [`crate::networks::Mlp`].
#[derive(Clone, Debug, PartialEq)]
pub struct FusedMlp {
    /// Hidden layers, then the output layer.
    pub layers: Vec<Dense>,
    /// Hidden activation.
    pub activation: Activation,
}

impl FusedMlp {
    /// From exported layers (`[out, in]` weights, as checkpoints store them).
    pub fn from_plain(layers: &[PlainLinear], activation: Activation) -> Self {
        let layers = layers
            .iter()
            .map(|p| Dense { weight: transpose(&p.weight, p.d_out, p.d_in), bias: p.bias.clone(), d_in: p.d_in, d_out: p.d_out })
            .collect();
        FusedMlp { layers, activation }
    }

    /// The layers as checkpoints store them (`[out, in]` weights).
    pub fn to_plain(&self) -> Vec<PlainLinear> {
        self.layers
            .iter()
            .map(|l| PlainLinear { weight: transpose(&l.weight, l.d_in, l.d_out), bias: l.bias.clone(), d_in: l.d_in, d_out: l.d_out })
            .collect()
    }

    pub(crate) fn affine(layer: &Dense, x: &[f32], rows: usize) -> Vec<f32> {
        let mut y = Vec::with_capacity(rows * layer.d_out);
        for _ in 0..rows {
            y.extend_from_slice(&layer.bias);
        }
        matmul(rows, layer.d_out, layer.d_in, x, layer.d_in, 1, &layer.weight, layer.d_out, 1, &mut y, true);
        y
    }

    /// The outputs for `rows` inputs (`x` row-major `[rows, d_in]`).
    pub fn forward(&self, x: &[f32], rows: usize) -> Vec<f32> {
        let mut h = Self::affine(&self.layers[0], x, rows);
        for layer in &self.layers[1..] {
            activate(self.activation, &mut h);
            h = Self::affine(layer, &h, rows);
        }
        h
    }

    pub(crate) fn forward_taped(&self, x: Vec<f32>, rows: usize) -> (Vec<f32>, Tape) {
        let mut tape = Tape { inputs: Vec::with_capacity(self.layers.len()), slopes: Vec::new() };
        let mut h = x;
        let last = self.layers.len() - 1;
        for (i, layer) in self.layers.iter().enumerate() {
            let mut y = Self::affine(layer, &h, rows);
            tape.inputs.push(h);
            if i == last {
                return (y, tape);
            }
            let mut slopes = Vec::new();
            activate_with_slopes(self.activation, &mut y, &mut slopes);
            h = y;
            tape.slopes.push(slopes);
        }
        unreachable!("an MLP has an output layer")
    }

    /// Appends each layer's weight and bias gradients (layer order) to `grads`, given the gradient of the
    /// loss with respect to the outputs.
    pub(crate) fn backward(&self, tape: &Tape, mut d_out: Vec<f32>, rows: usize, grads: &mut Vec<Vec<f32>>) {
        let mut per_layer = Vec::with_capacity(self.layers.len());
        for (i, layer) in self.layers.iter().enumerate().rev() {
            let x = &tape.inputs[i];
            let mut d_weight = vec![0.0f32; layer.d_in * layer.d_out];
            // xᵀ·d_out: xᵀ is x with its strides swapped.
            matmul(layer.d_in, layer.d_out, rows, x, 1, layer.d_in, &d_out, layer.d_out, 1, &mut d_weight, false);
            let mut d_bias = vec![0.0f32; layer.d_out];
            for row in d_out.chunks_exact(layer.d_out) {
                d_bias.iter_mut().zip(row).for_each(|(b, g)| *b += g);
            }
            if i > 0 {
                let mut d_x = vec![0.0f32; rows * layer.d_in];
                // d_out·Wᵀ.
                matmul(rows, layer.d_in, layer.d_out, &d_out, layer.d_out, 1, &layer.weight, 1, layer.d_out, &mut d_x, false);
                d_x.iter_mut().zip(&tape.slopes[i - 1]).for_each(|(g, s)| *g *= s);
                d_out = d_x;
            }
            per_layer.push((d_weight, d_bias));
        }
        for (w, b) in per_layer.into_iter().rev() {
            grads.push(w);
            grads.push(b);
        }
    }

    /// The gradient of the loss with respect to the network's input, given the gradient with respect to
    /// its outputs, without the weight gradients (a frozen network in the chain rule).
    pub(crate) fn backward_to_input(&self, tape: &Tape, mut d_out: Vec<f32>, rows: usize) -> Vec<f32> {
        for (i, layer) in self.layers.iter().enumerate().rev() {
            let mut d_x = vec![0.0f32; rows * layer.d_in];
            matmul(rows, layer.d_in, layer.d_out, &d_out, layer.d_out, 1, &layer.weight, 1, layer.d_out, &mut d_x, false);
            if i > 0 {
                d_x.iter_mut().zip(&tape.slopes[i - 1]).for_each(|(g, s)| *g *= s);
            }
            d_out = d_x;
        }
        d_out
    }

    /// Polyak averaging `self ← τ·online + (1 − τ)·self`, as [`crate::networks::Mlp::soft_update_from`].
    pub(crate) fn soft_update_from(&mut self, online: &FusedMlp, tau: f32) {
        for (t, o) in self.params_mut().zip(online.params()) {
            t.iter_mut().zip(o).for_each(|(t, &o)| *t = *t * (1.0 - tau) + o * tau);
        }
    }

    pub(crate) fn params_mut(&mut self) -> impl Iterator<Item = &mut Vec<f32>> {
        self.layers.iter_mut().flat_map(|l| [&mut l.weight, &mut l.bias])
    }

    pub(crate) fn params(&self) -> impl Iterator<Item = &Vec<f32>> {
        self.layers.iter().flat_map(|l| [&l.weight, &l.bias])
    }
}

/// One PPO minibatch, row-major, `rows` rows.
pub struct Minibatch<'a> {
    /// Normalised observations `[rows, obs_dim]`.
    pub obs: &'a [f32],
    /// Sampled actions `[rows, act_dim]`.
    pub actions: &'a [f32],
    /// log π_old(action).
    pub old_log_probs: &'a [f32],
    /// V_old(obs).
    pub old_values: &'a [f32],
    /// Advantages.
    pub advantages: &'a [f32],
    /// GAE returns.
    pub returns: &'a [f32],
    /// Rows.
    pub rows: usize,
}

/// The loss's coefficients at this step.
#[derive(Clone, Copy, Debug)]
pub struct LossTerms {
    /// Surrogate (and value) clip ε.
    pub epsilon: f64,
    /// Entropy coefficient β.
    pub beta: f64,
    /// Weight of the value loss.
    pub value_coef: f64,
    /// ML-Agents' clipped value loss.
    pub clip_value: bool,
}

/// Actor, log-std and critic with their Adam moments: the fused counterpart of [`crate::ppo::PpoNets`] and
/// its optimizer.
#[derive(Clone, Debug)]
pub struct FusedPpo {
    /// obs → action mean.
    pub actor: FusedMlp,
    /// Log standard deviation per action component.
    pub log_std: Vec<f32>,
    /// obs → value.
    pub critic: FusedMlp,
    adam: Adam,
}

/// burn's Adam (`burn-optim` 0.22.1's `AdaptiveMomentum`: PyTorch's Adam with ε scaled by √(1 − β₂ᵗ)) for a
/// fixed list of parameters: the moments per parameter and the step count.
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct Adam {
    first: Vec<Vec<f32>>,
    second: Vec<Vec<f32>>,
    time: i32,
}

impl Adam {
    /// Zero moments for parameters of these sizes.
    pub(crate) fn for_sizes(sizes: impl Iterator<Item = usize>) -> Adam {
        let first: Vec<Vec<f32>> = sizes.map(|n| vec![0.0; n]).collect();
        Adam { second: first.clone(), first, time: 0 }
    }

    /// One step at `lr` with ε `epsilon` on `params` (in the order the moments were made for).
    pub(crate) fn step<'a>(&mut self, params: impl Iterator<Item = &'a mut Vec<f32>>, grads: &[Vec<f32>], lr: f64, epsilon: f32) {
        let (b1, b2) = ADAM_BETAS;
        self.time += 1;
        let bias_correction2_sqrt = (1.0 - b2.powi(self.time)).sqrt();
        let factor = bias_correction2_sqrt / (1.0 - b1.powi(self.time));
        let eps = epsilon * bias_correction2_sqrt;
        let lr = lr as f32;
        for (((p, g), m), v) in params.zip(grads).zip(&mut self.first).zip(&mut self.second) {
            for (((p, &g), m), v) in p.iter_mut().zip(g).zip(m.iter_mut()).zip(v.iter_mut()) {
                *m = b1 * *m + (1.0 - b1) * g;
                *v = b2 * *v + (1.0 - b2) * g * g;
                *p -= lr * (*m * factor / (v.sqrt() + eps));
            }
        }
    }

    /// The step count and both moments, each parameter after the other (for a checkpoint).
    pub(crate) fn state(&self) -> (i32, Vec<f32>, Vec<f32>) {
        (self.time, self.first.concat(), self.second.concat())
    }

    /// Restores what [`Adam::state`] gave; an error names a size that does not fit.
    pub(crate) fn set_state(&mut self, time: i32, first: &[f32], second: &[f32]) -> crate::Result<()> {
        let sizes: Vec<usize> = self.first.iter().map(Vec::len).collect();
        let total: usize = sizes.iter().sum();
        ensure!(first.len() == total && second.len() == total, TrainingState, "fused Adam moments have {} / {} values, the networks {total}", first.len(), second.len());
        let split = |flat: &[f32]| {
            let mut at = 0;
            sizes
                .iter()
                .map(|&n| {
                    at += n;
                    flat[at - n..at].to_vec()
                })
                .collect()
        };
        *self = Adam { first: split(first), second: split(second), time };
        Ok(())
    }
}

impl FusedPpo {
    /// From exported networks, with a fresh optimizer.
    pub fn new(actor: &[PlainLinear], log_std: Vec<f32>, critic: &[PlainLinear], activation: Activation) -> Self {
        let mut fused = FusedPpo {
            actor: FusedMlp::from_plain(actor, activation),
            log_std,
            critic: FusedMlp::from_plain(critic, activation),
            adam: Adam::default(),
        };
        fused.adam = Adam::for_sizes(fused.params().map(Vec::len));
        fused
    }

    /// The parameters in a fixed order: the actor's layers (weight, bias), the log-std, the critic's layers.
    fn params(&self) -> impl Iterator<Item = &Vec<f32>> {
        self.actor.params().chain(std::iter::once(&self.log_std)).chain(self.critic.params())
    }

    fn params_mut(&mut self) -> impl Iterator<Item = &mut Vec<f32>> {
        self.actor.params_mut().chain(std::iter::once(&mut self.log_std)).chain(self.critic.params_mut())
    }

    /// Action means, values and the log-std for `rows` normalised observations.
    pub fn forward(&self, obs: &[f32], rows: usize) -> (Vec<f32>, Vec<f32>, Vec<f32>) {
        (self.actor.forward(obs, rows), self.critic.forward(obs, rows), self.log_std.clone())
    }

    /// The gradients of `policy loss + value_coef · value loss − β · entropy` in the order of
    /// [`FusedPpo::params`], and the three terms (as [`crate::ppo::Ppo::losses`] gives them).
    pub fn gradients(&self, mb: &Minibatch, terms: LossTerms) -> (Vec<Vec<f32>>, [f64; 3]) {
        let (b, ad) = (mb.rows, self.log_std.len());
        let (mean, actor_tape) = self.actor.forward_taped(mb.obs.to_vec(), b);
        let (value, critic_tape) = self.critic.forward_taped(mb.obs.to_vec(), b);
        let half_ln_2pi = 0.5 * (2.0 * std::f32::consts::PI).ln();
        let inv_std: Vec<f32> = self.log_std.iter().map(|l| (-l).exp()).collect();
        let eps = terms.epsilon as f32;
        let inv_b = 1.0 / b as f32;

        // Clipped surrogate: −mean(min(r·A, clip(r, 1 ± ε)·A)), r = exp(log π − log π_old).
        let mut d_mean = vec![0.0f32; b * ad];
        let mut d_log_std = vec![0.0f32; ad];
        let mut surrogate = 0.0f64;
        for i in 0..b {
            let z: Vec<f32> = (0..ad).map(|d| (mb.actions[i * ad + d] - mean[i * ad + d]) * inv_std[d]).collect();
            let log_prob: f32 = (0..ad).map(|d| -0.5 * z[d] * z[d] - self.log_std[d] - half_ln_2pi).sum();
            let ratio = (log_prob - mb.old_log_probs[i]).exp();
            let adv = mb.advantages[i];
            let (unclipped, clipped) = (ratio * adv, ratio.clamp(1.0 - eps, 1.0 + eps) * adv);
            surrogate += f64::from(unclipped.min(clipped));
            // Where the clipped term is the smaller one, r lies outside [1 − ε, 1 + ε] and its slope is 0.
            let d_ratio = if unclipped <= clipped { -adv * inv_b } else { 0.0 };
            let d_log_prob = d_ratio * ratio;
            for d in 0..ad {
                d_mean[i * ad + d] = d_log_prob * z[d] * inv_std[d];
                d_log_std[d] += d_log_prob * (z[d] * z[d] - 1.0);
            }
        }
        // Entropy Σ (log σ + ½ ln(2πe)), weighted −β.
        let half_ln_2pi_e = 0.5 * (2.0 * std::f64::consts::PI * std::f64::consts::E).ln();
        let entropy: f64 = self.log_std.iter().map(|&l| f64::from(l) + half_ln_2pi_e).sum();
        d_log_std.iter_mut().for_each(|g| *g -= terms.beta as f32);

        // Value loss: mean((R − V)²), or ML-Agents' max with the clipped error.
        let coef = terms.value_coef as f32;
        let mut value_loss = 0.0f64;
        let mut d_value = vec![0.0f32; b];
        for i in 0..b {
            let err = mb.returns[i] - value[i];
            let (sq, slope) = if terms.clip_value {
                let step = value[i] - mb.old_values[i];
                let clipped_err = mb.returns[i] - (mb.old_values[i] + step.clamp(-eps, eps));
                if err * err >= clipped_err * clipped_err {
                    (err * err, -2.0 * err)
                } else {
                    (clipped_err * clipped_err, if step.abs() < eps { -2.0 * clipped_err } else { 0.0 })
                }
            } else {
                (err * err, -2.0 * err)
            };
            value_loss += f64::from(sq);
            d_value[i] = coef * slope * inv_b;
        }

        let mut grads = Vec::new();
        self.actor.backward(&actor_tape, d_mean, b, &mut grads);
        grads.push(d_log_std);
        self.critic.backward(&critic_tape, d_value, b, &mut grads);
        (grads, [-surrogate / b as f64, value_loss / b as f64, entropy])
    }

    /// One minibatch step: gradients, global-norm clipping to `max_grad_norm`, Adam at `lr`. Returns the
    /// policy loss, value loss and entropy before the step.
    pub fn step(&mut self, mb: &Minibatch, terms: LossTerms, max_grad_norm: Option<f64>, lr: f64) -> [f64; 3] {
        let (mut grads, losses) = self.gradients(mb, terms);
        if let Some(max) = max_grad_norm {
            let norm = grads.iter().map(|g| g.iter().map(|&x| f64::from(x) * f64::from(x)).sum::<f64>()).sum::<f64>().sqrt();
            if norm > max {
                let s = (max / (norm + 1e-6)) as f32;
                grads.iter_mut().flatten().for_each(|g| *g *= s);
            }
        }
        // Taken out while the parameters are borrowed mutably, put back below.
        let mut adam = std::mem::take(&mut self.adam);
        adam.step(self.params_mut(), &grads, lr, crate::ppo::ADAM_EPSILON);
        self.adam = adam;
        losses
    }

    /// Adam's state for a checkpoint: the step count and both moments, each parameter after the other.
    pub fn adam_state(&self) -> (i32, Vec<f32>, Vec<f32>) {
        self.adam.state()
    }

    /// Restores what [`FusedPpo::adam_state`] gave; an error names a size that does not fit.
    pub fn set_adam_state(&mut self, time: i32, first: &[f32], second: &[f32]) -> crate::Result<()> {
        self.adam.set_state(time, first, second)
    }
}

/// Test helpers shared by the fused learners' tests against burn (in `ppo.rs` and `sac.rs`).
#[cfg(test)]
pub(crate) mod test_support {
    use crate::networks::{to_vec, Mlp};
    use burn::optim::GradientsParams;

    /// Appends burn's gradients of each layer's weight and bias (layer order; the weight `[in, out]`, as
    /// [`super::Dense`] stores it) to `out`.
    pub(crate) fn layer_grads(grads: &GradientsParams, mlp: &Mlp, out: &mut Vec<Vec<f32>>) {
        for l in &mlp.layers {
            out.push(to_vec(grads.get::<2>(l.weight.id).expect("weight gradient")));
            out.push(to_vec(grads.get::<1>(l.bias.as_ref().expect("bias").id).expect("bias gradient")));
        }
    }

    /// `a` equals `b` within `tol` relative to `b`'s largest magnitude (plus `tol` absolute).
    pub(crate) fn assert_close(what: &str, a: &[f32], b: &[f32], tol: f32) {
        assert_eq!(a.len(), b.len(), "{what}: sizes");
        let scale = b.iter().fold(0.0f32, |m, x| m.max(x.abs()));
        let worst = a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0f32, f32::max);
        assert!(worst <= tol * (1.0 + scale), "{what}: differs by {worst} (largest value {scale})");
    }
}
