//! Training across machines: rollout workers step their share of the environments with the newest
//! policy they received and send their experience to one learner, which updates and sends the policy
//! back. The loops here know nothing of DDS: they talk through [`WorkerIo`] and [`LearnerIo`], which
//! the `train_nodes` crate implements over ROS 2 topics (`PolicyWeights` and `RolloutBatch`) and the
//! tests implement over channels.
//!
//! * **PPO is synchronous.** The learner publishes version `v` (the number of updates made). A worker
//!   that receives a version it has not served runs one rollout (`steps_per_env` steps of each of its
//!   environments) and publishes it as one batch; receiving the same version again (a restarted
//!   learner) it publishes the same batch again. The learner waits for a batch of version `v` from
//!   every worker it knows (at most `worker_timeout`), books the steps in environment order, replays
//!   what acting did to its own state (normaliser statistics, the exploration noise of every
//!   environment, see [`Ppo::act_rows`]), updates, saves a checkpoint and publishes `v + 1`. With the
//!   same config and seeds this is in-process training exactly, whatever the number of workers, as
//!   long as observation normalisation is off: with it on, workers normalise with the statistics of
//!   the version they act with while in-process training updates them every step.
//! * **SAC is asynchronous.** Workers stream batches of `steps_per_batch` steps made with the newest
//!   weights they have, each at most `max_batches_ahead` batches ahead of its share of the steps the
//!   learner has consumed (the weights carry that count), so together they produce what the learner
//!   takes at its update-to-data ratio. The learner ingests every time step of every batch as
//!   in-process SAC would (replay buffer, updates due by `steps_per_update`) and publishes new weights
//!   every `publish_every` updates (K), when it is idle, and at least once a second. K trades how far
//!   the workers' policy lags the learner's (up to K updates) against bytes and serialisation: K = 1
//!   is closest to in-process SAC.
//! * **Faults.** A worker silent for `worker_timeout` is dropped (logged, counted in the CSV column
//!   `workers_dropped`); its environments leave the rollout. A worker that appears late gets the
//!   current weights (the topic is transient local) and is counted from its first batch. A learner
//!   restarted with `--resume` republishes the weights of its checkpoint; the workers, still running,
//!   answer it, so with PPO the resumed run ends with the same policy as the uninterrupted one.

use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::time::{Duration, Instant};

use crate::error::Context;
use magscan_msgs::{PolicyWeights, RolloutBatch};
use sim_core::env::{BatchedStep, Environment, Step, StepInfo, VecEnv};

use crate::checkpoint::{Checkpoint, CheckpointMeta};
use crate::config::{Behavior, Trainer};
use crate::ppo::{EnvRollout, Ppo, WorkerStep};
use crate::resume;
use crate::sac::{Sac, SacExplorer};
use crate::trainer::{interrupted, Opened, Progress, TrainOptions, TrainSummary, CHECKPOINT_FILE};
use crate::Algorithm;

/// Extra CSV columns of a distributed run: workers that delivered in the row's last round (PPO) or
/// are alive (SAC), and workers dropped so far.
pub const EXTRA_COLUMNS: [&str; 2] = ["workers", "workers_dropped"];

/// What a receive gave.
#[derive(Debug)]
pub enum Recv<T> {
    /// A message.
    Got(T),
    /// Nothing within the timeout.
    Timeout,
    /// The process was asked to stop.
    Stopped,
}

/// A rollout worker's side of the graph.
pub trait WorkerIo {
    /// The newest policy received since the last call, waiting up to `timeout` for one.
    fn weights(&mut self, timeout: Duration) -> Recv<PolicyWeights>;
    /// Sends a batch to the learner.
    fn publish(&mut self, batch: &RolloutBatch) -> crate::Result<()>;
}

/// The learner's side of the graph.
pub trait LearnerIo {
    /// The next batch from any worker, waiting up to `timeout`.
    fn batch(&mut self, timeout: Duration) -> Recv<RolloutBatch>;
    /// Sends a policy to every worker (late ones included).
    fn publish(&mut self, weights: &PolicyWeights) -> crate::Result<()>;
    /// Logs one line (stderr, and /rosout on the graph).
    fn log(&mut self, line: &str);
}

/// Which environments a worker steps: `first..first + count` of `total`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Share {
    /// Global index of the first.
    pub first: usize,
    /// How many.
    pub count: usize,
    /// Environments in the whole run (`env_settings.num_envs`).
    pub total: usize,
}

impl Share {
    /// Worker `index`'s share when `workers` workers split `total` environments in contiguous runs
    /// (the first `total % workers` get one more). Errors name the problem.
    pub fn of(index: usize, workers: usize, total: usize) -> crate::Result<Share> {
        if workers == 0 || index >= workers {
            fail!(Distributed, "worker_index {index} is not below workers {workers}");
        }
        if workers > total {
            fail!(Distributed, "{workers} workers cannot split env_settings.num_envs = {total} environments");
        }
        let (base, extra) = (total / workers, total % workers);
        let first = index * base + index.min(extra);
        Ok(Share { first, count: base + usize::from(index < extra), total })
    }
}

