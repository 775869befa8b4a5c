//! Controllers that map an observation to an action: the trait every policy implements (scripted
//! baselines here, trained checkpoints in `magscan_policy`), plus the random and lawnmower baselines.

/// A controller: observation in, action (each component in [-1, 1]) out.
pub trait Policy: Send {
    /// Called at the start of every episode.
    fn reset(&mut self, _seed: u64) {}
    /// The action for this observation.
    fn act(&mut self, obs: &[f32]) -> Vec<f32>;
    /// A short name for logs and JSON ("random", "lawnmower", "ppo", ...).
    fn name(&self) -> String;
}
