//! The logic behind `magscan train`, `magscan sweep`, `magscan eval --env pendulum` and the
//! learning benchmark; the `magscan` binary only parses arguments and calls these.

use std::path::{Path, PathBuf};
use std::time::Instant;

use crate::error::{Context, Error};
use serde::Serialize;
use sim_core::env::{CapsuleEnv, EnvConfig, Environment};

use crate::config::{load_config, Behavior, Trainer};
use crate::pendulum::Pendulum;
use crate::trainer::{self, TrainOptions, TrainSummary, CSV_FILE};

/// Which environment to train on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EnvKind {
    /// The magnetic capsule coverage task (`sim_core::env::CapsuleEnv`).
    Capsule,
    /// Gymnasium's Pendulum-v1.
    Pendulum,
}

impl EnvKind {
    /// "capsule" or "pendulum".
    pub fn name(self) -> &'static str {
        match self {
            EnvKind::Capsule => "capsule",
            EnvKind::Pendulum => "pendulum",
        }
    }

    /// Parses "capsule" or "pendulum".
    pub fn parse(s: &str) -> crate::Result<Self> {
        match s {
            "capsule" => Ok(EnvKind::Capsule),
            "pendulum" => Ok(EnvKind::Pendulum),
            other => fail!(Config, "unknown environment `{other}`, expected `capsule` or `pendulum`"),
        }
    }
}

/// What to train on.
#[derive(Clone, Debug)]
pub enum EnvSpec {
    /// The capsule task with this environment config (world, reward, observation set).
    Capsule(EnvConfig),
    /// Pendulum-v1.
    Pendulum,
}

impl EnvSpec {
    /// The kind.
    pub fn kind(&self) -> EnvKind {
        match self {
            EnvSpec::Capsule(_) => EnvKind::Capsule,
            EnvSpec::Pendulum => EnvKind::Pendulum,
        }
    }

    /// The observation set name written into checkpoints.
    pub fn obs_set(&self) -> String {
        match self {
            EnvSpec::Capsule(c) => serde_json::to_value(c.observation).ok().and_then(|v| v.as_str().map(str::to_string)).unwrap_or_default(),
            EnvSpec::Pendulum => "pendulum".into(),
        }
    }
}

/// Trains `behavior` on `env`; `config_text` (if any) and `command_line` are written beside the
/// results so a run can be reproduced.
pub fn train_env(
    env: &EnvSpec,
    behavior: &Behavior,
    out: &Path,
    resume: Option<&Path>,
    init_from: Option<&Path>,
    progress: bool,
    provenance: Option<(&str, &str)>,
) -> crate::Result<TrainSummary> {
    if resume.is_none() && out.join(CSV_FILE).exists() {
        fail!(Run, "{} already holds a run; choose another --out or pass --resume", out.display());
    }
    let opts = TrainOptions {
        out_dir: out.to_path_buf(),
        resume: resume.map(Path::to_path_buf),
        init_from: init_from.map(Path::to_path_buf),
        env_kind: env.kind().name().into(),
        obs_set: env.obs_set(),
        progress,
        track_coverage: env.kind() == EnvKind::Capsule,
    };
    let n = behavior.env_settings.num_envs;
    // The environments are built and the checkpoints checked before the provenance is written, so a
    // refused start leaves `out` (a run the user resumes, say) as it was.
    let write = |(config_text, command_line): (&str, &str)| write_run_record(out, resume.is_some(), config_text, command_line, env);
    match env {
        EnvSpec::Pendulum if behavior.env_settings.reward.is_some() || !behavior.env_settings.stomachs.is_empty() => {
            fail!(Config, "env_settings.reward and env_settings.stomachs apply to the capsule task only, not to pendulum")
        }
        EnvSpec::Pendulum => start_run(vec![Pendulum::new(); n], behavior, &opts, provenance.map(|p| move || write(p))),
        EnvSpec::Capsule(c) => start_run(capsule_envs(c, &behavior.env_settings)?, behavior, &opts, provenance.map(|p| move || write(p))),
    }
}

/// Checks that the run can start ([`trainer::check_start`]), then writes its record (`write_record`:
/// the provenance) and trains.
fn start_run<E: Environment + 'static>(
    envs: Vec<E>,
    behavior: &Behavior,
    opts: &TrainOptions,
    write_record: Option<impl FnOnce() -> crate::Result<()>>,
) -> crate::Result<TrainSummary> {
    if let Some(first) = envs.first() {
        trainer::check_start(behavior, opts, first.obs_dim(), first.action_dim())?;
    }
    if let Some(write) = write_record {
        write()?;
    }
    trainer::train(envs, behavior, opts)
}

