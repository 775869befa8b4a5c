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
//! The student learns the planner's action in one of two ways ([`StudentHead`]): the action itself by mean
//! squared error (stop 28; it averages the planner's choices between directions to near zero), or which of
//! [`CLASS_DIRECTIONS`] full-speed headings the action is, by cross-entropy (stop 36): it acts on the most
//! likely class, so it commits to one of the planner's choices instead of their mean. Like the planner, it
//! decides only every `replan_steps` control steps and holds its heading in between (deciding every step,
//! it dithered: stop 36's second run, docs/RESULTS.md), stopping at the edge of the planner's workspace
//! ([`within_workspace`]). It is taught the planner's heading at the planner's replannings, not at the
//! steps in between (teaching every moving step, five times the pairs, was worse: stop 36's sixth run) and
//! not the planner's rests ([`STAY_BELOW`]). The
//! classifier is written as a `dagger_classes` policy file, which carries its classes' actions and its hold
//! ([`CLASS_ACTIONS_TENSOR`], [`HOLD_TENSOR`]) and loads wherever a PPO policy does.
//!
//! **Expert iteration** ([`Teacher::Search`]; Anthony, Tian and Barber, NeurIPS 2017; AlphaZero's policy
//! target): the teacher is instead the search on the student's own samples ([`sim_core::planner::PolicySearch`],
//! stop 37: 94.9 % on the held-out set where the learned generalist alone reaches 84.0 %). The student starts
//! as a trained PPO policy (`--from`: its actor, log σ and observation normaliser, the normaliser then kept
//! fixed); every round the search on the current student's samples drives, the action it takes at every
//! control step is recorded, and the student's mean is fitted to all of them by mean squared error (censored
//! at the action bounds: `Student::residual`) at a fine-tuning step size ([`SEARCH_LEARNING_RATE`], [`SEARCH_EPOCHS_PER_ROUND`]). What the search adds is its
//! look-ahead's choice among the student's own samples, so the targets lie within what the student can
//! already do (the planner's did not: stop 36). Written as a PPO policy with the starting policy's log σ.
//!
//! Every hyperparameter is at the top of this file or in [`ImitationOptions`]. The episodes run one after
//! the other; the planner's candidates (the search's samples) run in parallel inside each step.

use std::io::Write;
use std::path::{Path, PathBuf};

use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use sim_core::baselines::SWEEP_MARGIN_M;
use sim_core::env::{layout, EnvConfig, Environment};
use sim_core::episode::ReportCoverage;
use sim_core::planner::{Planner, PlannerConfig, PolicySearch};

use crate::checkpoint::{Checkpoint, CheckpointMeta};
use crate::config::Behavior;
use crate::error::Error;
use crate::fused::{Adam, FusedMlp};
use crate::networks::{self, Mlp, RunningNorm};
use crate::policy::{ActionMode, LoadedPolicy};

