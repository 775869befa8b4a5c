//! Networks (burn, flex backend), observation normalisation, and the math shared by PPO and SAC.
//!
//! burn stores a linear layer's weight as `[in, out]` (`y = x·W + b`); checkpoints store it
//! transposed, `[out, in]`, as PyTorch does, so a checkpoint reads the same in both worlds.

use burn::module::{Module, Param};
use burn::nn::{Linear, LinearConfig};
use burn::tensor::activation;
use burn::tensor::{Device, Tensor, TensorData};
use serde::{Deserialize, Serialize};

use crate::config::Activation;

/// The plain (inference) device: burn's flex CPU backend.
pub fn plain_device() -> Device {
    Device::flex()
}

/// The training device: flex with autodiff.
pub fn train_device() -> Device {
    Device::flex().autodiff()
}

/// Builds fresh networks from `seed`, reproducibly even when other threads build networks at the same time.
///
/// burn's flex backend draws initial weights from one process-wide RNG, and burn initialises parameters
/// lazily, on first use. Two trainers built concurrently (tests run in parallel, or a sweep in one
/// process) would interleave their draws and get weights that depend on thread timing. So the seed is
/// set and every parameter `build` creates is initialised (see [`Mlp::new`]) while one lock is held.
pub fn seeded_init<T>(device: &Device, seed: u64, build: impl FnOnce() -> T) -> T {
    static INIT_LOCK: std::sync::Mutex<()> = std::sync::Mutex::new(());
    // A poisoned lock only means another builder panicked; the RNG is re-seeded below anyway.
    let _guard = INIT_LOCK.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
    device.seed(seed);
    build()
}

/// A `[rows, cols]` tensor from row-major values.
pub fn tensor2(values: Vec<f32>, rows: usize, cols: usize, device: &Device) -> Tensor<2> {
    Tensor::from_data(TensorData::new(values, [rows, cols]), device)
}

/// The values of a tensor, row-major.
pub fn to_vec<const D: usize>(t: Tensor<D>) -> Vec<f32> {
    t.into_data().try_to_vec::<f32>().expect("f32 tensor")
}

/// Applies a hidden activation to a tensor.
pub fn activate<const D: usize>(x: Tensor<D>, a: Activation) -> Tensor<D> {
    match a {
        Activation::Swish => activation::silu(x),
        Activation::Relu => activation::relu(x),
        Activation::Tanh => activation::tanh(x),
    }
}

/// A multilayer perceptron: `num_layers` hidden layers with the activation, then a linear output.
#[derive(Module, Debug)]
pub struct Mlp {
    /// Hidden layers followed by the output layer.
    pub layers: Vec<Linear>,
    /// Hidden activation.
    #[module(skip)]
    pub activation: Activation,
}

impl Mlp {
    /// A new MLP `input → hidden×layers → output` with burn's default (PyTorch-like) initialisation.
    /// Build it inside [`seeded_init`] for weights that depend on the seed only.
    pub fn new(input: usize, hidden: usize, layers: usize, output: usize, activation: Activation, device: &Device) -> Self {
        let mut dims = vec![input];
        dims.extend(std::iter::repeat_n(hidden, layers));
        dims.push(output);
        let layers: Vec<Linear> = dims.windows(2).map(|w| LinearConfig::new(w[0], w[1]).init(device)).collect();
        // Draw the weights now, in layer order, rather than lazily at first use (see `seeded_init`).
        for layer in &layers {
            let _ = layer.weight.val();
            if let Some(bias) = &layer.bias {
                let _ = bias.val();
            }
        }
        Mlp { layers, activation }
    }

    /// Forward pass on a `[batch, input]` tensor.
    pub fn forward(&self, mut x: Tensor<2>) -> Tensor<2> {
        let last = self.layers.len() - 1;
        for (i, layer) in self.layers.iter().enumerate() {
            x = layer.forward(x);
            if i < last {
                x = activate(x, self.activation);
            }
        }
        x
    }

