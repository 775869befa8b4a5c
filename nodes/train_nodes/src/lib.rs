//! Training across machines over the ROS 2 graph: `rollout_node` steps its share of the
//! environments with the newest policy it received and publishes `RolloutBatch`es; `learner_node`
//! runs PPO (synchronously) or SAC (asynchronously) from `magscan_policy::distributed` on them and
//! publishes `PolicyWeights`. This crate only wires the loops to DDS ([`dds`]) and builds the
//! environments from each node's config; the protocol is documented in that module and in
//! docs/ARCHITECTURE.md ("Training across machines").
#![warn(missing_docs)]

pub mod dds;

use std::path::{Path, PathBuf};
use std::time::Duration;

use anyhow::{bail, Context};
use magscan_policy::commands::{capsule_envs_range, EnvKind, EnvSpec};
use magscan_policy::config::{load_config, Behavior};
use magscan_policy::distributed::{self, LearnerIo, LearnerOptions, Share, WorkerIo, WorkerOptions, WorkerSummary};
use magscan_policy::pendulum::Pendulum;
use magscan_policy::trainer::{TrainOptions, TrainSummary};
use serde::{Deserialize, Serialize};
use sim_core::env::{EnvConfig, Environment, ObsSet};
use sim_core::world::WorldConfig;

/// The rollout node's default name (worker k is usually started as `-r __node:=rollout_k`).
pub const ROLLOUT_NODE: &str = "rollout_node";
/// The learner node's name.
pub const LEARNER_NODE: &str = "learner_node";

/// What both nodes train on: the same values on every host, or the batches do not fit together.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TaskConfig {
    /// `capsule` or `pendulum`.
    pub env: String,
    /// Trainer config (ML-Agents YAML shape), e.g. configs/ppo.yaml. Required.
    pub config: String,
    /// Overrides the config's `max_steps` when positive (`magscan train --max-steps`).
    pub max_steps: u64,
    /// Capsule observation set (an `ObsSet` name: `paper`, `extended`, `relative` or `frontier`).
    pub observation: String,
    /// The capsule world (as in configs/world.yaml; `-p world.stomach:=builtin:3`, ...).
    pub world: WorldConfig,
}

impl Default for TaskConfig {
    fn default() -> Self {
        TaskConfig { env: "capsule".into(), config: String::new(), max_steps: 0, observation: "paper".into(), world: WorldConfig::default() }
    }
}

impl TaskConfig {
    /// The behaviour (config file with `max_steps` applied) and the environment spec; one-line errors.
    pub fn load(&self) -> anyhow::Result<(Behavior, EnvSpec)> {
        if self.config.is_empty() {
            bail!("no trainer config: pass -p config:=FILE (e.g. configs/pendulum_ppo.yaml)");
        }
        let mut behavior = load_config(Path::new(&self.config))?;
        if self.max_steps > 0 {
            behavior.max_steps = self.max_steps;
        }
        let spec = match EnvKind::parse(&self.env)? {
            EnvKind::Pendulum => EnvSpec::Pendulum,
            EnvKind::Capsule => {
                let observation: ObsSet = self.observation.parse()?;
                EnvSpec::Capsule(EnvConfig { world: self.world.clone(), observation, ..EnvConfig::default() })
            }
        };
        if matches!(spec, EnvSpec::Pendulum) && (behavior.env_settings.reward.is_some() || !behavior.env_settings.stomachs.is_empty()) {
            bail!("env_settings.reward and env_settings.stomachs apply to the capsule task only, not to pendulum");
        }
        Ok((behavior, spec))
    }
}

/// Parameters of `rollout_node`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RolloutNodeConfig {
    /// The task (same on every node).
    pub task: TaskConfig,
    /// This worker's index, 0..workers.
    pub worker_index: usize,
    /// Workers splitting `env_settings.num_envs` (worker k steps a contiguous share).
    pub workers: usize,
    /// SAC: time steps per batch.
    pub steps_per_batch: usize,
    /// SAC: batches per weights version before the worker waits for newer weights.
    pub max_batches_ahead: usize,
}

impl Default for RolloutNodeConfig {
    fn default() -> Self {
        RolloutNodeConfig { task: TaskConfig::default(), worker_index: 0, workers: 1, steps_per_batch: 64, max_batches_ahead: 8 }
    }
}

/// Parameters of `learner_node`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct LearnerNodeConfig {
    /// The task (same on every node).
    pub task: TaskConfig,
    /// Output directory (the layout of `magscan train`). Required.
    pub out: String,
    /// Checkpoint to resume from (`DIR/checkpoint.safetensors`); empty for a new run.
    pub resume: String,
    /// A policy whose networks a new run starts from (fine-tuning, as `magscan train --init-from`);
    /// empty for fresh networks.
    pub init_from: String,
    /// Workers to wait for in the first round.
    pub workers: usize,
    /// How long the first round waits for all of them, s.
    pub start_timeout_s: f64,
    /// A worker silent this long is dropped, s.
    pub worker_timeout_s: f64,
    /// SAC: publish new weights every this many updates (K).
    pub publish_every: u64,
}

impl Default for LearnerNodeConfig {
    fn default() -> Self {
        LearnerNodeConfig {
            task: TaskConfig::default(),
            out: String::new(),
            resume: String::new(),
            init_from: String::new(),
            workers: 1,
            start_timeout_s: 60.0,
            worker_timeout_s: 30.0,
            publish_every: 10,
        }
    }
}

fn seconds(name: &str, s: f64) -> anyhow::Result<Duration> {
    if !(s.is_finite() && s > 0.0) {
        bail!("{name} must be a positive number of seconds, got {s}");
    }
    Ok(Duration::from_secs_f64(s))
}

