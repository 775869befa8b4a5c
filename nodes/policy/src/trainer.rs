//! The training loop, generic over any [`Environment`]: batched stepping through [`VecEnv`], a
//! progress bar, a CSV row every `summary_freq` steps, periodic and final checkpoints, resume, and
//! Ctrl-C that saves a checkpoint before leaving.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use crate::error::{Context, Error};
use indicatif::{ProgressBar, ProgressStyle};
use sim_core::env::{Environment, VecEnv};
use sim_core::episode::ReportCoverage;

use crate::checkpoint::{Checkpoint, CheckpointMeta};
use crate::config::{Behavior, Trainer};
use crate::ppo::Ppo;
use crate::sac::Sac;
use crate::resume;
use crate::{on_compute_thread, Algorithm, UpdateStats};
use serde::{Deserialize, Serialize};

/// CSV columns, in order (fixed names; other tools read them).
pub const CSV_COLUMNS: [&str; 13] = [
    "step",
    "cumulative_reward",
    "episode_length",
    "policy_loss",
    "value_loss",
    "entropy",
    "learning_rate",
    "coverage_60",
    "coverage_120",
    "coverage_150",
    "value_mean",
    "value_target_mean",
    "entropy_coef",
];

/// Times (s) at which coverage is recorded per episode (the `coverage_T` columns).
pub use sim_core::episode::REPORT_TIMES_S as COVERAGE_TIMES_S;

/// File names inside the output directory.
pub const CSV_FILE: &str = "progress.csv";
/// Latest periodic (or Ctrl-C) checkpoint.
pub const CHECKPOINT_FILE: &str = "checkpoint.safetensors";
/// Final policy.
pub const POLICY_FILE: &str = "policy.safetensors";
/// One line per run segment: steps, wall time, env-steps/s, outcome, and the CPU's float path
/// ([`crate::cpu::describe`]), since training trajectories depend on it.
pub const TRAINING_LOG_FILE: &str = "training.txt";

/// How to run one training.
#[derive(Clone, Debug)]
pub struct TrainOptions {
    /// Output directory (CSV, checkpoints, curves).
    pub out_dir: PathBuf,
    /// Checkpoint to continue from.
    pub resume: Option<PathBuf>,
    /// A policy (or checkpoint) whose networks and observation normalisation a new run starts from:
    /// fine-tuning. Everything else is fresh (step 0, the optimizer, the config's seeds and schedules);
    /// see [`initial_weights`].
    pub init_from: Option<PathBuf>,
    /// Environment kind written into checkpoints ("capsule", "pendulum").
    pub env_kind: String,
    /// Observation set name written into checkpoints.
    pub obs_set: String,
    /// Show the progress bar.
    pub progress: bool,
    /// Record coverage at 60/120/150 s (the capsule task); otherwise those CSV cells stay empty.
    pub track_coverage: bool,
}

/// What a training run did.
#[derive(Clone, Debug)]
pub struct TrainSummary {
    /// Environment steps at the end (including resumed ones).
    pub steps: u64,
    /// Steps taken in this run.
    pub steps_this_run: u64,
    /// Wall time of this run, s.
    pub wall_s: f64,
    /// Environment steps per second in this run.
    pub steps_per_s: f64,
    /// The final policy file.
    pub policy_path: PathBuf,
    /// Stopped by Ctrl-C.
    pub interrupted: bool,
    /// Mean return of the episodes in the last summary window.
    pub last_mean_return: Option<f64>,
}

impl TrainSummary {
    /// The run's one-line summary (printed by `magscan train`, written to `training.txt`).
    pub fn line(&self) -> String {
        let status = if self.interrupted { "interrupted; checkpoint" } else { "done; policy" };
        format!(
            "{} steps ({} this run) in {:.1} s, {:.0} env-steps/s; {status} {}",
            self.steps,
            self.steps_this_run,
            self.wall_s,
            self.steps_per_s,
            self.policy_path.file_name().map(|f| f.to_string_lossy().into_owned()).unwrap_or_default()
        )
    }
}

static INTERRUPTED: AtomicBool = AtomicBool::new(false);

