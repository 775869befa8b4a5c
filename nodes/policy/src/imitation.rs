//! DAgger (Ross, Gordon and Bagnell, AISTATS 2011): a policy that imitates the privileged planner
//! ([`sim_core::planner`], issue 9's coverage ceiling) from the observations a real system has.
//!
//! The planner looks ahead on copies of the true world, which no deployable policy can; the policies
//! trained by reward alone lack that look-ahead and fall far short of it on stomachs they have not seen.
//! Here the planner is the teacher instead: round 0 lets it drive and records, at every control step,
//! the observation and the planner's action; each later round lets the student drive (its mean action)
//! and records the planner's action for the states the *student* reaches, so the student learns to
//! recover from its own mistakes. After every round the student (the PPO actor's network:
//! `network_settings` of the config, its observation normaliser) is fitted to every recorded pair by
//! mean squared error, and written as a PPO policy file that `magscan eval`, policy_node and
//! `closed_loop.sh` load as they load any other.
//!
//! Every hyperparameter is at the top of this file or in [`ImitationOptions`]. The episodes run one after
//! the other; the planner's candidates run in parallel inside each step.

use std::io::Write;
use std::path::{Path, PathBuf};

use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use sim_core::env::{EnvConfig, Environment};
use sim_core::episode::ReportCoverage;
use sim_core::planner::{Planner, PlannerConfig};

use crate::checkpoint::{Checkpoint, CheckpointMeta};
use crate::config::Behavior;
use crate::error::Error;
use crate::fused::{Adam, FusedMlp};
use crate::networks::{self, Mlp, RunningNorm};

/// Passes over the whole recorded data after each round.
pub const EPOCHS_PER_ROUND: usize = 30;
/// Pairs per gradient step.
pub const BATCH_SIZE: usize = 512;
/// Adam's step size (constant).
pub const LEARNING_RATE: f64 = 1.0e-3;
/// Adam's ε (PyTorch's and burn's default).
pub const ADAM_EPSILON: f32 = 1.0e-8;
/// The log σ written beside the mean, so `--action-mode sample` has a distribution to sample: σ = 0.2, a
/// tenth of the action range. Imitation fits only the mean.
pub const LOG_STD: f32 = -1.609_438; // ln 0.2
/// Episode seeds are `SEED_BASE + round · episodes_per_round + episode`: below the evaluation seeds
/// (1,000,000 and up), so no evaluated episode's stomach or start is imitated.
pub const SEED_BASE: u64 = 0;

/// What one imitation run does.
#[derive(Clone, Debug)]
pub struct ImitationOptions {
    /// Rounds (round 0: the planner drives; later: the student drives, the planner labels).
    pub rounds: usize,
    /// Episodes recorded per round.
    pub episodes_per_round: usize,
    /// Output directory (policy.safetensors after every round, progress.csv, training.txt).
    pub out: PathBuf,
}

impl ImitationOptions {
    /// Refuses zero rounds or zero episodes per round (a one-line error naming the options).
    pub fn check(&self) -> crate::Result<()> {
        if self.rounds == 0 || self.episodes_per_round == 0 {
            fail!(Config, "--rounds and --episodes-per-round must be positive");
        }
        Ok(())
    }
}

/// One round's figures (a row of `progress.csv`).
#[derive(Clone, Debug, Serialize)]
pub struct RoundStats {
    /// Round, from 0.
    pub round: usize,
    /// Who drove: `planner` or `student`.
    pub driver: &'static str,
    /// Recorded pairs so far.
    pub pairs: usize,
    /// Mean coverage of the round's episodes at 60, 120 and 150 s, % (the driver's).
    pub coverage_60: f64,
    /// At 120 s.
    pub coverage_120: f64,
    /// At 150 s.
    pub coverage_150: f64,
    /// Episodes of the round that ended before the time limit.
    pub ended_early: usize,
    /// Mean squared error of the student on all pairs after the round's fit.
    pub mse: f64,
    /// Wall time of the round's episodes, s.
    pub rollout_s: f64,
    /// Wall time of the fit, s.
    pub fit_s: f64,
}