/// Writes what a run leaves beside its results before it starts, for `magscan train` and learner_node alike:
/// the provenance ([`write_provenance`]) and, for the capsule task, the world it trains in ([`write_world`]).
pub fn write_run_record(out: &Path, resumed: bool, config_text: &str, command_line: &str, env: &EnvSpec) -> crate::Result<()> {
    write_provenance(out, resumed, config_text, command_line)?;
    if let EnvSpec::Capsule(c) = env {
        write_world(out, resumed, &c.world)?;
    }
    Ok(())
}

/// The file beside a capsule run's policy that holds the world it trained in ([`write_world`]).
pub const WORLD_FILE: &str = "world.yaml";

/// Writes the world a capsule run trains in beside it ([`WORLD_FILE`], or `world.resumed.yaml` for a
/// resumed segment): `magscan eval` of a policy with that file beside it evaluates in that world
/// ([`world_beside`]), as `launch_scripts/closed_loop.sh` runs its nodes in it.
pub fn write_world(out: &Path, resumed: bool, world: &sim_core::world::WorldConfig) -> crate::Result<()> {
    let path = out.join(if resumed { "world.resumed.yaml" } else { WORLD_FILE });
    let yaml = serde_norway::to_string(world).map_err(|e| Error::Run(format!("cannot write the world config: {e}")))?;
    let text = format!("# The world this run trained in (`magscan eval --world-config` this file evaluates in it).\n{yaml}");
    std::fs::write(&path, text).map_err(|e| Error::file("cannot write", &path, e))
}

/// The world a checkpoint trained in: the [`WORLD_FILE`] beside it, if there is one. A run resumed in
/// another world wrote `world.resumed.yaml` too; the first segment's world stays the policy's, as the
/// config does (`config.yaml`).
pub fn world_beside(policy: &Path) -> Option<PathBuf> {
    let path = policy.parent()?.join(WORLD_FILE);
    path.is_file().then_some(path)
}

/// Writes what reproduces a run beside it: the config (`config.yaml`, or `config.resumed.yaml` for a
/// resumed segment) and the command line, appended to `command.txt`. Creates `out`.
pub fn write_provenance(out: &Path, resumed: bool, config_text: &str, command_line: &str) -> crate::Result<()> {
    std::fs::create_dir_all(out).map_err(|e| Error::file("cannot create", &out, e))?;
    let config_copy = out.join(if resumed { "config.resumed.yaml" } else { "config.yaml" });
    std::fs::write(&config_copy, config_text).map_err(|e| Error::file("cannot write", &config_copy, e))?;
    let cmd = out.join("command.txt");
    let mut text = std::fs::read_to_string(&cmd).unwrap_or_default();
    text.push_str(command_line);
    text.push('\n');
    std::fs::write(&cmd, text).map_err(|e| Error::file("cannot write", &cmd, e))
}

/// The training environments of the capsule task: `num_envs` copies of `config`, with the reward of
/// `env_settings.reward` and each environment's stomach from `env_settings.stomachs` (if given).
pub fn capsule_envs(config: &EnvConfig, settings: &crate::config::EnvSettings) -> crate::Result<Vec<CapsuleEnv>> {
    capsule_envs_range(config, settings, 0..settings.num_envs)
}

/// Environments `range` of [`capsule_envs`] (a rollout worker's share): environment `i` gets the
/// stomach it gets in the whole set.
pub fn capsule_envs_range(config: &EnvConfig, settings: &crate::config::EnvSettings, range: std::ops::Range<usize>) -> crate::Result<Vec<CapsuleEnv>> {
    let mut c = config.clone();
    if let Some(reward) = &settings.reward {
        c.reward = reward.clone();
    }
    c.waypoint_hold_steps = settings.waypoint_hold_steps;
    if settings.stomachs.is_empty() {
        return Ok(CapsuleEnv::many(c, range.len())?);
    }
    range
        .map(|i| {
            let stomach = &settings.stomachs[i % settings.stomachs.len()];
            let mut ci = c.clone();
            ci.world.stomach = stomach.clone();
            CapsuleEnv::new(ci).with_context(|| format!("env_settings.stomachs: `{stomach}`"))
        })
        .collect()
}