fn install_ctrlc() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        // Another handler may already exist (embedding program); then Ctrl-C keeps its behaviour.
        let _ = ctrlc::set_handler(|| INTERRUPTED.store(true, Ordering::SeqCst));
    });
}

/// Per-window accumulators for the CSV.
#[derive(Default)]
struct Window {
    returns: Vec<f64>,
    lengths: Vec<f64>,
    coverage: [Vec<f64>; 3],
    stats: UpdateStats,
    updates: u64,
}

/// The trainer loop's part of a checkpoint's training state ([`crate::resume`]; f64 as bits). The
/// actions each environment took in its current episode are arrays `state.env{i}.actions`.
#[derive(Serialize, Deserialize)]
struct LoopState {
    base_seed: u64,
    episode_counts: Vec<u64>,
    ep_return: Vec<u64>,
    ep_len: Vec<u64>,
    ep_cov: Vec<[Option<u64>; 3]>,
    window_returns: Vec<u64>,
    window_lengths: Vec<u64>,
    window_coverage: [Vec<u64>; 3],
    window_stats: [u64; 6],
    window_updates: u64,
    recent_cov: Option<u64>,
    last_mean_return: Option<u64>,
    next_summary: u64,
    next_ckpt: u64,
}

fn to_bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

fn from_bits(v: &[u64]) -> Vec<f64> {
    v.iter().map(|&b| f64::from_bits(b)).collect()
}

impl Window {
    fn stats_bits(&self) -> [u64; 6] {
        let s = &self.stats;
        [s.policy_loss, s.value_loss, s.entropy, s.value_mean, s.value_target_mean, s.entropy_coef].map(f64::to_bits)
    }

    fn stats_from_bits(b: &[u64; 6]) -> UpdateStats {
        let f = b.map(f64::from_bits);
        UpdateStats { policy_loss: f[0], value_loss: f[1], entropy: f[2], value_mean: f[3], value_target_mean: f[4], entropy_coef: f[5] }
    }
}

/// Keeps the header and the rows up to `step` of a progress CSV (a resumed run writes the later rows
/// again, identically), rewriting it atomically.
fn truncate_csv_after(path: &Path, step: u64) -> crate::Result<()> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::file("cannot read", &path, e))?;
    let mut kept = String::new();
    for (i, line) in text.lines().enumerate() {
        let row_step = line.split(',').next().and_then(|c| c.trim().parse::<u64>().ok());
        if i == 0 || row_step.is_some_and(|s| s <= step) {
            kept.push_str(line);
            kept.push('\n');
        }
    }
    if kept != text {
        crate::checkpoint::write_atomically(path, kept.as_bytes())?;
    }
    Ok(())
}