/// The student: the actor network and its observation normaliser.
struct Student {
    net: FusedMlp,
    norm: RunningNorm,
    adam: Adam,
}

impl Student {
    fn act(&self, obs: &[f32]) -> Vec<f32> {
        let x = self.norm.apply(obs);
        self.net.forward(&x, 1).into_iter().map(|a| a.clamp(-1.0, 1.0)).collect()
    }

    /// `epochs` passes of minibatch Adam on the squared error to `targets`; the mean squared error after.
    fn fit(&mut self, obs: &[Vec<f32>], targets: &[f32], act_dim: usize, epochs: usize, rng: &mut ChaCha8Rng) -> f64 {
        let x: Vec<Vec<f32>> = obs.iter().map(|o| self.norm.apply(o)).collect();
        let obs_dim = x[0].len();
        let mut order: Vec<usize> = (0..x.len()).collect();
        for _ in 0..epochs {
            order.shuffle(rng);
            for batch in order.chunks(BATCH_SIZE) {
                let rows = batch.len();
                let mut input = Vec::with_capacity(rows * obs_dim);
                let mut target = Vec::with_capacity(rows * act_dim);
                for &i in batch {
                    input.extend_from_slice(&x[i]);
                    target.extend_from_slice(&targets[i * act_dim..(i + 1) * act_dim]);
                }
                let (y, tape) = self.net.forward_taped(input, rows);
                let scale = 2.0 / (rows * act_dim) as f32;
                let d_out: Vec<f32> = y.iter().zip(&target).map(|(y, t)| scale * (y - t)).collect();
                let mut grads = Vec::new();
                self.net.backward(&tape, d_out, rows, &mut grads);
                self.adam.step(self.net.params_mut(), &grads, LEARNING_RATE, ADAM_EPSILON);
            }
        }
        let mut squared = 0.0f64;
        for chunk in order.chunks(4096) {
            let input: Vec<f32> = chunk.iter().flat_map(|&i| x[i].iter().copied()).collect();
            let y = self.net.forward(&input, chunk.len());
            for (k, &i) in chunk.iter().enumerate() {
                for a in 0..act_dim {
                    squared += f64::from(y[k * act_dim + a] - targets[i * act_dim + a]).powi(2);
                }
            }
        }
        squared / (x.len() * act_dim) as f64
    }
}