/// Passes over the whole recorded data after each round.
pub const EPOCHS_PER_ROUND: usize = 30;
/// Pairs per gradient step.
pub const BATCH_SIZE: usize = 512;
/// Adam's step size (constant).
pub const LEARNING_RATE: f64 = 1.0e-3;
/// Passes over the whole recorded data after each round of expert iteration ([`Teacher::Search`]): few, as
/// its targets are the student's own noisy samples, which many passes would fit noise and all.
pub const SEARCH_EPOCHS_PER_ROUND: usize = 3;
/// Adam's step size in expert iteration: a fine-tuning step, a tenth of [`LEARNING_RATE`], so a trained
/// policy moves towards the search's choices without forgetting what it could do.
pub const SEARCH_LEARNING_RATE: f64 = 1.0e-4;
/// Samples of the student the search rolls forward at each replanning, by default (stop 37's search: 8).
pub const SEARCH_PROPOSALS: usize = 8;
/// Adam's ε (PyTorch's and burn's default).
pub const ADAM_EPSILON: f32 = 1.0e-8;
/// The log σ written beside the mean, so `--action-mode sample` has a distribution to sample: σ = 0.2, a
/// tenth of the action range. Imitation fits only the mean.
pub const LOG_STD: f32 = -1.609_438; // ln 0.2
/// Episode seeds are `SEED_BASE + round · episodes_per_round + episode`: below the evaluation seeds
/// (1,000,000 and up), so no evaluated episode's stomach or start is imitated.
pub const SEED_BASE: u64 = 0;
/// Headings of the classifier student, evenly spaced from +x anticlockwise (16: 22.5° apart, finer than
/// the planner's 8 directions, as its frontier and the footprint clamp give waypoints between them).
pub const CLASS_DIRECTIONS: usize = 16;
/// A planner action shorter than this (in units of the actuator's top speed) is no heading, and the
/// classifier is not taught it: the planner drives to its waypoints at full speed and rests on them until it
/// replans (`sim_core::baselines::action_towards`: slower only within one control step of travel), so its
/// actions are near 1 or near 0. A student taught to rest rests for good, its observation barely changing
/// while it does (stop 36's first run, with a "stay" class: at rest from 85 s on, docs/RESULTS.md).
pub const STAY_BELOW: f32 = 0.5;
/// The algorithm name of a classifier student's policy file.
pub const CLASSES_ALGO: &str = "dagger_classes";
/// The tensor of a classifier's policy file that holds its classes' actions (`[classes, action_dim]`; the
/// actor's outputs are their logits).
pub const CLASS_ACTIONS_TENSOR: &str = "actor.class_actions";
/// The tensor of a classifier's policy file that holds how many control steps it holds each decision
/// (the planner's `replan_steps`).
pub const HOLD_TENSOR: &str = "actor.class_hold_steps";

/// What the student learns from the planner's actions (module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StudentHead {
    /// The action, by mean squared error; written as a PPO policy.
    Regression,
    /// The action's heading ([`class_of`]) by cross-entropy, acting on the most likely; written as a
    /// [`CLASSES_ALGO`] policy.
    Classes,
}

impl std::str::FromStr for StudentHead {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self, Error> {
        match s {
            "mse" => Ok(StudentHead::Regression),
            "classes" => Ok(StudentHead::Classes),
            other => Err(Error::Config(format!("unknown student `{other}` (mse or classes)"))),
        }
    }
}

/// The classifier's classes, as actions ([-1, 1]², x then y): [`CLASS_DIRECTIONS`] unit headings at full
/// speed.
pub fn class_actions() -> Vec<[f32; 2]> {
    (0..CLASS_DIRECTIONS)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / CLASS_DIRECTIONS as f64;
            [a.cos() as f32, a.sin() as f32]
        })
        .collect()
}

/// Whether moving at `v` along axis `axis` (0: x, 1: y) takes the magnet farther out of the planner's
/// workspace ([`heading_allowed`]).
fn outward(obs: &[f32], axis: usize, v: f32) -> bool {
    let edge = f64::from(obs[layout::EXTENT][axis]) + SWEEP_MARGIN_M;
    let m = f64::from(obs[layout::MAGNET_IN_STOMACH][axis]);
    // 1e-3: the headings across an axis have a rounding residue of ~1e-8 along it.
    (m > edge && v > 1.0e-3) || (m < -edge && v < -1.0e-3)
}

/// Whether a heading (an action) moves the magnet no farther out of the planner's workspace, read from a
/// stomach-frame observation (relative or frontier): false when the magnet is beyond the stomach's footprint
/// grown by [`SWEEP_MARGIN_M`] on an axis and the heading points away from it. The planner's waypoints never
/// leave that box ([`sim_core::planner`]), so the classifier is taught no motion out of it; left free, it
/// drove the magnet on past its bound (stop 36's third run: most of its episodes that ended early ended on
/// `magnet_bounds`). A real system knows the box from the scan, and the observation carries it.
pub fn heading_allowed(obs: &[f32], heading: &[f32]) -> bool {
    (0..2).all(|i| !outward(obs, i, heading[i]))
}

/// `action` with its components that take the magnet farther out of the planner's workspace set to 0
/// ([`heading_allowed`]): a classifier holds its heading for several steps and stops at the box's edge, as the
/// planner stops at its waypoints.
pub fn within_workspace(obs: &[f32], action: &[f32]) -> Vec<f32> {
    action.iter().enumerate().map(|(i, &v)| if i < 2 && outward(obs, i, v) { 0.0 } else { v }).collect()
}