fn mean(v: &[f64]) -> Option<f64> {
    (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
}

fn fmt(v: Option<f64>) -> String {
    v.map(|x| format!("{x}")).unwrap_or_default()
}

/// The networks and observation normalisation of `opts.init_from`, without any training state, so that
/// [`build_algorithm`] starts a new run from them with a fresh optimizer (`None` without `init_from`).
/// Refused, with a one-line error naming the file, when the run also resumes, or when the file does not
/// fit the run ([`fits_the_run`]), was trained on another environment or observation set, or with other
/// `network_settings` than the config's (the config must describe the networks it trains).
pub fn initial_weights(behavior: &Behavior, opts: &TrainOptions, obs_dim: usize, act_dim: usize) -> crate::Result<Option<Checkpoint>> {
    let Some(path) = &opts.init_from else { return Ok(None) };
    if opts.resume.is_some() {
        fail!(Config, "--init-from starts a new run from a policy and --resume continues a run: pass one of them");
    }
    let ck = Checkpoint::load(path)?;
    let (m, name) = (&ck.meta, path.display());
    fits_the_run(&ck, behavior, obs_dim, act_dim).with_context(|| name.to_string())?;
    if m.env_kind != opts.env_kind || m.obs_set != opts.obs_set {
        fail!(Checkpoint, "{name}: trained on {} with the `{}` observation set, this run is {} with `{}`", m.env_kind, m.obs_set, opts.env_kind, opts.obs_set);
    }
    let (theirs, ours) = (&m.behavior.network_settings, &behavior.network_settings);
    if theirs != ours {
        fail!(Config, "{name}: its network_settings ({theirs:?}) differ from the config's ({ours:?})");
    }
    Ok(Some(ck.policy_only()))
}

/// Checks, before anything is written, that a run can start from what `opts` names: the `--resume`
/// checkpoint loads and fits the run, and `--init-from` passes [`initial_weights`]'s checks. `magscan
/// train` calls it before it writes the run's provenance, so a refused start leaves `--out` as it was.
pub fn check_start(behavior: &Behavior, opts: &TrainOptions, obs_dim: usize, act_dim: usize) -> crate::Result<()> {
    if let Some(path) = &opts.resume {
        let ck = Checkpoint::load(path)?;
        fits_the_run(&ck, behavior, obs_dim, act_dim).with_context(|| path.display().to_string())?;
    }
    initial_weights(behavior, opts, obs_dim, act_dim).map(|_| ())
}

/// Refuses a checkpoint of another algorithm, or with other observation or action lengths, than the run
/// that would continue it or start from it.
fn fits_the_run(ck: &Checkpoint, behavior: &Behavior, obs_dim: usize, act_dim: usize) -> crate::Result<()> {
    if ck.meta.algo != behavior.trainer.name() {
        fail!(Checkpoint, "checkpoint was trained with {}, the config asks for {}", ck.meta.algo, behavior.trainer.name());
    }
    if ck.meta.obs_dim != obs_dim || ck.meta.action_dim != act_dim {
        fail!(Checkpoint, "checkpoint has {} observations and {} actions, the environment {obs_dim} and {act_dim}", ck.meta.obs_dim, ck.meta.action_dim);
    }
    Ok(())
}

/// Builds the learner for a behaviour, fresh or from a checkpoint.
pub fn build_algorithm(
    behavior: &Behavior,
    obs_dim: usize,
    act_dim: usize,
    n_envs: usize,
    resume: Option<&Checkpoint>,
) -> crate::Result<Box<dyn Algorithm>> {
    let seed = behavior.env_settings.seed;
    if let Some(ck) = resume {
        fits_the_run(ck, behavior, obs_dim, act_dim)?;
    }
    Ok(match (&behavior.trainer, resume) {
        (Trainer::Ppo(h), None) => Box::new(Ppo::new(behavior, h, obs_dim, act_dim, n_envs, seed)),
        (Trainer::Ppo(h), Some(ck)) => Box::new(Ppo::from_checkpoint(ck, behavior, h, n_envs, seed)?),
        (Trainer::Sac(h), None) => Box::new(Sac::new(behavior, h, obs_dim, act_dim, seed)),
        (Trainer::Sac(h), Some(ck)) => Box::new(Sac::from_checkpoint(ck, behavior, h, seed)?),
    })
}

/// Trains `behavior` on `envs` (as many as `env_settings.num_envs`); see the module docs.
pub fn train<E: Environment + 'static>(envs: Vec<E>, behavior: &Behavior, opts: &TrainOptions) -> crate::Result<TrainSummary> {
    on_compute_thread(move || train_on_this_thread(envs, behavior, opts))
}

/// What a run keeps besides the learner: every environment's episode in progress (return, length,
/// coverage at the report times, actions for exact resume), the CSV window, the summary and
/// checkpoint cadence, the CSV file and the progress bar. The in-process loop and the distributed
/// learner ([`crate::distributed`]) both feed it one environment step at a time, so their CSVs agree.
pub struct Progress {
    behavior: Behavior,
    opts: TrainOptions,
    obs_dim: usize,
    act_dim: usize,
    /// The run's first step (0, or the resumed checkpoint's).
    pub start_step: u64,
    ep_return: Vec<f64>,
    ep_len: Vec<u64>,
    ep_cov: Vec<ReportCoverage>,
    ep_actions: Vec<Vec<Vec<f32>>>,
    window: Window,
    recent_cov: Option<f64>,
    last_mean_return: Option<f64>,
    next_summary: u64,
    next_ckpt: u64,
    csv: std::fs::File,
    bar: ProgressBar,
    started: Instant,
}