/// Runs a rollout worker with `io` until the learner ends training.
pub fn run_rollout(c: &RolloutNodeConfig, name: &str, io: &mut (impl WorkerIo + Send)) -> anyhow::Result<WorkerSummary> {
    let (behavior, spec) = c.task.load()?;
    let share = Share::of(c.worker_index, c.workers, behavior.env_settings.num_envs)?;
    if c.steps_per_batch == 0 || c.max_batches_ahead == 0 {
        bail!("steps_per_batch and max_batches_ahead must be positive");
    }
    let o = WorkerOptions {
        name: name.to_string(),
        share,
        steps_per_batch: c.steps_per_batch,
        max_batches_ahead: c.max_batches_ahead,
        noise_seed: behavior.env_settings.seed.wrapping_add(1 + c.worker_index as u64),
    };
    match spec {
        EnvSpec::Pendulum => Ok(distributed::run_worker(vec![Pendulum::new(); share.count], &behavior, &o, io)?),
        EnvSpec::Capsule(config) => {
            let envs = capsule_envs_range(&config, &behavior.env_settings, share.first..share.first + share.count)?;
            Ok(distributed::run_worker(envs, &behavior, &o, io)?)
        }
    }
}

/// Runs the learner with `io`; writes `out` as `magscan train` does, with `command_line` and the
/// config beside it.
pub fn run_learner(c: &LearnerNodeConfig, command_line: &str, io: &mut (impl LearnerIo + Send)) -> anyhow::Result<TrainSummary> {
    let (behavior, spec) = c.task.load()?;
    if c.out.is_empty() {
        bail!("no output directory: pass -p out:=DIR");
    }
    if c.workers == 0 {
        bail!("workers must be at least 1");
    }
    let out = PathBuf::from(&c.out);
    let resume = (!c.resume.is_empty()).then(|| PathBuf::from(&c.resume));
    let init_from = (!c.init_from.is_empty()).then(|| PathBuf::from(&c.init_from));
    if resume.is_none() && out.join(magscan_policy::trainer::CSV_FILE).exists() {
        bail!("{} already holds a run; choose another out or pass -p resume:={}/checkpoint.safetensors", out.display(), out.display());
    }
    let (obs_dim, act_dim) = match &spec {
        EnvSpec::Pendulum => (Pendulum::new().obs_dim(), Pendulum::new().action_dim()),
        EnvSpec::Capsule(config) => {
            let e = capsule_envs_range(config, &behavior.env_settings, 0..1)?;
            (e[0].obs_dim(), e[0].action_dim())
        }
    };
    let text = std::fs::read_to_string(&c.task.config).with_context(|| format!("cannot read config {}", c.task.config))?;
    let resumed = resume.is_some();
    let opts = TrainOptions {
        out_dir: out.clone(),
        resume,
        init_from,
        env_kind: spec.kind().name().into(),
        obs_set: spec.obs_set(),
        progress: true,
        track_coverage: spec.kind() == EnvKind::Capsule,
    };
    // Checked before the provenance is written, so a refused start leaves `out` as it was.
    magscan_policy::trainer::check_start(&behavior, &opts, obs_dim, act_dim)?;
    // As `magscan train`: the world beside the policy too, so `magscan eval` of it evaluates in the world it
    // trained in (before, a learner_node run had no world.yaml, and eval silently used the default world).
    magscan_policy::commands::write_run_record(&out, resumed, &text, command_line, &spec)?;
    let lo = LearnerOptions {
        workers: c.workers,
        start_timeout: seconds("start_timeout_s", c.start_timeout_s)?,
        worker_timeout: seconds("worker_timeout_s", c.worker_timeout_s)?,
        publish_every: c.publish_every.max(1),
    };
    Ok(distributed::run_learner(&behavior, &opts, &lo, obs_dim, act_dim, io)?)
}

#[cfg(test)]
mod tests {
    use super::*;
    use magscan_msgs::{PolicyWeights, RolloutBatch};
    use magscan_policy::distributed::Recv;

    /// A learner's transport that is stopped at once (the learner saves and ends).
    struct StoppedAtOnce;

    impl LearnerIo for StoppedAtOnce {
        fn batch(&mut self, _timeout: Duration) -> Recv<RolloutBatch> {
            Recv::Stopped
        }
        fn publish(&mut self, _weights: &PolicyWeights) -> magscan_policy::Result<()> {
            Ok(())
        }
        fn log(&mut self, _line: &str) {}
    }

    /// learner_node wrote no world.yaml, so `magscan eval` of its policy evaluated it in the default world, not
    /// the one it trained in.
    #[test]
    fn regression_a_capsule_learner_writes_the_world_it_trains_in_beside_its_run() {
        let dir = tempfile::tempdir().unwrap();
        let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        let mut c = LearnerNodeConfig::default();
        c.task.config = repo.join("configs/capsule_ppo_500k.yaml").display().to_string();
        c.task.world.stomach = "builtin:3".into();
        c.task.world.stomach_scale = 1.1;
        c.out = dir.path().join("run").display().to_string();
        run_learner(&c, "learner_node --ros-args -p task.world.stomach:=builtin:3", &mut StoppedAtOnce).unwrap();
        let beside = magscan_policy::commands::world_beside(&dir.path().join("run").join(magscan_policy::trainer::POLICY_FILE)).expect("world.yaml beside the policy");
        let world: WorldConfig = serde_norway::from_str(&std::fs::read_to_string(beside).unwrap()).unwrap();
        assert_eq!(world, c.task.world);
    }
}