/// The heading a classifier takes: the most likely of `class_actions` (`action_dim` values each) by
/// `scores` (its logits or probabilities) among those [`heading_allowed`] for `obs` (all, if none is).
pub fn best_allowed(scores: &[f32], class_actions: &[f32], obs: &[f32]) -> usize {
    let n = class_actions.len() / scores.len();
    let allowed: Vec<bool> = (0..scores.len()).map(|k| heading_allowed(obs, &class_actions[k * n..(k + 1) * n])).collect();
    if !allowed.contains(&true) {
        return argmax(scores);
    }
    let masked: Vec<f32> = scores.iter().zip(&allowed).map(|(&s, &a)| if a { s } else { f32::NEG_INFINITY }).collect();
    argmax(&masked)
}

/// The class of a planner action: the nearest heading, or `None` when it is shorter than [`STAY_BELOW`].
pub fn class_of(action: &[f32]) -> Option<usize> {
    let (x, y) = (action[0], action[1]);
    if x.hypot(y) < STAY_BELOW {
        return None;
    }
    let turns = f64::from(y).atan2(f64::from(x)) / std::f64::consts::TAU;
    Some(((turns * CLASS_DIRECTIONS as f64).round() as i64).rem_euclid(CLASS_DIRECTIONS as i64) as usize)
}

/// Who teaches the student (module docs).
#[derive(Clone, Debug, PartialEq)]
pub enum Teacher {
    /// The privileged planner, DAgger: it drives round 0 and labels the student's states after.
    Planner,
    /// Expert iteration: the search on `proposals` samples of the current student drives every round, and
    /// its actions are the labels; the student starts as the PPO policy file `from`.
    Search {
        /// The trained PPO policy the student starts from.
        from: PathBuf,
        /// Samples of the student rolled forward at each replanning.
        proposals: usize,
    },
}

/// What one imitation run does.
#[derive(Clone, Debug)]
pub struct ImitationOptions {
    /// Rounds (round 0: the planner drives; later: the student drives, the planner labels).
    pub rounds: usize,
    /// Episodes recorded per round.
    pub episodes_per_round: usize,
    /// Output directory (policy.safetensors after every round, progress.csv, training.txt).
    pub out: PathBuf,
    /// What the student learns.
    pub head: StudentHead,
    /// Who teaches it.
    pub teacher: Teacher,
}

impl ImitationOptions {
    /// Refuses zero rounds or zero episodes per round (a one-line error naming the options).
    pub fn check(&self) -> crate::Result<()> {
        if self.rounds == 0 || self.episodes_per_round == 0 {
            fail!(Config, "--rounds and --episodes-per-round must be positive");
        }
        if let Teacher::Search { proposals, .. } = self.teacher {
            if proposals == 0 {
                fail!(Config, "--proposal-count must be positive");
            }
            if self.head != StudentHead::Regression {
                fail!(Config, "--teacher search fine-tunes a PPO policy, so it takes --student mse");
            }
        }
        Ok(())
    }
}

impl ImitationOptions {
    /// The trained PPO policy expert iteration starts from (`None` for DAgger): refused in one line unless it
    /// is a capsule PPO policy on `env`'s observation set acting on magnet velocities.
    pub fn starting_policy(&self, env: &EnvConfig) -> crate::Result<Option<Checkpoint>> {
        let Teacher::Search { from: path, .. } = &self.teacher else { return Ok(None) };
        let ck = Checkpoint::load(path).map_err(|e| e.context(format!("--from {}", path.display())))?;
        let m = &ck.meta;
        if (m.algo.as_str(), m.env_kind.as_str()) != ("ppo", "capsule") {
            fail!(Config, "--from {}: expert iteration starts from a capsule PPO policy, not {} on {}", path.display(), m.algo, m.env_kind);
        }
        if m.obs_set != env.observation.name() {
            fail!(Config, "--from {}: the policy observes `{}`, the run `{}` (--observation)", path.display(), m.obs_set, env.observation.name());
        }
        if m.behavior.env_settings.waypoint_hold_steps > 0 {
            fail!(Config, "--from {}: a waypoint policy; expert iteration learns magnet-velocity actions", path.display());
        }
        Ok(Some(ck))
    }
}