/// How a run opened: the ledger, the checkpoint it resumed from and that checkpoint's loop state.
pub struct Opened {
    /// The ledger.
    pub progress: Progress,
    /// The checkpoint resumed from.
    pub resumed: Option<Checkpoint>,
    /// The networks a new run starts from (`opts.init_from`, [`initial_weights`]).
    pub initial: Option<Checkpoint>,
    /// Episode seeds' base (restored on exact resume).
    pub base_seed: u64,
    /// Finished episodes per environment at the checkpoint (exact resume).
    pub episode_counts: Option<Vec<u64>>,
}

impl Progress {
    /// Opens (or, with `opts.resume`, continues) the run in `opts.out_dir` for `n_envs` environments;
    /// `extra_columns` follow the fixed CSV columns (the distributed learner's worker counts).
    pub fn open(behavior: &Behavior, opts: &TrainOptions, obs_dim: usize, act_dim: usize, n_envs: usize, extra_columns: &[&str]) -> crate::Result<Opened> {
        let out = &opts.out_dir;
        let csv_path = out.join(CSV_FILE);
        if opts.resume.is_none() && csv_path.exists() {
            fail!(Run, "{} already holds a run; choose another --out or pass --resume", out.display());
        }
        std::fs::create_dir_all(out).map_err(|e| Error::file("cannot create", &out, e))?;
        let resumed = match &opts.resume {
            Some(p) => Some(Checkpoint::load(p)?),
            None => None,
        };
        let initial = initial_weights(behavior, opts, obs_dim, act_dim)?;
        let es = &behavior.env_settings;
        let start_step = resumed.as_ref().map(|c| c.meta.step).unwrap_or(0);
        let saved: Option<LoopState> = match &resumed {
            Some(ck) => resume::get_part(ck, false)?,
            None => None,
        };
        // Exact resume restores the episode seeds; a checkpoint from before exact resume continues with
        // fresh ones.
        let base_seed = saved.as_ref().map(|s| s.base_seed).unwrap_or_else(|| es.seed.wrapping_add(start_step.wrapping_mul(7919)));
        let append = csv_path.exists();
        if append && opts.resume.is_some() {
            truncate_csv_after(&csv_path, start_step)?;
        }
        let mut csv = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(&csv_path)
            .map_err(|e| Error::file("cannot write", &csv_path, e))?;
        if !append {
            let header: Vec<&str> = CSV_COLUMNS.iter().copied().chain(extra_columns.iter().copied()).collect();
            writeln!(csv, "{}", header.join(","))?;
        }
        let bar = if opts.progress { ProgressBar::new(behavior.max_steps) } else { ProgressBar::hidden() };
        bar.set_style(
            ProgressStyle::with_template("{prefix} [{elapsed_precise}] {wide_bar} {pos}/{len} {per_sec} {msg}")
                .expect("valid template"),
        );
        bar.set_prefix(format!("{} {}", behavior.trainer.name(), behavior.name));
        bar.set_position(start_step);
        let mut progress = Progress {
            behavior: behavior.clone(),
            opts: opts.clone(),
            obs_dim,
            act_dim,
            start_step,
            ep_return: vec![0.0; n_envs],
            ep_len: vec![0; n_envs],
            ep_cov: vec![ReportCoverage::default(); n_envs],
            ep_actions: vec![Vec::new(); n_envs],
            window: Window::default(),
            recent_cov: None,
            last_mean_return: None,
            next_summary: (start_step / behavior.summary_freq + 1) * behavior.summary_freq,
            next_ckpt: (start_step / behavior.checkpoint_interval + 1) * behavior.checkpoint_interval,
            csv,
            bar,
            started: Instant::now(),
        };
        let mut episode_counts = None;
        if let (Some(st), Some(ck)) = (&saved, &resumed) {
            ensure!(st.ep_len.len() == n_envs && st.ep_return.len() == n_envs && st.ep_cov.len() == n_envs, TrainingState, "training state is for another num_envs");
            for i in 0..n_envs {
                let (rows, flat) = resume::get_array(ck, &format!("env{i}.actions"), act_dim)?;
                progress.ep_actions[i] = flat.chunks(act_dim.max(1)).take(rows).map(<[f32]>::to_vec).collect();
            }
            progress.ep_return = from_bits(&st.ep_return);
            progress.ep_len = st.ep_len.clone();
            progress.ep_cov = st.ep_cov.iter().map(|c| ReportCoverage::from_so_far(c.map(|b| b.map(f64::from_bits)))).collect();
            progress.window = Window {
                returns: from_bits(&st.window_returns),
                lengths: from_bits(&st.window_lengths),
                coverage: [0, 1, 2].map(|k| from_bits(&st.window_coverage[k])),
                stats: Window::stats_from_bits(&st.window_stats),
                updates: st.window_updates,
            };
            progress.recent_cov = st.recent_cov.map(f64::from_bits);
            progress.last_mean_return = st.last_mean_return.map(f64::from_bits);
            progress.next_summary = st.next_summary;
            progress.next_ckpt = st.next_ckpt;
            episode_counts = Some(st.episode_counts.clone());
        }
        Ok(Opened { progress, resumed, initial, base_seed, episode_counts })
    }