/// A rollout worker's settings.
#[derive(Clone, Debug)]
pub struct WorkerOptions {
    /// Its name (the node name), sent in every batch.
    pub name: String,
    /// Its environments.
    pub share: Share,
    /// SAC: time steps per batch.
    pub steps_per_batch: usize,
    /// SAC: batches published per weights version before waiting for a newer one.
    pub max_batches_ahead: usize,
    /// SAC: seed of the worker's exploration noise.
    pub noise_seed: u64,
}

/// What a worker did.
#[derive(Clone, Debug, Default)]
pub struct WorkerSummary {
    /// Batches published (republished ones included).
    pub batches: u64,
    /// Environment steps made.
    pub env_steps: u64,
    /// The version of the first weights it acted with.
    pub first_version: Option<u64>,
    /// Wall time, s.
    pub wall_s: f64,
    /// Of it, waiting for weights, s.
    pub waiting_s: f64,
}

/// Runs `f` on a one-thread rayon pool of its own: network arithmetic gets the single compute
/// thread it gets in process ([`crate::on_compute_thread`]; the same bits), and a worker and a
/// learner in one process (tests) do not queue behind each other.
fn on_own_compute_thread<R: Send>(f: impl FnOnce() -> R + Send) -> R {
    crate::compute_pool(1).install(f)
}

/// Runs a rollout worker on `envs` (its share, in order) until the learner says training is over
/// or the process is asked to stop.
pub fn run_worker<E: Environment, Io: WorkerIo + Send>(envs: Vec<E>, behavior: &Behavior, o: &WorkerOptions, io: &mut Io) -> crate::Result<WorkerSummary> {
    if envs.len() != o.share.count {
        fail!(Config, "{} environments given for a share of {}", envs.len(), o.share.count);
    }
    if o.share.total != behavior.env_settings.num_envs {
        fail!(Distributed, "the share is of {} environments, the config has env_settings.num_envs = {}", o.share.total, behavior.env_settings.num_envs);
    }
    on_own_compute_thread(move || {
        let es = &behavior.env_settings;
        let venv = VecEnv::share(envs, es.seed, es.num_threads, o.share.first, o.share.total)?;
        match &behavior.trainer {
            Trainer::Ppo(_) => ppo_worker(venv, behavior, o, io),
            Trainer::Sac(_) => sac_worker(venv, o, io),
        }
    })
}

fn ppo_worker<E: Environment>(mut venv: VecEnv<E>, behavior: &Behavior, o: &WorkerOptions, io: &mut impl WorkerIo) -> crate::Result<WorkerSummary> {
    let Trainer::Ppo(h) = &behavior.trainer else { unreachable!("called for PPO") };
    let started = Instant::now();
    let mut summary = WorkerSummary::default();
    let mut obs = venv.reset_all();
    let mut served: Option<RolloutBatch> = None;
    loop {
        let t_wait = Instant::now();
        let received = io.weights(Duration::from_millis(200));
        summary.waiting_s += t_wait.elapsed().as_secs_f64();
        let w = match received {
            Recv::Got(w) => w,
            Recv::Timeout => continue,
            Recv::Stopped => break,
        };
        if w.checkpoint.is_empty() {
            break; // training is over
        }
        if let Some(b) = served.as_ref().filter(|b| b.policy_version == w.version) {
            io.publish(b)?;
            summary.batches += 1;
            continue;
        }
        let ck = Checkpoint::from_bytes(&w.checkpoint).context("policy weights")?;
        let mut ppo = Ppo::for_worker(&ck, behavior, h, o.share.total)?;
        summary.first_version.get_or_insert(w.version);
        let batch = ppo_rollout(&mut venv, &mut obs, &mut ppo, o, w.version);
        summary.env_steps += u64::from(batch.steps) * u64::from(batch.num_envs);
        io.publish(&batch)?;
        summary.batches += 1;
        served = Some(batch);
    }
    summary.wall_s = started.elapsed().as_secs_f64();
    Ok(summary)
}

/// An empty batch of worker `o` for version `version`.
fn new_batch(o: &WorkerOptions, version: u64, steps: usize, obs_dim: usize, act_dim: usize) -> RolloutBatch {
    RolloutBatch {
        worker: o.name.clone(),
        policy_version: version,
        first_env: o.share.first as u32,
        num_envs: o.share.count as u32,
        steps: steps as u32,
        obs_dim: obs_dim as u32,
        action_dim: act_dim as u32,
        ..RolloutBatch::default()
    }
}