/// `magscan train`: reads the config (with `max_steps` overridden if given) and trains, continuing
/// `resume` or starting from the networks of `init_from` ([`trainer::initial_weights`]) if given.
#[allow(clippy::too_many_arguments)]
pub fn train_command(
    env: &EnvSpec,
    config: &Path,
    out: &Path,
    resume: Option<&Path>,
    init_from: Option<&Path>,
    max_steps: Option<u64>,
    command_line: &str,
) -> crate::Result<TrainSummary> {
    let mut behavior = load_config(config)?;
    if let Some(n) = max_steps {
        if n == 0 {
            fail!(Config, "--max-steps must be positive");
        }
        behavior.max_steps = n;
    }
    let text = std::fs::read_to_string(config).map_err(|e| Error::file("cannot read config", &config, e))?;
    train_env(env, &behavior, out, resume, init_from, true, Some((&text, command_line)))
}

/// Pendulum evaluation result (`magscan eval --env pendulum --json`).
#[derive(Clone, Debug, Serialize)]
pub struct PendulumEval {
    /// Mean of `returns`.
    pub mean_return: f64,
    /// Return of every episode.
    pub returns: Vec<f64>,
}

/// Evaluates a Pendulum checkpoint over `episodes` deterministic episodes (seeds `seed`, `seed+1`, ...).
pub fn eval_pendulum(ckpt: &Path, episodes: usize, seed: u64) -> crate::Result<PendulumEval> {
    let mut policy = crate::load_policy(ckpt)?;
    if policy.env_kind() != "pendulum" {
        fail!(Checkpoint, "checkpoint {} was trained on `{}`, not pendulum", ckpt.display(), policy.env_kind());
    }
    let mut env = Pendulum::new();
    policy.check_dims(env.obs_dim(), env.action_dim())?;
    let returns = trainer::evaluate(&mut env, &mut policy, episodes, seed);
    let mean_return = returns.iter().sum::<f64>() / returns.len().max(1) as f64;
    Ok(PendulumEval { mean_return, returns })
}

/// Sets the learning rate of a behaviour.
pub fn with_learning_rate(b: &Behavior, lr: f64) -> Behavior {
    let mut b = b.clone();
    match &mut b.trainer {
        Trainer::Ppo(h) => h.learning_rate = lr,
        Trainer::Sac(h) => h.learning_rate = lr,
    }
    b
}

/// `magscan sweep`: one run per learning rate into `out/{algo}_lr{lr}`, then one PNG per curve
/// overlaying the rates (`out/{algo}_{curve}.png`), and, when `out` holds runs of both algorithms,
/// `out/ppo_vs_sac.png` comparing each algorithm's run at its Table I rate (or its first rate).
pub fn sweep_command(
    env: &EnvSpec,
    behavior: &Behavior,
    lrs: &[f64],
    out: &Path,
    max_steps: Option<u64>,
    command_line: &str,
) -> crate::Result<Vec<(f64, TrainSummary)>> {
    if lrs.is_empty() {
        fail!(Config, "--lr needs at least one learning rate");
    }
    let algo = behavior.trainer.name();
    let mut b = behavior.clone();
    if let Some(m) = max_steps {
        b.max_steps = m;
        b.checkpoint_interval = b.checkpoint_interval.min(m).max(1);
        // At least 20 points per curve: a short study with the full run's summary_freq draws 3 points.
        b.summary_freq = b.summary_freq.min(m / 20).max(1);
    }
    std::fs::create_dir_all(out).map_err(|e| Error::file("cannot create", &out, e))?;
    let mut results = Vec::new();
    for &lr in lrs {
        let run = out.join(format!("{algo}_lr{lr:e}"));
        let cfg = serde_json::to_string_pretty(&with_learning_rate(&b, lr))?;
        let started = Instant::now();
        let s = train_env(env, &with_learning_rate(&b, lr), &run, None, None, true, Some((&cfg, command_line)))?;
        eprintln!("{algo} lr {lr:e}: {} steps in {:.0} s ({:.0} steps/s)", s.steps, started.elapsed().as_secs_f64(), s.steps_per_s);
        results.push((lr, s));
    }
    let runs: Vec<(String, PathBuf)> = lrs.iter().map(|lr| (format!("lr {lr:e}"), out.join(format!("{algo}_lr{lr:e}")).join(CSV_FILE))).collect();
    crate::plots::plot_overlay(&runs, out, &format!("{algo}_"))?;
    compare_if_both(out)?;
    Ok(results)
}