    /// The actions environment `i` took in its current episode (exact resume replays them).
    pub fn episode_actions(&self, i: usize) -> &[Vec<f32>] {
        &self.ep_actions[i]
    }

    /// Books one step of environment `i` that took `action` (as the environment got it).
    pub fn record(&mut self, i: usize, s: &sim_core::env::Step, action: &[f32]) {
        if s.terminated || s.truncated {
            self.ep_actions[i].clear();
        } else {
            self.ep_actions[i].push(action.to_vec());
        }
        self.ep_return[i] += f64::from(s.reward);
        self.ep_len[i] += 1;
        self.ep_cov[i].record(s.info.time_s, s.info.coverage_pct);
        if s.terminated || s.truncated {
            self.window.returns.push(self.ep_return[i]);
            self.window.lengths.push(self.ep_len[i] as f64);
            // An episode that ended early keeps its final coverage for the later times.
            for (window, c) in self.window.coverage.iter_mut().zip(self.ep_cov[i].finished(s.info.coverage_pct)) {
                window.push(c);
            }
            self.recent_cov = self.opts.track_coverage.then_some(s.info.coverage_pct);
            self.ep_return[i] = 0.0;
            self.ep_len[i] = 0;
            self.ep_cov[i] = ReportCoverage::default();
        }
    }

    /// Books an update's statistics.
    pub fn add_update(&mut self, u: &UpdateStats) {
        self.window.stats.accumulate(u);
        self.window.updates += 1;
    }

    /// Writes a CSV row when `step` reached the next summary (or the budget), with `learning_rate`
    /// and the values of the extra columns.
    pub fn summarise_if_due(&mut self, step: u64, learning_rate: f64, extra: &[String]) -> crate::Result<()> {
        if step < self.next_summary && step < self.behavior.max_steps {
            return Ok(());
        }
        self.next_summary += self.behavior.summary_freq;
        let w = std::mem::take(&mut self.window);
        let has = w.updates > 0;
        let stats = w.stats.divided(w.updates.max(1) as f64);
        let ret = mean(&w.returns);
        if ret.is_some() {
            self.last_mean_return = ret;
        }
        let cov = |k: usize| fmt(mean(&w.coverage[k]).filter(|_| self.opts.track_coverage));
        let mut row = vec![
            step.to_string(),
            fmt(ret),
            fmt(mean(&w.lengths)),
            fmt(has.then_some(stats.policy_loss)),
            fmt(has.then_some(stats.value_loss)),
            fmt(has.then_some(stats.entropy)),
            format!("{learning_rate}"),
            cov(0),
            cov(1),
            cov(2),
            fmt(has.then_some(stats.value_mean)),
            fmt(has.then_some(stats.value_target_mean)),
            fmt(has.then_some(stats.entropy_coef)),
        ];
        row.extend(extra.iter().cloned());
        writeln!(self.csv, "{}", row.join(","))?;
        self.csv.flush()?;
        Ok(())
    }

    /// True (once) when `step` reached the next periodic checkpoint.
    pub fn checkpoint_due(&mut self, step: u64) -> bool {
        if step < self.next_ckpt {
            return false;
        }
        self.next_ckpt += self.behavior.checkpoint_interval;
        true
    }