/// Books one environment's step into `b` (`row` = t · num_envs + j).
fn push_step(b: &mut RolloutBatch, row: usize, obs: &[f32], action: &[f32], r: &BatchedStep) {
    b.observations.extend_from_slice(obs);
    b.actions.extend_from_slice(action);
    b.rewards.push(r.step.reward);
    b.terminated.push(r.step.terminated);
    b.truncated.push(r.step.truncated);
    b.time_s.push(r.step.info.time_s);
    b.coverage_pct.push(r.step.info.coverage_pct);
    if let Some(f) = &r.final_obs {
        b.final_index.push(row as u32);
        b.final_observations.extend_from_slice(f);
    }
}

fn ppo_rollout<E: Environment>(venv: &mut VecEnv<E>, obs: &mut Vec<Vec<f32>>, ppo: &mut Ppo, o: &WorkerOptions, version: u64) -> RolloutBatch {
    let (m, steps) = (venv.len(), ppo.steps_per_env());
    let mut b = new_batch(o, version, steps, venv.obs_dim(), venv.action_dim());
    for t in 0..steps {
        let actions = ppo.act_rows(obs, o.share.first, o.share.total);
        let results = venv.step(&actions);
        let (acted, final_values) = ppo.finish_step(&results);
        for (j, r) in results.iter().enumerate() {
            push_step(&mut b, t * m + j, &obs[j], &acted.actions[j], r);
            b.log_probs.push(acted.log_probs[j]);
            b.values.push(acted.values[j]);
            if r.final_obs.is_some() {
                b.final_values.push(final_values[j].unwrap_or(0.0));
            }
        }
        *obs = results.into_iter().map(|r| r.step.obs).collect();
    }
    b.next_observations = obs.concat();
    b.episode_counts = venv.episode_counts().to_vec();
    b
}

fn sac_worker<E: Environment>(mut venv: VecEnv<E>, o: &WorkerOptions, io: &mut impl WorkerIo) -> crate::Result<WorkerSummary> {
    let started = Instant::now();
    let mut summary = WorkerSummary::default();
    let mut obs = venv.reset_all();
    let m = venv.len() as u64;
    let batch_steps = o.steps_per_batch as u64 * m;
    let mut explorer: Option<SacExplorer> = None;
    // Pacing: this worker's steps may run ahead of its share of what the learner has consumed by at
    // most `max_batches_ahead` batches, so the workers together produce what the learner takes (the
    // learner's reader also holds only so many samples; RustDDS keeps 64 per topic by default).
    let (mut version, mut learner_step, mut produced) = (0u64, 0u64, 0u64);
    let share_of = |step: u64| step * m / o.share.total as u64;
    loop {
        let budget = share_of(learner_step) + o.max_batches_ahead as u64 * batch_steps;
        let may_produce = explorer.is_some() && produced + batch_steps <= budget;
        let wait = if may_produce { Duration::ZERO } else { Duration::from_millis(200) };
        let t_wait = Instant::now();
        let received = io.weights(wait);
        summary.waiting_s += t_wait.elapsed().as_secs_f64();
        match received {
            Recv::Got(w) => {
                if w.checkpoint.is_empty() {
                    break;
                }
                let ck = Checkpoint::from_bytes(&w.checkpoint).context("policy weights")?;
                match &mut explorer {
                    Some(e) => e.set_weights(&ck)?,
                    None => explorer = Some(SacExplorer::new(&ck, o.noise_seed)?),
                }
                if summary.first_version.is_none() || w.step < learner_step {
                    // First weights, or a learner resumed from an earlier step: count from its step.
                    produced = share_of(w.step);
                }
                summary.first_version.get_or_insert(w.version);
                (version, learner_step) = (w.version, w.step);
                continue;
            }
            Recv::Timeout => {}
            Recv::Stopped => break,
        }
        let Some(e) = explorer.as_mut().filter(|_| may_produce) else { continue };
        let mut b = new_batch(o, version, o.steps_per_batch, venv.obs_dim(), venv.action_dim());
        for t in 0..o.steps_per_batch {
            // The run's step as this worker sees it (its production scaled up to all environments).
            let actions = e.act(&obs, produced * o.share.total as u64 / m);
            let results = venv.step(&actions);
            for (j, r) in results.iter().enumerate() {
                push_step(&mut b, t * m as usize + j, &obs[j], &actions[j], r);
            }
            produced += m;
            obs = results.into_iter().map(|r| r.step.obs).collect();
        }
        b.next_observations = obs.concat();
        b.episode_counts = venv.episode_counts().to_vec();
        summary.env_steps += batch_steps;
        io.publish(&b)?;
        summary.batches += 1;
    }
    summary.wall_s = started.elapsed().as_secs_f64();
    Ok(summary)
}