/// One round's figures (a row of `progress.csv`).
#[derive(Clone, Debug, Serialize)]
pub struct RoundStats {
    /// Round, from 0.
    pub round: usize,
    /// Who drove: `planner`, `student` or `search`.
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
    /// The student's loss on all pairs after the round's fit: mean squared error ([`StudentHead::Regression`];
    /// in expert iteration, a target at a bound counts 2σ² times its censored negative log-likelihood instead)
    /// or mean cross-entropy, nats ([`StudentHead::Classes`]).
    pub loss: f64,
    /// The classifier's share of pairs whose most likely class is the planner's (`None` for regression).
    pub accuracy: Option<f64>,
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
    head: StudentHead,
    /// A fine-tuned student's σ per action component (its policy's, fixed): an action at a bound is then
    /// fitted as "at or beyond it" ([`Student::residual`]; expert iteration). `None`: plain squared error.
    censored_sigma: Option<Vec<f32>>,
}

/// The planner's labels of every recorded pair, in the student's form.
enum Targets {
    /// The actions, `act_dim` values per pair.
    Actions(Vec<f32>),
    /// The actions' headings ([`class_of`]).
    Classes(Vec<usize>),
}

impl Targets {
    /// Records the label of `teacher` and says whether it did (a classifier skips actions that are no heading).
    fn push(&mut self, teacher: &[f32]) -> bool {
        match self {
            Targets::Actions(t) => t.extend(teacher.iter().map(|a| a.clamp(-1.0, 1.0))),
            Targets::Classes(c) => match class_of(teacher) {
                Some(class) => c.push(class),
                None => return false,
            },
        }
        true
    }
}

/// Index of the largest value (the first of equals).
pub fn argmax(v: &[f32]) -> usize {
    v.iter().enumerate().fold(0, |best, (i, &x)| if x > v[best] { i } else { best })
}

impl Student {
    /// The error of the mean `y` of action component `dim` against the clamped action `t`, as a gradient:
    /// `y − t`, the derivative of half the squared error. A fine-tuned student ([`Student::censored_sigma`])
    /// acts on its mean plus Gaussian noise clamped to [-1, 1], so an action at a bound says only that the
    /// sample lay at or beyond it: there the residual is σ² times the derivative of the censored (Tobit)
    /// negative log-likelihood −ln Φ((±y − 1) / σ), so that the student's own samples, unselected, leave its
    /// mean where it is. (Fitted plainly, every mean is pulled inside the bounds; with the censored targets
    /// merely skipped, still inwards, as the targets inside pull and none pushes out: stop 38's first two
    /// runs fitted so, docs/RESULTS.md.)
    fn residual(&self, y: f32, t: f32, dim: usize) -> f32 {
        match &self.censored_sigma {
            Some(sigma) if t.abs() >= 1.0 => {
                let (side, s) = (t.signum() as f64, f64::from(sigma[dim]));
                let a = (side * f64::from(y) - 1.0) / s;
                (-side * s * inverse_mills(a)) as f32
            }
            _ => y - t,
        }
    }

    /// The loss term of `y` against `t` whose gradient [`Student::residual`] is, times 2: the squared error,
    /// and for a censored target 2σ² times its negative log-likelihood.
    fn loss_term(&self, y: f32, t: f32, dim: usize) -> f64 {
        match &self.censored_sigma {
            Some(sigma) if t.abs() >= 1.0 => {
                let s = f64::from(sigma[dim]);
                let a = (f64::from(t.signum()) * f64::from(y) - 1.0) / s;
                -2.0 * s * s * standard_normal_cdf(a).max(f64::MIN_POSITIVE).ln()
            }
            _ => f64::from(y - t).powi(2),
        }
    }

    fn act(&self, obs: &[f32]) -> Vec<f32> {
        let x = self.norm.apply(obs);
        let y = self.net.forward(&x, 1);
        match self.head {
            StudentHead::Regression => y.into_iter().map(|a| a.clamp(-1.0, 1.0)).collect(),
            StudentHead::Classes => {
                let classes = class_actions();
                classes[best_allowed(&y, &classes.concat(), obs)].to_vec()
            }
        }
    }