    /// Moves the progress bar (every so often: drawing costs).
    pub fn show(&self, step: u64) {
        let max_steps = self.behavior.max_steps;
        self.bar.set_position(step.min(max_steps));
        let el = self.started.elapsed().as_secs_f64().max(1e-9);
        self.bar.set_message(format!(
            "{:.0} steps/s  return {}  coverage {}",
            (step - self.start_step) as f64 / el,
            self.last_mean_return.map(|r| format!("{r:.1}")).unwrap_or_else(|| "-".into()),
            self.recent_cov.map(|c| format!("{c:.1}%")).unwrap_or_else(|| "-".into()),
        ));
    }

    /// A checkpoint with everything needed to continue exactly ([`crate::resume`]): the learner's, the
    /// episodes in progress and this ledger's state.
    pub fn checkpoint(&self, algo: &dyn Algorithm, step: u64, base_seed: u64, episode_counts: &[u64]) -> Checkpoint {
        let b = &self.behavior;
        let mut ck = algo.checkpoint(CheckpointMeta {
            algo: b.trainer.name().into(),
            env_kind: self.opts.env_kind.clone(),
            obs_set: self.opts.obs_set.clone(),
            obs_dim: self.obs_dim,
            action_dim: self.act_dim,
            step,
            behavior: b.clone(),
        });
        for (i, acts) in self.ep_actions.iter().enumerate() {
            resume::put_array(&mut ck, &format!("env{i}.actions"), acts.len(), self.act_dim, acts.concat());
        }
        let w = &self.window;
        let state = LoopState {
            base_seed,
            episode_counts: episode_counts.to_vec(),
            ep_return: to_bits(&self.ep_return),
            ep_len: self.ep_len.clone(),
            ep_cov: self.ep_cov.iter().map(|c| c.so_far().map(|v| v.map(f64::to_bits))).collect(),
            window_returns: to_bits(&w.returns),
            window_lengths: to_bits(&w.lengths),
            window_coverage: [0, 1, 2].map(|k| to_bits(&w.coverage[k])),
            window_stats: w.stats_bits(),
            window_updates: w.updates,
            recent_cov: self.recent_cov.map(f64::to_bits),
            last_mean_return: self.last_mean_return.map(f64::to_bits),
            next_summary: self.next_summary,
            next_ckpt: self.next_ckpt,
        };
        resume::set_part(&mut ck, false, serde_json::to_value(state).expect("plain data serialises"));
        ck
    }

    /// Ends the run: the final checkpoint, the policy (unless interrupted), the curves and a line in
    /// `training.txt`.
    pub fn finish(self, ck: Checkpoint, step: u64, interrupted: bool) -> crate::Result<TrainSummary> {
        self.bar.finish_and_clear();
        let out = &self.opts.out_dir;
        let wall_s = self.started.elapsed().as_secs_f64();
        ck.save(&out.join(CHECKPOINT_FILE))?;
        let policy_path = out.join(POLICY_FILE);
        if !interrupted {
            ck.policy_only().save(&policy_path)?;
        }
        if let Err(e) = crate::plots::plot_run(&out.join(CSV_FILE), &out.join("curves")) {
            eprintln!("warning: could not draw curves: {e:#}");
        }
        let steps_this_run = step - self.start_step;
        let summary = TrainSummary {
            steps: step,
            steps_this_run,
            wall_s,
            steps_per_s: steps_this_run as f64 / wall_s.max(1e-9),
            policy_path: if interrupted { out.join(CHECKPOINT_FILE) } else { policy_path },
            interrupted,
            last_mean_return: self.last_mean_return,
        };
        let log_path = out.join(TRAINING_LOG_FILE);
        let mut log = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(&log_path)
            .map_err(|e| Error::file("cannot write", &log_path, e))?;
        writeln!(log, "{}\n{}; compute threads: {}", summary.line(), crate::cpu::describe(), crate::compute_threads())?;
        Ok(summary)
    }
}

/// True once Ctrl-C (or SIGTERM through the same handler) asked the run to stop; installs the handler.
pub fn interrupted() -> bool {
    install_ctrlc();
    INTERRUPTED.load(Ordering::SeqCst)
}