    /// Polyak averaging `self ← τ·online + (1 − τ)·self`, parameter by parameter (both modules on
    /// the same kind of device; `online` is detached first).
    pub fn soft_update_from(&mut self, online: &Mlp, tau: f64) {
        for (t, o) in self.layers.iter_mut().zip(&online.layers) {
            let w = t.weight.val().mul_scalar(1.0 - tau) + o.weight.val().detach().mul_scalar(tau);
            t.weight = Param::from_tensor(w.detach()).set_require_grad(false);
            if let (Some(tb), Some(ob)) = (&t.bias, &o.bias) {
                let b = tb.val().mul_scalar(1.0 - tau) + ob.val().detach().mul_scalar(tau);
                t.bias = Some(Param::from_tensor(b.detach()).set_require_grad(false));
            }
        }
    }

    /// Layers as (weight `[out, in]` row-major, bias, out, in), for checkpoints.
    pub fn export(&self) -> Vec<PlainLinear> {
        self.layers
            .iter()
            .map(|l| {
                let [d_in, d_out] = l.weight.dims();
                let w = to_vec(l.weight.val().transpose());
                let b = l.bias.as_ref().map(|b| to_vec(b.val())).unwrap_or_else(|| vec![0.0; d_out]);
                PlainLinear { weight: w, bias: b, d_in, d_out }
            })
            .collect()
    }

    /// Rebuilds an MLP from exported layers on `device`.
    pub fn import(layers: &[PlainLinear], activation: Activation, device: &Device) -> Self {
        let layers = layers
            .iter()
            .map(|p| {
                // [out, in] → [in, out] in plain Rust so the tensor is contiguous (a transposed view
                // would multiply in another order and round differently).
                let w_t = tensor2(transpose(&p.weight, p.d_out, p.d_in), p.d_in, p.d_out, device);
                let b = Tensor::<1>::from_data(TensorData::new(p.bias.clone(), [p.d_out]), device);
                Linear { weight: Param::from_tensor(w_t), bias: Some(Param::from_tensor(b)) }
            })
            .collect();
        Mlp { layers, activation }
    }
}

/// The transpose `[cols, rows]` of a row-major `[rows, cols]` matrix.
pub fn transpose(m: &[f32], rows: usize, cols: usize) -> Vec<f32> {
    debug_assert_eq!(m.len(), rows * cols);
    let mut t = vec![0.0f32; m.len()];
    for r in 0..rows {
        for c in 0..cols {
            t[c * rows + r] = m[r * cols + c];
        }
    }
    t
}

/// A linear layer in plain Rust: `y = W·x + b`, `W` stored `[out, in]` row-major.
#[derive(Clone, Debug, PartialEq)]
pub struct PlainLinear {
    /// `[d_out, d_in]` row-major.
    pub weight: Vec<f32>,
    /// `[d_out]`.
    pub bias: Vec<f32>,
    /// Input size.
    pub d_in: usize,
    /// Output size.
    pub d_out: usize,
}

/// Plain-Rust MLP forward (single sample), used for deployment: a few µs, no tensor library.
pub fn plain_mlp_forward(layers: &[PlainLinear], activation: Activation, input: &[f32]) -> Vec<f32> {
    let mut x = input.to_vec();
    let last = layers.len() - 1;
    for (i, l) in layers.iter().enumerate() {
        let mut y = l.bias.clone();
        for (o, yo) in y.iter_mut().enumerate() {
            let row = &l.weight[o * l.d_in..(o + 1) * l.d_in];
            *yo += row.iter().zip(&x).map(|(w, v)| w * v).sum::<f32>();
        }
        if i < last {
            y.iter_mut().for_each(|v| *v = activation.apply(*v));
        }
        x = y;
    }
    x
}

/// Running mean and variance of observations (Chan et al.'s parallel update, as ML-Agents and
/// Stable-Baselines3 do), applied as `clip((x − mean) / sqrt(var + 1e-8), ±5)`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunningNorm {
    /// Per-component mean.
    pub mean: Vec<f64>,
    /// Per-component (population) variance.
    pub var: Vec<f64>,
    /// Number of samples seen (starts at a tiny positive count like SB3's epsilon).
    pub count: f64,
    /// Whether normalisation is applied at all.
    pub enabled: bool,
}

/// Normalised observations are clipped to ± this (ML-Agents and SB3 VecNormalize use 5 and 10; we
/// follow ML-Agents).
pub const NORM_CLIP: f64 = 5.0;

impl RunningNorm {
    /// Identity statistics for `dim` components.
    pub fn new(dim: usize, enabled: bool) -> Self {
        RunningNorm { mean: vec![0.0; dim], var: vec![1.0; dim], count: 1e-4, enabled }
    }