    /// `epochs` passes of minibatch Adam on the loss to `targets`; the loss (and the classifier's accuracy)
    /// on all pairs after.
    fn fit(&mut self, obs: &[Vec<f32>], targets: &Targets, act_dim: usize, (epochs, learning_rate): (usize, f64), rng: &mut ChaCha8Rng) -> (f64, Option<f64>) {
        let x: Vec<Vec<f32>> = obs.iter().map(|o| self.norm.apply(o)).collect();
        let obs_dim = x[0].len();
        let outputs = match targets {
            Targets::Actions(_) => act_dim,
            Targets::Classes(_) => CLASS_DIRECTIONS,
        };
        let mut order: Vec<usize> = (0..x.len()).collect();
        for _ in 0..epochs {
            order.shuffle(rng);
            for batch in order.chunks(BATCH_SIZE) {
                let rows = batch.len();
                let mut input = Vec::with_capacity(rows * obs_dim);
                for &i in batch {
                    input.extend_from_slice(&x[i]);
                }
                let (y, tape) = self.net.forward_taped(input, rows);
                let d_out: Vec<f32> = match targets {
                    Targets::Actions(t) => {
                        let scale = 2.0 / (rows * act_dim) as f32;
                        let target = batch.iter().flat_map(|&i| t[i * act_dim..(i + 1) * act_dim].iter().copied());
                        y.iter().zip(target).enumerate().map(|(k, (&y, t))| scale * self.residual(y, t, k % act_dim)).collect()
                    }
                    Targets::Classes(c) => {
                        // d(mean cross-entropy)/d(logits) = (softmax − one-hot) / rows.
                        let mut d = Vec::with_capacity(rows * outputs);
                        for (k, &i) in batch.iter().enumerate() {
                            let p = softmax(&y[k * outputs..(k + 1) * outputs]);
                            d.extend(p.iter().enumerate().map(|(j, &p)| (p - f32::from(j == c[i])) / rows as f32));
                        }
                        d
                    }
                };
                let mut grads = Vec::new();
                self.net.backward(&tape, d_out, rows, &mut grads);
                self.adam.step(self.net.params_mut(), &grads, learning_rate, ADAM_EPSILON);
            }
        }
        let (mut loss, mut right) = (0.0f64, 0usize);
        for chunk in order.chunks(4096) {
            let input: Vec<f32> = chunk.iter().flat_map(|&i| x[i].iter().copied()).collect();
            let y = self.net.forward(&input, chunk.len());
            for (k, &i) in chunk.iter().enumerate() {
                let row = &y[k * outputs..(k + 1) * outputs];
                match targets {
                    Targets::Actions(t) => {
                        loss += row.iter().zip(&t[i * act_dim..(i + 1) * act_dim]).enumerate().map(|(d, (&y, &t))| self.loss_term(y, t, d)).sum::<f64>();
                    }
                    Targets::Classes(c) => {
                        loss -= f64::from(softmax(row)[c[i]]).max(f64::MIN_POSITIVE).ln();
                        right += usize::from(argmax(row) == c[i]);
                    }
                }
            }
        }
        match targets {
            Targets::Actions(_) => (loss / (x.len() * act_dim) as f64, None),
            Targets::Classes(_) => (loss / x.len() as f64, Some(right as f64 / x.len() as f64)),
        }
    }
}

/// Φ(a), the standard normal distribution function.
fn standard_normal_cdf(a: f64) -> f64 {
    0.5 * libm::erfc(-a / std::f64::consts::SQRT_2)
}

/// φ(a) / Φ(a), the inverse Mills ratio of the lower tail: −d ln Φ(a) / da; −a (its asymptote) where Φ
/// underflows.
fn inverse_mills(a: f64) -> f64 {
    let cdf = standard_normal_cdf(a);
    if cdf < 1.0e-300 {
        return -a;
    }
    (-0.5 * a * a).exp() / (std::f64::consts::TAU.sqrt() * cdf)
}

/// The softmax of `logits` (shifted by their largest, so it cannot overflow).
pub fn softmax(logits: &[f32]) -> Vec<f32> {
    let top = logits.iter().copied().fold(f32::NEG_INFINITY, f32::max);
    let e: Vec<f32> = logits.iter().map(|&l| (l - top).exp()).collect();
    let sum: f32 = e.iter().sum();
    e.into_iter().map(|v| v / sum).collect()
}