/// Draws `out/ppo_vs_sac.png` when `out` holds sweep runs of both algorithms.
pub fn compare_if_both(out: &Path) -> crate::Result<()> {
    let pick = |algo: &str, preferred: f64| -> Option<(String, PathBuf)> {
        let preferred = out.join(format!("{algo}_lr{preferred:e}")).join(CSV_FILE);
        if preferred.exists() {
            return Some((algo.to_uppercase(), preferred));
        }
        let mut dirs: Vec<PathBuf> = std::fs::read_dir(out)
            .ok()?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.file_name().and_then(|n| n.to_str()).is_some_and(|n| n.starts_with(&format!("{algo}_lr"))))
            .map(|p| p.join(CSV_FILE))
            .filter(|p| p.exists())
            .collect();
        dirs.sort();
        dirs.into_iter().next().map(|p| (algo.to_uppercase(), p))
    };
    // Table I rates: PPO 1e-3, SAC 5e-4.
    if let (Some(p), Some(s)) = (pick("ppo", 1e-3), pick("sac", 5e-4)) {
        crate::plots::plot_comparison(&[p, s], &out.join("ppo_vs_sac.png"))?;
    }
    Ok(())
}

/// Benchmark results (medians over the timed repetitions), ms.
#[derive(Clone, Debug, Serialize)]
pub struct BenchResult {
    /// Hidden activation used.
    pub activation: String,
    /// One SAC update (actor + twin critics + α, batch 512, 2×128), ms.
    pub sac_update_ms: f64,
    /// The same in ML-Agents' order (`concurrent_actor_update`) on two compute threads, ms.
    pub sac_update_concurrent_2_threads_ms: f64,
    /// The fused learner's update (`fused_learner: true`): SB3's order on one thread, ML-Agents' on two, ms.
    pub sac_update_fused_ms: [f64; 2],
    /// One PPO minibatch (forward + backward + Adam, batch 512, 2×128), ms.
    pub ppo_minibatch_ms: f64,
    /// The same with the fused learner (`fused_learner: true`), ms.
    pub ppo_minibatch_fused_ms: f64,
    /// A Pendulum PPO minibatch (batch 64, 2×64 tanh, SB3's) with burn and with the fused learner, ms.
    pub ppo_pendulum_minibatch_ms: [f64; 2],
    /// One deterministic action of a loaded checkpoint (plain Rust), µs.
    pub inference_us: f64,
    /// GEMM FLOPs of one SAC update ([`sac_update_flops`]).
    pub sac_update_flops: f64,
    /// GEMM FLOPs of one PPO minibatch ([`ppo_minibatch_flops`]).
    pub ppo_minibatch_flops: f64,
    /// GEMM FLOPs of one Pendulum PPO minibatch.
    pub ppo_pendulum_minibatch_flops: f64,
}

/// Multiply-add FLOPs of one forward pass of an MLP `input → hidden × layers → output` on `batch` rows.
pub fn mlp_forward_flops(batch: usize, input: usize, hidden: usize, layers: usize, output: usize) -> f64 {
    let weights = input * hidden + hidden * hidden * layers.saturating_sub(1) + hidden * output;
    2.0 * (batch * weights) as f64
}

/// GEMM FLOPs of one SAC update (`Sac::update_once`): targets (actor and both target critics forward
/// on the next observations), the critic step (both critics forward and backward), the actor step
/// (actor forward and backward; both critics forward and backward to their inputs only, their weights
/// being frozen there). A backward pass costs two forward passes (the gradients of the inputs and of the
/// weights), one without the weights'; element-wise work and Adam are left out.
pub fn sac_update_flops(batch: usize, obs_dim: usize, act_dim: usize, hidden: usize, layers: usize) -> f64 {
    let actor = mlp_forward_flops(batch, obs_dim, hidden, layers, 2 * act_dim);
    let critic = mlp_forward_flops(batch, obs_dim + act_dim, hidden, layers, 1);
    (actor + 2.0 * critic) + 3.0 * 2.0 * critic + 3.0 * actor + 2.0 * 2.0 * critic
}