/// Runs DAgger with the planner as the teacher (module docs); writes `out/policy.safetensors` after every
/// round and returns every round's figures.
pub fn imitate(env: &EnvConfig, behavior: &Behavior, opts: &ImitationOptions) -> crate::Result<Vec<RoundStats>> {
    opts.check()?;
    if behavior.env_settings.waypoint_hold_steps > 0 {
        // The planner teaches magnet-velocity actions, one per control step; a waypoint environment would read
        // them as waypoints.
        fail!(Config, "magscan imitate learns magnet-velocity actions; env_settings.waypoint_hold_steps is for magscan train");
    }
    std::fs::create_dir_all(&opts.out).map_err(|e| Error::file("cannot create", &opts.out, e))?;
    let obs_dim = env.observation.dim();
    let act_dim = 2;
    let ns = &behavior.network_settings;
    let seed = behavior.env_settings.seed;
    let device = networks::plain_device();
    let init = networks::seeded_init(&device, seed, || Mlp::new(obs_dim, ns.hidden_units, ns.num_layers, act_dim, ns.activation, &device)).export();
    let net = FusedMlp::from_plain(&init, ns.activation);
    let adam = Adam::for_sizes(net.params().map(Vec::len));
    let mut student = Student { net, norm: RunningNorm::new(obs_dim, ns.normalize), adam };
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (mut all_obs, mut all_targets): (Vec<Vec<f32>>, Vec<f32>) = (Vec::new(), Vec::new());
    let mut planner = Planner::new(PlannerConfig::default()).map_err(|e| Error::Config(e.to_string()))?;
    let progress_path = opts.out.join("progress.csv");
    let mut progress = std::fs::File::create(&progress_path).map_err(|e| Error::file("cannot write", &progress_path, e))?;
    writeln!(progress, "round,driver,pairs,coverage_60,coverage_120,coverage_150,ended_early,mse,rollout_s,fit_s").map_err(|e| Error::file("cannot write", &progress_path, e))?;
    let mut rounds = Vec::new();
    for round in 0..opts.rounds {
        let start = std::time::Instant::now();
        let driver = if round == 0 { "planner" } else { "student" };
        let mut round_obs = Vec::new();
        let (mut at, mut ended_early) = ([0.0f64; 3], 0);
        for e in 0..opts.episodes_per_round {
            let g = round * opts.episodes_per_round + e;
            // Episode g gets the stomach and reward environment g of a training run gets.
            let mut world = crate::commands::capsule_envs_range(env, &behavior.env_settings, g..g + 1)?.remove(0);
            let mut obs = world.reset(SEED_BASE + g as u64);
            planner.reset();
            let mut coverage_at = ReportCoverage::default();
            loop {
                let teacher = planner.act(&world);
                let action = if round == 0 { teacher.clone() } else { student.act(&obs) };
                round_obs.push(obs);
                all_targets.extend(teacher.iter().map(|a| a.clamp(-1.0, 1.0)));
                let step = world.step(&action);
                coverage_at.record(step.info.time_s, step.info.coverage_pct);
                obs = step.obs;
                if step.terminated || step.truncated {
                    ended_early += step.terminated as usize;
                    // An episode that ended early keeps its last coverage for the later report times.
                    for (sum, c) in at.iter_mut().zip(coverage_at.finished(step.info.coverage_pct)) {
                        *sum += c;
                    }
                    break;
                }
            }
        }
        let rollout_s = start.elapsed().as_secs_f64();
        student.norm.update(&round_obs);
        all_obs.extend(round_obs);
        let fit_start = std::time::Instant::now();
        let mse = student.fit(&all_obs, &all_targets, act_dim, EPOCHS_PER_ROUND, &mut rng);
        let fit_s = fit_start.elapsed().as_secs_f64();
        let n = opts.episodes_per_round as f64;
        let stats = RoundStats {
            round,
            driver,
            pairs: all_obs.len(),
            coverage_60: at[0] / n,
            coverage_120: at[1] / n,
            coverage_150: at[2] / n,
            ended_early,
            mse,
            rollout_s,
            fit_s,
        };
        let mut ck = Checkpoint::new(
            CheckpointMeta {
                algo: "ppo".into(),
                env_kind: "capsule".into(),
                obs_set: env.observation.name().into(),
                obs_dim,
                action_dim: act_dim,
                step: all_obs.len() as u64,
                behavior: behavior.clone(),
            },
            student.norm.clone(),
        );
        ck.put_layers("actor", &student.net.to_plain());
        ck.put("actor.log_std", vec![act_dim], vec![LOG_STD; act_dim]);
        ck.save(&opts.out.join("policy.safetensors"))?;
        writeln!(
            progress,
            "{},{},{},{:.4},{:.4},{:.4},{},{:.6},{:.1},{:.1}",
            stats.round, stats.driver, stats.pairs, stats.coverage_60, stats.coverage_120, stats.coverage_150, stats.ended_early, stats.mse, stats.rollout_s, stats.fit_s
        )
        .and_then(|_| progress.flush())
        .map_err(|e| Error::file("cannot write", &progress_path, e))?;
        eprintln!(
            "round {round} ({driver} drove): coverage {:.2} / {:.2} / {:.2} %, {} ended early; {} pairs, mse {:.4}; {:.0} s + fit {:.0} s",
            stats.coverage_60, stats.coverage_120, stats.coverage_150, ended_early, stats.pairs, mse, rollout_s, fit_s
        );
        rounds.push(stats);
    }
    Ok(rounds)
}

/// The policy file [`imitate`] writes in `out`.
pub fn policy_path(out: &Path) -> PathBuf {
    out.join("policy.safetensors")
}