/// A learner's settings.
#[derive(Clone, Debug)]
pub struct LearnerOptions {
    /// Workers expected at the start.
    pub workers: usize,
    /// How long the first round waits for all of them before going on with those present.
    pub start_timeout: Duration,
    /// A worker silent this long is dropped.
    pub worker_timeout: Duration,
    /// SAC: publish new weights every this many updates (K).
    pub publish_every: u64,
}

/// Where the learner's wall time went, and what it received (logged at the end of a run; the
/// README's scaling figures come from it).
#[derive(Clone, Debug, Default)]
pub struct LearnerTimes {
    /// Waiting for batches, s.
    pub waiting_s: f64,
    /// Gradient updates (PPO: the whole update; SAC: ingest with the updates due), s.
    pub updating_s: f64,
    /// Batches taken.
    pub batches: u64,
    /// Environment steps in them.
    pub env_steps: u64,
    /// Updates made (PPO: rounds; SAC: gradient steps).
    pub updates: u64,
}

impl LearnerTimes {
    /// The next batch from `io` (up to 50 ms), the wait booked.
    fn receive(&mut self, io: &mut impl LearnerIo) -> Recv<RolloutBatch> {
        let t_wait = Instant::now();
        let received = io.batch(Duration::from_millis(50));
        self.waiting_s += t_wait.elapsed().as_secs_f64();
        received
    }

    /// One line for the log.
    pub fn line(&self, wall_s: f64) -> String {
        format!(
            "learner time: {:.1} s waiting for batches, {:.1} s in {} updates ({:.2} ms each), {:.1} s booking; {} batches, {} env-steps ({:.0} env-steps/s of learner time besides waiting)",
            self.waiting_s,
            self.updating_s,
            self.updates,
            1e3 * self.updating_s / self.updates.max(1) as f64,
            (wall_s - self.waiting_s - self.updating_s).max(0.0),
            self.batches,
            self.env_steps,
            self.env_steps as f64 / (wall_s - self.waiting_s).max(1e-9),
        )
    }
}

/// The distributed learner's part of a checkpoint's training state.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
struct LearnerState {
    /// Policy version (PPO: updates made; SAC: the last published).
    version: u64,
    /// Workers dropped so far.
    workers_dropped: u64,
}

impl LearnerState {
    /// The state a resumed checkpoint carries (a fresh one for a new run or an in-process checkpoint).
    fn of(resumed: Option<&Checkpoint>) -> crate::Result<LearnerState> {
        Ok(match resumed {
            Some(ck) => resume::get_distributed(ck)?.unwrap_or_default(),
            None => LearnerState::default(),
        })
    }
}

/// Checks that a batch is well formed for this run; the error is one line naming the problem.
pub fn validate(b: &RolloutBatch, obs_dim: usize, act_dim: usize, n_total: usize) -> crate::Result<()> {
    let (m, t) = (b.num_envs as usize, b.steps as usize);
    let rows = m * t;
    let who = &b.worker;
    if b.obs_dim as usize != obs_dim || b.action_dim as usize != act_dim {
        fail!(Distributed, "batch from {who}: {} observations and {} actions, the run has {obs_dim} and {act_dim}", b.obs_dim, b.action_dim);
    }
    if m == 0 || t == 0 || b.first_env as usize + m > n_total {
        fail!(Distributed, "batch from {who}: environments {}..{} of {n_total}", b.first_env, b.first_env as usize + m);
    }
    let lens = [
        ("observations", b.observations.len(), rows * obs_dim),
        ("actions", b.actions.len(), rows * act_dim),
        ("rewards", b.rewards.len(), rows),
        ("terminated", b.terminated.len(), rows),
        ("truncated", b.truncated.len(), rows),
        ("time_s", b.time_s.len(), rows),
        ("coverage_pct", b.coverage_pct.len(), rows),
        ("final_observations", b.final_observations.len(), b.final_index.len() * obs_dim),
        ("next_observations", b.next_observations.len(), m * obs_dim),
        ("episode_counts", b.episode_counts.len(), m),
    ];
    for (name, got, want) in lens {
        if got != want {
            fail!(Distributed, "batch from {who}: {name} has {got} values, expected {want}");
        }
    }
    if b.final_index.iter().any(|&r| r as usize >= rows) || b.final_index.windows(2).any(|w| w[0] >= w[1]) {
        fail!(Distributed, "batch from {who}: final_index is not increasing within the batch");
    }
    Ok(())
}