/// GEMM FLOPs of one PPO minibatch: actor and critic forward and backward.
pub fn ppo_minibatch_flops(batch: usize, obs_dim: usize, act_dim: usize, hidden: usize, layers: usize) -> f64 {
    3.0 * (mlp_forward_flops(batch, obs_dim, hidden, layers, act_dim) + mlp_forward_flops(batch, obs_dim, hidden, layers, 1))
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

/// A Table I SAC (`concurrent`: in ML-Agents' update order; `fused`: the hand-fused learner) with a replay
/// buffer of random transitions, to time updates on (`magscan bench`, `cargo bench --workspace --bench updates`).
pub fn bench_sac(obs_dim: usize, act_dim: usize, activation: &str, concurrent: bool, fused: bool) -> (crate::config::Behavior, crate::sac::Sac) {
    let text = format!("behaviors:\n  b:\n    trainer_type: sac\n    hyperparameters: {{concurrent_actor_update: {concurrent}, fused_learner: {fused}}}\n    network_settings: {{activation: {activation}}}\n");
    let behavior = crate::config::parse_config(&text, "bench").expect("valid");
    let Trainer::Sac(h) = &behavior.trainer else { unreachable!() };
    let mut sac = crate::sac::Sac::new(&behavior, h, obs_dim, act_dim, 0);
    sac.fill_random(4096);
    (behavior, sac)
}

/// The median wall time of `reps` SAC updates after 5 warm-up ones, ms.
fn median_update_ms(sac: &mut crate::sac::Sac, reps: usize) -> f64 {
    for _ in 0..5 {
        sac.update_once(0);
    }
    median(
        (0..reps)
            .map(|_| {
                let t = Instant::now();
                sac.update_once(0);
                t.elapsed().as_secs_f64() * 1e3
            })
            .collect(),
    )
}

/// Times one SAC update (one compute thread, and in ML-Agents' order on two), one PPO minibatch and one
/// inference.
pub fn bench(obs_dim: usize, act_dim: usize, reps: usize, activation: &str) -> BenchResult {
    crate::on_compute_thread(|| {
        let (behavior, mut sac) = bench_sac(obs_dim, act_dim, activation, false, false);
        let sac_ms = median_update_ms(&mut sac, reps);
        let (_, mut sac_concurrent) = bench_sac(obs_dim, act_dim, activation, true, false);
        let sac_concurrent_ms = crate::compute_pool(2).install(|| median_update_ms(&mut sac_concurrent, reps));
        let (_, mut fused) = bench_sac(obs_dim, act_dim, activation, false, true);
        let (_, mut fused_concurrent) = bench_sac(obs_dim, act_dim, activation, true, true);
        let sac_update_fused_ms = [median_update_ms(&mut fused, reps), crate::compute_pool(2).install(|| median_update_ms(&mut fused_concurrent, reps))];
        let Trainer::Sac(h) = &behavior.trainer else { unreachable!() };
        let ppo_ms = crate::ppo::bench_minibatch(obs_dim, act_dim, reps, activation);
        let ppo_fused_ms = crate::ppo::bench_minibatch_fused(obs_dim, act_dim, reps, activation, 512, 128);
        let pendulum = [crate::ppo::bench_minibatch_sized(3, 1, reps, "tanh", 64, 64), crate::ppo::bench_minibatch_fused(3, 1, reps, "tanh", 64, 64)];
        let ck = crate::Algorithm::checkpoint(
            &sac,
            crate::checkpoint::CheckpointMeta {
                algo: String::new(),
                env_kind: "bench".into(),
                obs_set: "bench".into(),
                obs_dim,
                action_dim: act_dim,
                step: 0,
                behavior: behavior.clone(),
            },
        );
        let policy = crate::LoadedPolicy::from_checkpoint(&ck).expect("own checkpoint");
        let obs = vec![0.1f32; obs_dim];
        let n = 20_000;
        let t = Instant::now();
        let mut acc = 0.0f32;
        for _ in 0..n {
            acc += policy.action(std::hint::black_box(&obs))[0];
        }
        std::hint::black_box(acc);
        let ns = &behavior.network_settings;
        BenchResult {
            activation: activation.to_string(),
            sac_update_ms: sac_ms,
            sac_update_concurrent_2_threads_ms: sac_concurrent_ms,
            sac_update_fused_ms,
            ppo_minibatch_ms: ppo_ms,
            ppo_minibatch_fused_ms: ppo_fused_ms,
            ppo_pendulum_minibatch_ms: pendulum,
            inference_us: t.elapsed().as_secs_f64() * 1e6 / n as f64,
            sac_update_flops: sac_update_flops(h.batch_size, obs_dim, act_dim, ns.hidden_units, ns.num_layers),
            ppo_minibatch_flops: ppo_minibatch_flops(512, obs_dim, act_dim, ns.hidden_units, ns.num_layers),
            ppo_pendulum_minibatch_flops: ppo_minibatch_flops(64, 3, 1, 64, 2),
        }
    })
}