/// Runs DAgger with the planner as the teacher, or expert iteration with the search on the student's samples
/// ([`Teacher`], module docs); writes `out/policy.safetensors` after every round and returns every round's
/// figures.
pub fn imitate(env: &EnvConfig, behavior: &Behavior, opts: &ImitationOptions) -> crate::Result<Vec<RoundStats>> {
    opts.check()?;
    if behavior.env_settings.waypoint_hold_steps > 0 {
        // The planner teaches magnet-velocity actions, one per control step; a waypoint environment would read
        // them as waypoints.
        fail!(Config, "magscan imitate learns magnet-velocity actions; env_settings.waypoint_hold_steps is for magscan train");
    }
    if opts.head == StudentHead::Classes && !env.observation.uses_stomach_frame() {
        // The classifier keeps to the planner's workspace, which only a stomach-frame observation carries.
        fail!(Config, "magscan imitate --student classes needs a stomach-frame observation (relative or frontier), not {}", env.observation.name());
    }
    // Expert iteration starts from a trained policy (its network's shape, log σ and normaliser); DAgger from
    // a freshly initialised network of the config's shape.
    let starting = opts.starting_policy(env)?;
    std::fs::create_dir_all(&opts.out).map_err(|e| Error::file("cannot create", &opts.out, e))?;
    let obs_dim = env.observation.dim();
    let act_dim = 2;
    let ns = &behavior.network_settings;
    let seed = behavior.env_settings.seed;
    let device = networks::plain_device();
    let outputs = match opts.head {
        StudentHead::Regression => act_dim,
        StudentHead::Classes => CLASS_DIRECTIONS,
    };
    let mut behavior = behavior.clone();
    let (net, norm, log_std) = match starting {
        Some(ck) => {
            behavior.network_settings = ck.meta.behavior.network_settings.clone();
            (FusedMlp::from_plain(&ck.get_layers("actor", obs_dim, act_dim)?, ck.activation()), ck.norm.clone(), ck.get("actor.log_std", &[act_dim])?)
        }
        None => {
            let init = networks::seeded_init(&device, seed, || Mlp::new(obs_dim, ns.hidden_units, ns.num_layers, outputs, ns.activation, &device)).export();
            (FusedMlp::from_plain(&init, ns.activation), RunningNorm::new(obs_dim, ns.normalize), vec![LOG_STD; act_dim])
        }
    };
    let behavior = &behavior;
    let adam = Adam::for_sizes(net.params().map(Vec::len));
    let censored_sigma = matches!(opts.teacher, Teacher::Search { .. }).then(|| log_std.iter().map(|l| l.exp()).collect());
    let mut student = Student { net, norm, adam, head: opts.head, censored_sigma };
    let fitting = match opts.teacher {
        Teacher::Planner => (EPOCHS_PER_ROUND, LEARNING_RATE),
        Teacher::Search { .. } => (SEARCH_EPOCHS_PER_ROUND, SEARCH_LEARNING_RATE),
    };
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut all_obs: Vec<Vec<f32>> = Vec::new();
    let mut all_targets = match opts.head {
        StudentHead::Regression => Targets::Actions(Vec::new()),
        StudentHead::Classes => Targets::Classes(Vec::new()),
    };
    let mut planner = Planner::new(PlannerConfig::default()).map_err(|e| Error::Config(e.to_string()))?;
    let progress_path = opts.out.join("progress.csv");
    let mut progress = std::fs::File::create(&progress_path).map_err(|e| Error::file("cannot write", &progress_path, e))?;
    writeln!(progress, "round,driver,pairs,coverage_60,coverage_120,coverage_150,ended_early,loss,accuracy,rollout_s,fit_s").map_err(|e| Error::file("cannot write", &progress_path, e))?;
    let mut rounds = Vec::new();
    for round in 0..opts.rounds {
        let start = std::time::Instant::now();
        // The search on the current student's samples (expert iteration).
        let mut search = match &opts.teacher {
            Teacher::Planner => None,
            Teacher::Search { proposals, .. } => {
                let current = LoadedPolicy::from_checkpoint(&student_checkpoint(&student, env, behavior, 0, &log_std))?;
                let samples = (0..*proposals as u64).map(|k| Box::new(current.clone().with_mode(ActionMode::Sample(k))) as Box<dyn sim_core::baselines::Policy>).collect();
                Some(PolicySearch::new(PlannerConfig::default(), samples).map_err(|e| Error::Config(e.to_string()))?)
            }
        };
        let driver = match (&search, round) {
            (Some(_), _) => "search",
            (None, 0) => "planner",
            (None, _) => "student",
        };
        let mut round_obs = Vec::new();
        let (mut at, mut ended_early) = ([0.0f64; 3], 0);
        for e in 0..opts.episodes_per_round {
            let g = round * opts.episodes_per_round + e;
            // Episode g gets the stomach and reward environment g of a training run gets.
            let mut world = crate::commands::capsule_envs_range(env, &behavior.env_settings, g..g + 1)?.remove(0);
            let mut obs = world.reset(SEED_BASE + g as u64);
            planner.reset();
            if let Some(search) = &mut search {
                search.reset(SEED_BASE + g as u64);
            }
            // The classifier's heading, held between the planner's replannings.
            let mut held = vec![0.0f32; act_dim];
            let mut coverage_at = ReportCoverage::default();
            loop {
                let replans = planner.replans_next();
                let teacher = match &mut search {
                    Some(search) => search.act(&world),
                    None => planner.act(&world),
                };
                let action = match opts.head {
                    _ if round == 0 || search.is_some() => teacher.clone(),
                    StudentHead::Regression => student.act(&obs),
                    StudentHead::Classes => {
                        if replans {
                            held = student.act(&obs);
                        }
                        within_workspace(&obs, &held)
                    }
                };
                // The classifier is taught at the planner's replannings only (module docs).
                let taught = match opts.head {
                    StudentHead::Regression => true,
                    StudentHead::Classes => replans,
                };
                if taught && all_targets.push(&teacher) {
                    round_obs.push(obs);
                }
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
        if search.is_none() {
            // A fine-tuned student keeps the normaliser its network was trained with.
            student.norm.update(&round_obs);
        }
        all_obs.extend(round_obs);
        let fit_start = std::time::Instant::now();
        let (loss, accuracy) = student.fit(&all_obs, &all_targets, act_dim, fitting, &mut rng);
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
            loss,
            accuracy,
            rollout_s,
            fit_s,
        };
        let ck = match opts.head {
            StudentHead::Regression => student_checkpoint(&student, env, behavior, all_obs.len(), &log_std),
            StudentHead::Classes => {
                let mut ck = bare_checkpoint(&student, env, behavior, all_obs.len(), CLASSES_ALGO);
                ck.put(CLASS_ACTIONS_TENSOR, vec![outputs, act_dim], class_actions().concat());
                ck.put(HOLD_TENSOR, vec![1], vec![planner.config().replan_steps as f32]);
                ck
            }
        };
        ck.save(&opts.out.join("policy.safetensors"))?;
        writeln!(
            progress,
            "{},{},{},{:.4},{:.4},{:.4},{},{:.6},{},{:.1},{:.1}",
            stats.round,
            stats.driver,
            stats.pairs,
            stats.coverage_60,
            stats.coverage_120,
            stats.coverage_150,
            stats.ended_early,
            stats.loss,
            stats.accuracy.map_or(String::new(), |a| format!("{a:.4}")),
            stats.rollout_s,
            stats.fit_s
        )
        .and_then(|_| progress.flush())
        .map_err(|e| Error::file("cannot write", &progress_path, e))?;
        eprintln!(
            "round {round} ({driver} drove): coverage {:.2} / {:.2} / {:.2} %, {} ended early; {} pairs, loss {:.4}{}; {:.0} s + fit {:.0} s",
            stats.coverage_60,
            stats.coverage_120,
            stats.coverage_150,
            ended_early,
            stats.pairs,
            loss,
            accuracy.map_or(String::new(), |a| format!(", accuracy {:.1} %", 100.0 * a)),
            rollout_s,
            fit_s
        );
        rounds.push(stats);
    }
    Ok(rounds)
}

/// The student's network and normaliser as a checkpoint of algorithm `algo` (no head-specific tensors).
fn bare_checkpoint(student: &Student, env: &EnvConfig, behavior: &Behavior, step: usize, algo: &str) -> Checkpoint {
    let mut ck = Checkpoint::new(
        CheckpointMeta {
            algo: algo.into(),
            env_kind: "capsule".into(),
            obs_set: env.observation.name().into(),
            obs_dim: env.observation.dim(),
            action_dim: 2,
            step: step as u64,
            behavior: behavior.clone(),
        },
        student.norm.clone(),
    );
    ck.put_layers("actor", &student.net.to_plain());
    ck
}

/// A regression student as the PPO policy it is written as, with the log σ `log_std`.
fn student_checkpoint(student: &Student, env: &EnvConfig, behavior: &Behavior, step: usize, log_std: &[f32]) -> Checkpoint {
    let mut ck = bare_checkpoint(student, env, behavior, step, "ppo");
    ck.put("actor.log_std", vec![log_std.len()], log_std.to_vec());
    ck
}

/// The policy file [`imitate`] writes in `out`.
pub fn policy_path(out: &Path) -> PathBuf {
    out.join("policy.safetensors")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A target inside the bounds is fitted by its error; one at a bound by the censored likelihood: its
    /// residual pushes the mean outwards, hard when the mean is inside and hardly when far beyond, and is the
    /// derivative of its loss term (checked by finite difference); the student's own unselected samples
    /// leave a mean near the bound where it is (the residuals average to 0).
    #[test]
    fn a_target_at_a_bound_is_fitted_as_at_or_beyond_it() {
        let device = networks::plain_device();
        let net = FusedMlp::from_plain(&networks::seeded_init(&device, 1, || Mlp::new(2, 4, 1, 2, crate::config::Activation::Swish, &device)).export(), crate::config::Activation::Swish);
        let adam = Adam::for_sizes(net.params().map(Vec::len));
        let sigma = 0.4f32;
        let mut s = Student { net, norm: RunningNorm::new(2, false), adam, head: StudentHead::Regression, censored_sigma: Some(vec![sigma; 2]) };
        assert_eq!((s.residual(0.75, 0.5, 0), s.residual(-0.25, 0.5, 1)), (0.25, -0.75));
        // At y = 1 (a = 0): −σ φ(0) / Φ(0) = −σ · 0.398942 / 0.5.
        assert!((s.residual(1.0, 1.0, 0) - (-sigma * 0.797_884_6)).abs() < 1e-6);
        assert!((s.residual(-1.0, -1.0, 1) - sigma * 0.797_884_6).abs() < 1e-6, "mirrored at -1");
        assert!(s.residual(0.0, 1.0, 0) < s.residual(1.0, 1.0, 0) && s.residual(3.0, 1.0, 0).abs() < 1e-6);
        assert!(s.residual(-20.0, 1.0, 0).is_finite() && s.residual(-20.0, 1.0, 0) < -20.0, "far on the wrong side: its asymptote");
        for (y, t) in [(0.9f32, 1.0f32), (1.3, 1.0), (-0.6, -1.0), (0.2, 0.5)] {
            let h = 1e-3;
            let numeric = (s.loss_term(y + h, t, 0) - s.loss_term(y - h, t, 0)) / (2.0 * f64::from(h)) / 2.0;
            assert!((numeric - f64::from(s.residual(y, t, 0))).abs() < 1e-3, "y {y} t {t}: {numeric} against {}", s.residual(y, t, 0));
        }
        // Its own samples clamped: mean 0.9, σ 0.4 → the residuals' average is 0 (to sampling error).
        use rand_distr::{Distribution, StandardNormal};
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let n = 200_000;
        let mean: f64 = (0..n).map(|_| { let z: f32 = StandardNormal.sample(&mut rng); f64::from(s.residual(0.9, (0.9 + sigma * z).clamp(-1.0, 1.0), 0)) }).sum::<f64>() / f64::from(n);
        assert!(mean.abs() < 3e-3, "{mean}");
        s.censored_sigma = None;
        assert_eq!(s.residual(1.5, 1.0, 0), 0.5, "DAgger's regression fits plainly");
    }
}