/// The batch's step `t` as the environments gave it: per environment its [`BatchedStep`] (the
/// observation after the step, the final one when the episode ended), the observation before and
/// the action.
fn batch_steps(b: &RolloutBatch, t: usize, finals: &HashMap<usize, usize>) -> Vec<(BatchedStep, Vec<f32>, Vec<f32>)> {
    let (m, od, ad) = (b.num_envs as usize, b.obs_dim as usize, b.action_dim as usize);
    let last = t + 1 == b.steps as usize;
    (0..m)
        .map(|j| {
            let r = t * m + j;
            let final_obs = finals.get(&r).map(|&k| b.final_observations[k * od..(k + 1) * od].to_vec());
            let next = if last { &b.next_observations[j * od..(j + 1) * od] } else { &b.observations[(r + m) * od..(r + m + 1) * od] };
            let step = Step {
                obs: next.to_vec(),
                reward: b.rewards[r],
                terminated: b.terminated[r],
                truncated: b.truncated[r],
                info: StepInfo { time_s: b.time_s[r], coverage_pct: b.coverage_pct[r], reason: None },
            };
            (BatchedStep { step, final_obs }, b.observations[r * od..(r + 1) * od].to_vec(), b.actions[r * ad..(r + 1) * ad].to_vec())
        })
        .collect()
}

/// Row → index into `final_*` of a batch.
fn final_rows(b: &RolloutBatch) -> HashMap<usize, usize> {
    b.final_index.iter().enumerate().map(|(k, &r)| (r as usize, k)).collect()
}

/// Runs the learner of `behavior` for environments with `obs_dim` observations and `act_dim`
/// actions, writing the run into `opts.out_dir` exactly as `magscan train` does (CSV with
/// [`EXTRA_COLUMNS`], curves, checkpoints, policy, training.txt); resumes from `opts.resume`.
pub fn run_learner<Io: LearnerIo + Send>(behavior: &Behavior, opts: &TrainOptions, lo: &LearnerOptions, obs_dim: usize, act_dim: usize, io: &mut Io) -> crate::Result<TrainSummary> {
    on_own_compute_thread(move || match &behavior.trainer {
        Trainer::Ppo(_) => ppo_learner(behavior, opts, lo, obs_dim, act_dim, io),
        Trainer::Sac(_) => sac_learner(behavior, opts, lo, obs_dim, act_dim, io),
    })
}

/// Weights message for version `version` at `step`.
fn weights_msg(ck: &Checkpoint, version: u64, step: u64) -> crate::Result<PolicyWeights> {
    Ok(PolicyWeights { version, step, checkpoint: ck.to_bytes()? })
}

/// The last message of a run: an empty checkpoint tells the workers to stop.
fn finished_msg(version: u64, step: u64) -> PolicyWeights {
    PolicyWeights { version, step, checkpoint: Vec::new() }
}

fn meta(behavior: &Behavior, opts: &TrainOptions, obs_dim: usize, act_dim: usize, step: u64) -> CheckpointMeta {
    CheckpointMeta {
        algo: behavior.trainer.name().into(),
        env_kind: opts.env_kind.clone(),
        obs_set: opts.obs_set.clone(),
        obs_dim,
        action_dim: act_dim,
        step,
        behavior: behavior.clone(),
    }
}

/// The learner's checkpoint: the run's ([`Progress::checkpoint`]) with the distributed state.
fn learner_checkpoint(progress: &Progress, algo: &dyn Algorithm, step: u64, base_seed: u64, counts: &[u64], state: &LearnerState) -> Checkpoint {
    let mut ck = progress.checkpoint(algo, step, base_seed, counts);
    resume::set_distributed(&mut ck, serde_json::to_value(state).expect("plain data serialises"));
    ck
}

/// Saves the learner's checkpoint.
fn save_checkpoint(progress: &Progress, algo: &dyn Algorithm, step: u64, base_seed: u64, counts: &[u64], state: &LearnerState, opts: &TrainOptions) -> crate::Result<()> {
    learner_checkpoint(progress, algo, step, base_seed, counts, state).save(&opts.out_dir.join(CHECKPOINT_FILE))
}

/// Ends a learner's run: tells the workers, logs where the time went, writes the final files.
#[allow(clippy::too_many_arguments)]
fn end_learner(io: &mut impl LearnerIo, progress: Progress, algo: &dyn Algorithm, step: u64, base_seed: u64, counts: &[u64], state: &LearnerState, times: &LearnerTimes, started: Instant, stopped: bool) -> crate::Result<TrainSummary> {
    if let Err(e) = io.publish(&finished_msg(state.version, step)) {
        io.log(&format!("cannot tell the workers that training is over: {e:#}"));
    }
    io.log(&times.line(started.elapsed().as_secs_f64()));
    let ck = learner_checkpoint(&progress, algo, step, base_seed, counts, state);
    progress.finish(ck, step, stopped)
}