fn train_on_this_thread<E: Environment + 'static>(envs: Vec<E>, behavior: &Behavior, opts: &TrainOptions) -> crate::Result<TrainSummary> {
    if envs.len() != behavior.env_settings.num_envs || envs.is_empty() {
        fail!(Config, "{} environments given, the config asks for env_settings.num_envs = {}", envs.len(), behavior.env_settings.num_envs);
    }
    let n_envs = behavior.env_settings.num_envs;
    let (obs_dim, act_dim) = (envs[0].obs_dim(), envs[0].action_dim());
    let Opened { mut progress, resumed, initial, base_seed, episode_counts } = Progress::open(behavior, opts, obs_dim, act_dim, n_envs, &[])?;
    let mut venv = VecEnv::new(envs, base_seed, behavior.env_settings.num_threads);
    let mut algo = build_algorithm(behavior, obs_dim, act_dim, n_envs, resumed.as_ref().or(initial.as_ref()))?;
    let mut obs = match episode_counts {
        Some(counts) => {
            venv.set_episode_counts(counts).map_err(|e| Error::TrainingState(format!("training state: {e}")))?;
            let mut obs = venv.reset_all();
            for (i, o) in obs.iter_mut().enumerate() {
                if let Some(last) = venv.replay(i, progress.episode_actions(i)).map_err(|e| Error::TrainingState(format!("training state: {e}")))? {
                    *o = last;
                }
            }
            obs
        }
        None => venv.reset_all(),
    };

    install_ctrlc();
    INTERRUPTED.store(false, Ordering::SeqCst);
    let max_steps = behavior.max_steps;
    let mut step = progress.start_step;
    let mut interrupted = false;
    while step < max_steps {
        if INTERRUPTED.load(Ordering::SeqCst) {
            interrupted = true;
            break;
        }
        let actions = algo.act(&obs, step);
        let results = if algo.overlaps_env_steps() {
            // The environments step on a thread of their own while this one (the compute pool's) makes the
            // updates that fell due after the last batch.
            let (results, update) = std::thread::scope(|scope| {
                let stepping = scope.spawn(|| venv.step(&actions));
                let update = algo.run_pending_updates();
                (stepping.join().unwrap_or_else(|panic| std::panic::resume_unwind(panic)), update)
            });
            if let Some(u) = update {
                progress.add_update(&u);
            }
            results
        } else {
            venv.step(&actions)
        };
        step += n_envs as u64;
        for (i, r) in results.iter().enumerate() {
            progress.record(i, &r.step, &actions[i]);
        }
        if let Some(u) = algo.observe(&results, step) {
            progress.add_update(&u);
        }
        obs = results.into_iter().map(|r| r.step.obs).collect();
        progress.summarise_if_due(step, algo.learning_rate(step), &[])?;
        if progress.checkpoint_due(step) {
            progress.checkpoint(algo.as_ref(), step, base_seed, venv.episode_counts()).save(&opts.out_dir.join(CHECKPOINT_FILE))?;
        }
        if step % (n_envs as u64 * 16) == 0 || step >= max_steps {
            progress.show(step);
        }
    }
    let ck = progress.checkpoint(algo.as_ref(), step, base_seed, venv.episode_counts());
    progress.finish(ck, step, interrupted)
}

/// Mean return of `policy` over `episodes` deterministic episodes (seeds `seed`, `seed + 1`, ...).
pub fn evaluate<E: Environment>(env: &mut E, policy: &mut dyn sim_core::baselines::Policy, episodes: usize, seed: u64) -> Vec<f64> {
    (0..episodes)
        .map(|k| {
            let s = seed + k as u64;
            policy.reset(s);
            let mut obs = env.reset(s);
            let mut total = 0.0;
            loop {
                let a = policy.act(&obs);
                let st = env.step(&a);
                total += f64::from(st.reward);
                obs = st.obs;
                if st.terminated || st.truncated {
                    break total;
                }
            }
        })
        .collect()
}

/// Reads a progress CSV into (header, rows of optional values).
pub fn read_csv(path: &Path) -> crate::Result<(Vec<String>, Vec<Vec<Option<f64>>>)> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::file("cannot read", &path, e))?;
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap_or_default().split(',').map(str::to_string).collect();
    let rows = lines
        .filter(|l| !l.trim().is_empty())
        .map(|l| l.split(',').map(|c| c.trim().parse::<f64>().ok().filter(|v| v.is_finite())).collect())
        .collect();
    Ok((header, rows))
}
