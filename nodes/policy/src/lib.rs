//! Policies and learning for magscan: networks (burn, flex CPU backend), PPO and SAC, ML-Agents
//! style trainer configs, safetensors checkpoints, the generic training loop, Pendulum-v1 for
//! validation, and [`LoadedPolicy`], a trained checkpoint as a [`sim_core::baselines::Policy`].
#![warn(missing_docs)]

#[macro_use]
pub mod error;
pub mod checkpoint;
pub mod commands;
pub mod config;
pub mod cpu;
pub mod distributed;
pub mod factory;
pub mod fused;
pub mod fused_sac;
pub mod imitation;
pub mod networks;
pub mod pendulum;
pub mod plots;
pub mod policy;
pub mod ppo;
pub mod resume;
pub mod sac;
pub mod trainer;

pub use error::{Error, Result};
pub use factory::PolicySpec;
pub use policy::{load_policy, ActionMode, LoadedPolicy};

use sim_core::env::BatchedStep;

/// Losses and entropy of one update (averaged over its minibatches).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct UpdateStats {
    /// Surrogate (PPO) or actor (SAC) loss.
    pub policy_loss: f64,
    /// Value (PPO) or critic (SAC) loss.
    pub value_loss: f64,
    /// Policy entropy (PPO: exact; SAC: −mean log π).
    pub entropy: f64,
    /// Mean value estimate on the update's data (PPO: V(s) of the rollout; SAC: Q1(s, a) of the minibatch).
    pub value_mean: f64,
    /// Mean regression target (PPO: the GAE returns; SAC: y = r + γ(1 − d)(min Q' − α log π')), so
    /// over-estimation or divergence shows in the CSV.
    pub value_target_mean: f64,
    /// Entropy coefficient in force (PPO: β; SAC: α).
    pub entropy_coef: f64,
}

impl UpdateStats {
    /// Adds every field of `other` (for averaging).
    pub fn accumulate(&mut self, other: &UpdateStats) {
        self.policy_loss += other.policy_loss;
        self.value_loss += other.value_loss;
        self.entropy += other.entropy;
        self.value_mean += other.value_mean;
        self.value_target_mean += other.value_target_mean;
        self.entropy_coef += other.entropy_coef;
    }

    /// Every field divided by `k`.
    pub fn divided(&self, k: f64) -> UpdateStats {
        UpdateStats {
            policy_loss: self.policy_loss / k,
            value_loss: self.value_loss / k,
            entropy: self.entropy / k,
            value_mean: self.value_mean / k,
            value_target_mean: self.value_target_mean / k,
            entropy_coef: self.entropy_coef / k,
        }
    }
}

/// What the training loop needs from a learner.
pub trait Algorithm {
    /// Exploration actions (each in [-1, 1]) for the current observation of every environment.
    fn act(&mut self, obs: &[Vec<f32>], total_steps: u64) -> Vec<Vec<f32>>;
    /// Stores the batched step that followed the last `act`, and updates when due (unless
    /// [`Algorithm::overlaps_env_steps`]: then the due updates wait for [`Algorithm::run_pending_updates`]).
    fn observe(&mut self, steps: &[BatchedStep], total_steps: u64) -> Option<UpdateStats>;
    /// Whether the trainer should run the updates due after a batch while the environments step the next
    /// one (SAC's `overlap_env_steps`).
    fn overlaps_env_steps(&self) -> bool {
        false
    }
    /// Makes the updates that fell due at the last `observe` and were left for later, if any.
    fn run_pending_updates(&mut self) -> Option<UpdateStats> {
        None
    }
    /// The learning rate in force at `step`.
    fn learning_rate(&self, step: u64) -> f64;
    /// Deterministic actions (for evaluation).
    fn deterministic(&mut self, obs: &[Vec<f32>]) -> Vec<Vec<f32>>;
    /// A checkpoint of the current state (`meta.algo` and `meta.behavior` are filled in).
    fn checkpoint(&self, meta: checkpoint::CheckpointMeta) -> checkpoint::Checkpoint;
}

static COMPUTE_THREADS: std::sync::OnceLock<usize> = std::sync::OnceLock::new();

/// Sets how many threads network arithmetic gets in this process ([`on_compute_thread`]; `magscan train
/// --compute-threads`), before its first use. Errors when it is zero or already in force with another
/// count. The thread count changes no bit: burn flex splits a product over its output, never its sums.
pub fn set_compute_threads(threads: usize) -> Result<()> {
    if threads == 0 {
        fail!(Config, "--compute-threads must be at least 1");
    }
    let set = *COMPUTE_THREADS.get_or_init(|| threads);
    if set != threads {
        fail!(Config, "network arithmetic already runs on {set} thread(s) in this process");
    }
    Ok(())
}

/// Threads for network arithmetic in this process (1 unless [`set_compute_threads`] said otherwise).
pub fn compute_threads() -> usize {
    *COMPUTE_THREADS.get_or_init(|| 1)
}

/// Runs `f` on the threads reserved for network arithmetic (burn flex uses rayon). One by default: a
/// second measured no faster for one PPO minibatch or one SAC update in SB3's order, and it leaves a core
/// to the simulator; SAC in ML-Agents' order (`concurrent_actor_update`) runs its critic and actor steps
/// on two (`cargo bench --workspace --bench updates`).
pub fn on_compute_thread<R: Send>(f: impl FnOnce() -> R + Send) -> R {
    static POOL: std::sync::OnceLock<rayon::ThreadPool> = std::sync::OnceLock::new();
    POOL.get_or_init(|| compute_pool(compute_threads())).install(f)
}

/// A rayon pool of `threads` threads for network arithmetic (see [`on_compute_thread`]).
pub fn compute_pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .thread_name(|i| format!("magscan-nn{i}"))
        .build()
        .expect("a rayon pool of a few threads always builds")
}