fn ppo_learner(behavior: &Behavior, opts: &TrainOptions, lo: &LearnerOptions, obs_dim: usize, act_dim: usize, io: &mut impl LearnerIo) -> crate::Result<TrainSummary> {
    let Trainer::Ppo(h) = &behavior.trainer else { unreachable!("called for PPO") };
    let n_total = behavior.env_settings.num_envs;
    let Opened { mut progress, resumed, initial, base_seed, episode_counts } = Progress::open(behavior, opts, obs_dim, act_dim, n_total, &EXTRA_COLUMNS)?;
    let mut ppo = match resumed.as_ref().or(initial.as_ref()) {
        Some(ck) => Ppo::from_checkpoint(ck, behavior, h, n_total, behavior.env_settings.seed)?,
        None => Ppo::new(behavior, h, obs_dim, act_dim, n_total, behavior.env_settings.seed),
    };
    let mut state = LearnerState::of(resumed.as_ref())?;
    let mut counts = episode_counts.unwrap_or_else(|| vec![0; n_total]);
    let max_steps = behavior.max_steps;
    let mut step = progress.start_step;
    let steps_per_env = ppo.steps_per_env();
    let (started, mut times) = (Instant::now(), LearnerTimes::default());
    // Workers known by their first environment; the first round waits for `lo.workers` of them.
    let mut known: BTreeSet<u32> = BTreeSet::new();
    let mut first_round = true;
    let mut stopped = false;
    'rounds: while step < max_steps {
        if interrupted() {
            stopped = true;
            break;
        }
        let acting_norm = ppo.norm().clone();
        let version = state.version;
        let weights = weights_msg(&ppo.worker_checkpoint(meta(behavior, opts, obs_dim, act_dim, step)), version, step)?;
        io.publish(&weights)?;
        let (waited, mut published) = (Instant::now(), Instant::now());
        let timeout = if first_round { lo.start_timeout } else { lo.worker_timeout };
        let mut got: BTreeMap<u32, RolloutBatch> = BTreeMap::new();
        let mut logged_wait = Instant::now();
        loop {
            let complete = if first_round && known.is_empty() { got.len() >= lo.workers } else { !got.is_empty() && known.iter().all(|k| got.contains_key(k)) };
            if complete || (waited.elapsed() >= timeout && !got.is_empty()) {
                break;
            }
            match times.receive(io) {
                Recv::Got(b) => {
                    if let Err(e) = validate(&b, obs_dim, act_dim, n_total).and_then(|_| {
                        ensure!(b.steps as usize == steps_per_env && !b.log_probs.is_empty(), Distributed, "batch from {}: not a PPO rollout of {steps_per_env} steps", b.worker);
                        ensure!(b.log_probs.len() == b.rewards.len() && b.values.len() == b.rewards.len() && b.final_values.len() == b.final_index.len(), Distributed, "batch from {}: PPO arrays of unequal length", b.worker);
                        Ok(())
                    }) {
                        io.log(&format!("dropped a batch: {e:#}"));
                        continue;
                    }
                    if b.policy_version == version {
                        let overlaps = got.values().any(|g| g.first_env != b.first_env && b.first_env < g.first_env + g.num_envs && g.first_env < b.first_env + b.num_envs);
                        if overlaps {
                            io.log(&format!("dropped a batch from {}: its environments overlap another worker's", b.worker));
                        } else {
                            got.insert(b.first_env, b);
                        }
                    } else if !known.contains(&b.first_env) {
                        // A worker that joined after this round's weights: counted from the next one.
                        io.log(&format!("worker {} joined (environments from {})", b.worker, b.first_env));
                        known.insert(b.first_env);
                    }
                }
                Recv::Timeout => {
                    // A batch lost on the way (reliable DDS still loses a burst's sample now and then):
                    // the same version again makes a worker that served it send its batch again.
                    if published.elapsed() >= lo.worker_timeout / 4 {
                        io.publish(&weights)?;
                        published = Instant::now();
                    }
                    if got.is_empty() && logged_wait.elapsed() >= Duration::from_secs(10) {
                        io.log(&format!("waiting for rollouts of version {version}"));
                        logged_wait = Instant::now();
                    }
                }
                Recv::Stopped => {
                    stopped = true;
                    break 'rounds;
                }
            }
        }
        for k in known.iter().filter(|k| !got.contains_key(k)).copied().collect::<Vec<_>>() {
            io.log(&format!("worker with environments from {k} dropped: no rollout of version {version} within {:.1} s", lo.worker_timeout.as_secs_f64()));
            known.remove(&k);
            state.workers_dropped += 1;
        }
        for (k, b) in &got {
            if known.insert(*k) && !first_round {
                io.log(&format!("worker {} joined (environments from {k})", b.worker));
            }
        }
        first_round = false;
        times.batches += got.len() as u64;
        times.env_steps += got.values().map(|b| u64::from(b.steps) * u64::from(b.num_envs)).sum::<u64>();
        // Per environment, the worker's steps; then the steps booked in the in-process order.
        let mut rollout: Vec<Option<EnvRollout>> = vec![None; n_total];
        let mut per_step: Vec<Vec<(usize, BatchedStep, Vec<f32>)>> = vec![Vec::new(); steps_per_env];
        for b in got.values() {
            let (m, od, first) = (b.num_envs as usize, obs_dim, b.first_env as usize);
            let finals = final_rows(b);
            for j in 0..m {
                counts[first + j] = b.episode_counts[j];
                rollout[first + j] = Some(EnvRollout { records: Vec::with_capacity(steps_per_env), next_obs: b.next_observations[j * od..(j + 1) * od].to_vec() });
            }
            for (t, slot) in per_step.iter_mut().enumerate() {
                for (j, (s, raw_obs, action)) in batch_steps(b, t, &finals).into_iter().enumerate() {
                    let r = t * m + j;
                    let final_value = finals.get(&r).filter(|_| s.step.truncated && !s.step.terminated).map(|&k| b.final_values[k]);
                    rollout[first + j].as_mut().expect("set above").records.push(WorkerStep {
                        raw_obs,
                        action: action.clone(),
                        log_prob: b.log_probs[r],
                        value: b.values[r],
                        reward: s.step.reward,
                        terminated: s.step.terminated,
                        truncated: s.step.truncated,
                        final_value,
                    });
                    slot.push((first + j, s, action));
                }
            }
        }
        for slot in &mut per_step {
            slot.sort_by_key(|(i, _, _)| *i);
        }
        let live = known.len().to_string();
        for (t, slot) in per_step.iter().enumerate() {
            for (i, s, action) in slot {
                let clipped: Vec<f32> = action.iter().map(|v| v.clamp(-1.0, 1.0)).collect();
                progress.record(*i, &s.step, &clipped);
            }
            step += slot.len() as u64;
            let last = t + 1 == steps_per_env;
            if step >= max_steps && !last {
                // The budget ends inside this rollout, as in process: no update.
                for r in rollout.iter_mut().flatten() {
                    r.records.truncate(t + 1);
                }
                ppo.ingest_rollout(&rollout, &acting_norm, step);
            } else if last {
                let t_update = Instant::now();
                if let Some(u) = ppo.ingest_rollout(&rollout, &acting_norm, step) {
                    progress.add_update(&u);
                    times.updates += 1;
                }
                times.updating_s += t_update.elapsed().as_secs_f64();
                state.version += 1;
            }
            progress.summarise_if_due(step, ppo.learning_rate(step), &[live.clone(), state.workers_dropped.to_string()])?;
            if t % 16 == 0 || step >= max_steps {
                progress.show(step);
            }
            if step >= max_steps && !last {
                break 'rounds;
            }
        }
        // A checkpoint per update: a restarted learner finds the workers where it left them.
        save_checkpoint(&progress, &ppo, step, base_seed, &counts, &state, opts)?;
    }
    end_learner(io, progress, &ppo, step, base_seed, &counts, &state, &times, started, stopped)
}