    /// Adds a batch of observations to the statistics (no-op when disabled).
    pub fn update(&mut self, batch: &[Vec<f32>]) {
        if !self.enabled || batch.is_empty() {
            return;
        }
        let n = batch.len() as f64;
        for d in 0..self.mean.len() {
            let bm = batch.iter().map(|o| f64::from(o[d])).sum::<f64>() / n;
            let bv = batch.iter().map(|o| (f64::from(o[d]) - bm).powi(2)).sum::<f64>() / n;
            let delta = bm - self.mean[d];
            let total = self.count + n;
            let m2 = self.var[d] * self.count + bv * n + delta * delta * self.count * n / total;
            self.mean[d] += delta * n / total;
            self.var[d] = m2 / total;
        }
        self.count += n;
    }

    /// The normalised observation.
    pub fn apply(&self, obs: &[f32]) -> Vec<f32> {
        if !self.enabled {
            return obs.to_vec();
        }
        obs.iter()
            .enumerate()
            .map(|(d, &x)| ((f64::from(x) - self.mean[d]) / (self.var[d] + 1e-8).sqrt()).clamp(-NORM_CLIP, NORM_CLIP) as f32)
            .collect()
    }
}

/// `log N(x; μ, σ)` summed over the last dimension, for `[batch, n]` tensors (result `[batch, 1]`).
pub fn gaussian_log_prob(x: Tensor<2>, mean: Tensor<2>, log_std: Tensor<2>) -> Tensor<2> {
    let ln_2pi = (2.0 * std::f64::consts::PI).ln();
    let z = (x - mean) * log_std.clone().neg().exp();
    (z.powi_scalar(2).mul_scalar(-0.5) - log_std - ln_2pi * 0.5).sum_dim(1)
}

/// `log(1 − tanh(u)²)` computed stably as `2·(ln 2 − u − softplus(−2u))`.
pub fn log_one_minus_tanh_sq(u: Tensor<2>) -> Tensor<2> {
    let sp = activation::softplus(u.clone().mul_scalar(-2.0), 1.0);
    (u.neg() - sp).add_scalar(std::f64::consts::LN_2).mul_scalar(2.0)
}

/// Log-density of `a = tanh(u)` with `u ~ N(μ, σ)`: `log N(u) − Σ log(1 − tanh(u)²)` (`[batch, 1]`).
pub fn squashed_log_prob(u: Tensor<2>, mean: Tensor<2>, log_std: Tensor<2>) -> Tensor<2> {
    gaussian_log_prob(u.clone(), mean, log_std) - log_one_minus_tanh_sq(u).sum_dim(1)
}

/// Scalar value of a one-element tensor.
pub fn scalar<const D: usize>(t: Tensor<D>) -> f64 {
    f64::from(to_vec(t)[0])
}

/// Global L2-norm gradient clipping over every parameter of `module` (burn's own clipping is per
/// parameter, which is not what PyTorch's `clip_grad_norm_` does). Returns the norm before clipping.
pub fn clip_grad_norm<M: Module>(grads: &mut burn::optim::GradientsParams, module: &M, max_norm: f64) -> f64 {
    use burn::module::{ModuleVisitor, ParamId};
    struct Ids(Vec<(ParamId, usize)>);
    impl ModuleVisitor for Ids {
        fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
            self.0.push((param.id, D));
        }
    }
    let mut ids = Ids(Vec::new());
    module.visit(&mut ids);
    fn sq<const D: usize>(g: &burn::optim::GradientsParams, id: ParamId) -> f64 {
        g.get::<D>(id).map(|t| scalar(t.powi_scalar(2).sum())).unwrap_or(0.0)
    }
    fn scale<const D: usize>(g: &mut burn::optim::GradientsParams, id: ParamId, s: f64) {
        if let Some(t) = g.remove::<D>(id) {
            g.register::<D>(id, t.mul_scalar(s));
        }
    }
    let total: f64 = ids.0.iter().map(|&(id, d)| if d == 1 { sq::<1>(grads, id) } else { sq::<2>(grads, id) }).sum();
    let norm = total.sqrt();
    if norm > max_norm {
        let s = max_norm / (norm + 1e-6);
        for &(id, d) in &ids.0 {
            if d == 1 { scale::<1>(grads, id, s) } else { scale::<2>(grads, id, s) }
        }
    }
    norm
}