fn sac_learner(behavior: &Behavior, opts: &TrainOptions, lo: &LearnerOptions, obs_dim: usize, act_dim: usize, io: &mut impl LearnerIo) -> crate::Result<TrainSummary> {
    let Trainer::Sac(h) = &behavior.trainer else { unreachable!("called for SAC") };
    let n_total = behavior.env_settings.num_envs;
    let Opened { mut progress, resumed, initial, base_seed, episode_counts } = Progress::open(behavior, opts, obs_dim, act_dim, n_total, &EXTRA_COLUMNS)?;
    let mut sac = match resumed.as_ref().or(initial.as_ref()) {
        Some(ck) => Sac::from_checkpoint(ck, behavior, h, behavior.env_settings.seed)?,
        None => Sac::new(behavior, h, obs_dim, act_dim, behavior.env_settings.seed),
    };
    sac.begin_at(progress.start_step);
    let mut state = LearnerState::of(resumed.as_ref())?;
    let mut counts = episode_counts.unwrap_or_else(|| vec![0; n_total]);
    let max_steps = behavior.max_steps;
    let mut step = progress.start_step;
    let publish = |sac: &Sac, step: u64, io: &mut dyn LearnerIo| -> crate::Result<u64> {
        let version = sac.updates_done();
        io.publish(&weights_msg(&sac.worker_checkpoint(meta(behavior, opts, obs_dim, act_dim, step)), version, step)?)?;
        Ok(version)
    };
    state.version = publish(&sac, step, io)?;
    let (mut published_at, mut published_step) = (Instant::now(), step);
    // Worker name → when it last delivered.
    let mut alive: BTreeMap<String, Instant> = BTreeMap::new();
    let mut stopped = false;
    let (started, mut times) = (Instant::now(), LearnerTimes::default());
    while step < max_steps {
        if interrupted() {
            stopped = true;
            break;
        }
        match times.receive(io) {
            Recv::Got(b) => {
                times.batches += 1;
                times.env_steps += u64::from(b.steps) * u64::from(b.num_envs);
                if let Err(e) = validate(&b, obs_dim, act_dim, n_total) {
                    io.log(&format!("dropped a batch: {e:#}"));
                    continue;
                }
                if alive.insert(b.worker.clone(), Instant::now()).is_none() {
                    io.log(&format!("worker {} joined (environments from {})", b.worker, b.first_env));
                }
                let (m, first) = (b.num_envs as usize, b.first_env as usize);
                counts[first..first + m].copy_from_slice(&b.episode_counts);
                let finals = final_rows(&b);
                let extra = |alive: &BTreeMap<String, Instant>, state: &LearnerState| [alive.len().to_string(), state.workers_dropped.to_string()];
                for t in 0..b.steps as usize {
                    let rows = batch_steps(&b, t, &finals);
                    for (j, (s, _, action)) in rows.iter().enumerate() {
                        progress.record(first + j, &s.step, action);
                    }
                    step += m as u64;
                    let obs: Vec<Vec<f32>> = rows.iter().map(|r| r.1.clone()).collect();
                    let actions: Vec<Vec<f32>> = rows.iter().map(|r| r.2.clone()).collect();
                    let steps: Vec<BatchedStep> = rows.into_iter().map(|r| r.0).collect();
                    let (t_update, before) = (Instant::now(), sac.updates_done());
                    if let Some(u) = sac.ingest(&obs, &actions, &steps, step) {
                        progress.add_update(&u);
                    }
                    times.updates += sac.updates_done() - before;
                    times.updating_s += t_update.elapsed().as_secs_f64();
                    progress.summarise_if_due(step, sac.learning_rate(step), &extra(&alive, &state))?;
                    if progress.checkpoint_due(step) {
                        save_checkpoint(&progress, &sac, step, base_seed, &counts, &state, opts)?;
                    }
                    if sac.updates_done() >= state.version + lo.publish_every {
                        state.version = publish(&sac, step, io)?;
                        (published_at, published_step) = (Instant::now(), step);
                    }
                    if step >= max_steps {
                        break;
                    }
                }
                progress.show(step);
            }
            Recv::Timeout => {
                // Idle: the workers wait for a newer step count before producing more.
                if step > published_step && step < max_steps {
                    state.version = publish(&sac, step, io)?;
                    (published_at, published_step) = (Instant::now(), step);
                }
            }
            Recv::Stopped => {
                stopped = true;
                break;
            }
        }
        let silent: Vec<String> = alive.iter().filter(|(_, t)| t.elapsed() >= lo.worker_timeout).map(|(n, _)| n.clone()).collect();
        for name in silent {
            io.log(&format!("worker {name} dropped: no batch within {:.1} s", lo.worker_timeout.as_secs_f64()));
            alive.remove(&name);
            state.workers_dropped += 1;
        }
        if step > published_step && published_at.elapsed() >= Duration::from_secs(1) && step < max_steps {
            state.version = publish(&sac, step, io)?;
            (published_at, published_step) = (Instant::now(), step);
        }
    }
    end_learner(io, progress, &sac, step, base_seed, &counts, &state, &times, started, stopped)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shares_split_the_environments_in_contiguous_runs() {
        let shares: Vec<Share> = (0..3).map(|k| Share::of(k, 3, 8).unwrap()).collect();
        assert_eq!(shares.iter().map(|s| (s.first, s.count)).collect::<Vec<_>>(), [(0, 3), (3, 3), (6, 2)]);
        assert!(Share::of(2, 2, 4).is_err());
        assert!(Share::of(0, 5, 4).is_err());
    }

    /// Synchronous PPO relies on it: a network's output for one observation does not depend on which
    /// other observations share its batch (a worker acts on its share, in process on all).
    #[test]
    fn forward_rows_do_not_depend_on_the_batch_they_are_in() {
        use crate::config::Activation;
        use crate::networks::{plain_device, seeded_init, tensor2, to_vec, Mlp};
        let d = plain_device();
        for (inp, hid, out, act) in [(3usize, 64usize, 1usize, Activation::Tanh), (13, 128, 2, Activation::Relu), (48, 128, 1, Activation::Relu)] {
            let mlp = seeded_init(&d, 7, || Mlp::new(inp, hid, 2, out, act, &d));
            for n in [4usize, 8, 32] {
                let x: Vec<f32> = (0..n * inp).map(|i| ((i * 7919) % 1000) as f32 / 300.0 - 1.6).collect();
                let whole = to_vec(mlp.forward(tensor2(x.clone(), n, inp, &d)));
                for split in [1usize, 2, n / 2] {
                    let parts: Vec<f32> = x.chunks(split * inp).flat_map(|c| to_vec(mlp.forward(tensor2(c.to_vec(), c.len() / inp, inp, &d)))).collect();
                    assert!(whole.iter().zip(&parts).all(|(a, b)| a.to_bits() == b.to_bits()), "{inp}->{hid}->{out}, {n} rows split by {split}");
                }
            }
        }
    }
}
