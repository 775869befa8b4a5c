//! World subcommands: `stomach`, `field`, `eval`.

use anyhow::{bail, Context};
use clap::Args;
use magscan_policy::PolicySpec;
use sim_core::camera::CameraPreset;
use sim_core::env::{CapsuleEnv, EnvConfig, ObsSet};
use sim_core::planner::{Planner, PlannerConfig, PolicySearch};
use sim_core::rollout::{mean_coverage_at, run_episode, run_planned_episode, run_search_episode, run_seeker_episode, TRACE_HEADER};
use sim_core::seeker::{Seeker, SeekerStats, StallConfig};
use sim_core::world::WorldConfig;
use sim_core::Vec3;
use std::io::Write;
use std::path::PathBuf;

/// Options every world-building command takes.
#[derive(Args, Clone, Debug)]
pub struct WorldArgs {
    /// `builtin` (default), `builtin:SEED` (a seeded shape variation), `family:[FORM:]SEED` (the wider family: j, bean or cascade, 250-1000 ml, tilted), `freeform:SEED` (a generic deformed ellipsoid, some folded back, 250-1000 ml), `family:*`, `family:FORM:*` or `freeform:*` (a new shape each episode, that of the episode seed; training and checkpoint evaluation) or a mesh file (.obj, .stl, .ply).
    #[arg(long)]
    pub stomach: Option<String>,
    /// Scale applied to a loaded mesh (0.001 for a mesh in millimetres); default 1.
    #[arg(long)]
    pub stomach_scale: Option<f64>,
    /// Camera preset: vrcaps (77°, 25 mm; default) or pillcam (140°, 30 mm).
    #[arg(long)]
    pub camera: Option<String>,
    /// A YAML world configuration (physics, actuator, ...; see configs/world.yaml); the flags above
    /// override it.
    #[arg(long)]
    pub world_config: Option<PathBuf>,
}

impl WorldArgs {
    /// The world configuration these options select (defaults for everything else).
    pub fn world_config(&self) -> anyhow::Result<WorldConfig> {
        let mut config = match &self.world_config {
            Some(path) => {
                let text = std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
                serde_norway::from_str::<WorldConfig>(&text).map_err(|e| anyhow::anyhow!("{}: {}", path.display(), e.to_string().replace('\n', " ")))?
            }
            None => WorldConfig::default(),
        };
        if let Some(s) = &self.stomach {
            config.stomach = s.clone();
        }
        if let Some(s) = self.stomach_scale {
            config.stomach_scale = s;
        }
        if let Some(c) = &self.camera {
            config.camera = c.parse::<CameraPreset>()?;
        }
        Ok(config)
    }
}

/// `magscan stomach`.
#[derive(Args, Debug)]
pub struct StomachArgs {
    #[command(flatten)]
    world: WorldArgs,
    /// Write the mesh in use (metres, vertex order = coverage index order) to this OBJ file.
    #[arg(long)]
    export: Option<PathBuf>,
    /// Overwrite the export file if it exists.
    #[arg(long)]
    force: bool,
}

/// Builds the stomach, prints its size and optionally exports it.
pub fn stomach(a: StomachArgs) -> anyhow::Result<()> {
    let config = a.world.world_config()?;
    let source: sim_core::stomach::StomachSource = config.stomach.parse()?;
    let mesh = sim_core::stomach::build(&source, config.stomach_scale)?;
    let (lo, hi) = mesh.bounds();
    let size = hi - lo;
    println!(
        "stomach {}: {} vertices, {} triangles, {:.1} x {:.1} x {:.1} mm, {:.0} ml",
        config.stomach,
        mesh.vertices.len(),
        mesh.triangles.len(),
        size.x * 1e3,
        size.y * 1e3,
        size.z * 1e3,
        mesh.signed_volume() * 1e6
    );
    if let Some(path) = a.export {
        if path.exists() && !a.force {
            bail!("{} exists; pass --force to overwrite it", path.display());
        }
        let mut f = std::io::BufWriter::new(std::fs::File::create(&path).with_context(|| format!("cannot create {}", path.display()))?);
        mesh.write_obj(&mut f)?;
        f.flush()?;
        println!("wrote {}", path.display());
    }
    Ok(())
}

fn parse_vec3(s: &str, what: &str) -> anyhow::Result<Vec3> {
    let parts: Vec<f64> = s.split(',').map(|p| p.trim().parse::<f64>()).collect::<Result<_, _>>().with_context(|| format!("{what} must be X,Y,Z in metres, got '{s}'"))?;
    if parts.len() != 3 || parts.iter().any(|p| !p.is_finite()) {
        bail!("{what} must be three finite numbers X,Y,Z, got '{s}'");
    }
    Ok(Vec3::new(parts[0], parts[1], parts[2]))
}

/// `magscan field`.
#[derive(Args, Debug)]
pub struct FieldArgs {
    /// EPM position X,Y,Z, m.
    #[arg(long, allow_hyphen_values = true)]
    epm: String,
    /// Capsule magnet position X,Y,Z, m.
    #[arg(long, allow_hyphen_values = true)]
    at: String,
    /// Direction of the capsule's magnetic moment X,Y,Z (normalised; default: aligned with the field).
    #[arg(long, allow_hyphen_values = true)]
    capsule_axis: Option<String>,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

/// Prints B, F and τ on the capsule magnet with the default magnets.
pub fn field(a: FieldArgs) -> anyhow::Result<()> {
    let physics = sim_core::physics::PhysicsConfig::default();
    let epm = parse_vec3(&a.epm, "--epm")?;
    let at = parse_vec3(&a.at, "--at")?;
    if (at - epm).norm() < 1e-6 {
        bail!("--at coincides with --epm: the dipole field is singular there");
    }
    let m_epm = Vec3::from(physics.epm_moment_am2);
    let strength = physics.capsule_moment_am2.abs();
    let axis = match &a.capsule_axis {
        Some(s) => {
            let v = parse_vec3(s, "--capsule-axis")?;
            if v.norm() == 0.0 {
                bail!("--capsule-axis must not be zero");
            }
            v.normalize()
        }
        None => sim_core::magnetics::field(&m_epm, &(at - epm)).normalize(),
    };
    let m_c = axis * strength;
    let i = sim_core::magnetics::interaction(&m_epm, &epm, &m_c, &at);
    let arr = |v: &Vec3| [v.x, v.y, v.z];
    if a.json {
        let out = serde_json::json!({
            "epm_moment": arr(&m_epm), "capsule_moment": arr(&m_c),
            "B": arr(&i.b), "F": arr(&i.force), "torque": arr(&i.torque),
        });
        println!("{out}");
    } else {
        println!("EPM moment      {:?} A·m²\ncapsule moment  {:?} A·m²\nB               {:?} T\nF               {:?} N\ntorque          {:?} N·m", arr(&m_epm), arr(&m_c), arr(&i.b), arr(&i.force), arr(&i.torque));
    }
    Ok(())
}

/// `magscan eval`.
#[derive(Args, Debug)]
pub struct EvalArgs {
    /// capsule or pendulum.
    #[arg(long, default_value = "capsule")]
    env: String,
    /// A checkpoint (.safetensors), an ensemble (.ensemble: a text file naming checkpoints, one per
    /// line, acting on their average Gaussian), `random`, `lawnmower`, `constant:AX,AY`, `frontier` (the
    /// frontier seeker, `sim_core::seeker`: the magnet driven above the nearest unseen wall of the scan;
    /// not privileged) or `planner` (the privileged model-based planner, `sim_core::planner`: it sees the
    /// true world; the coverage ceiling).
    /// A checkpoint or ensemble with a world.yaml beside it (the world it trained in) is evaluated in that
    /// world unless --world-config names another.
    #[arg(long)]
    policy: String,
    /// With a policy (a checkpoint, lawnmower, ...): the frontier seeker takes over whenever coverage grew less than
    /// --stall-gain points in --stall-window s, until it has gained --resume-gain points
    /// (`sim_core::seeker`).
    #[arg(long)]
    stall_fallback: bool,
    /// Stall fallback: window over which coverage must grow, s (a whole number of control steps).
    #[arg(long, requires = "stall_fallback", default_value_t = sim_core::seeker::DEFAULT_WINDOW_STEPS as f64 * sim_core::world::CONTROL_DT)]
    stall_window: f64,
    /// Stall fallback: less coverage gain than this in the window (percentage points) is a stall.
    #[arg(long, requires = "stall_fallback", default_value_t = sim_core::seeker::DEFAULT_STALL_GAIN_PCT)]
    stall_gain: f64,
    /// Stall fallback: the policy acts again once the seeker has gained this much (percentage points).
    #[arg(long, requires = "stall_fallback", default_value_t = sim_core::seeker::DEFAULT_RESUME_GAIN_PCT)]
    resume_gain: f64,
    /// Planner: waypoints per ring around the magnet (the candidates are the rings, "stay" and the frontier).
    #[arg(long, default_value_t = sim_core::planner::DEFAULT_DIRECTIONS)]
    planner_directions: usize,
    /// Planner: rings of waypoints around the magnet.
    #[arg(long, default_value_t = sim_core::planner::DEFAULT_RINGS)]
    planner_rings: usize,
    /// Planner: look-ahead of each candidate, s (a whole number of 0.1 s control steps).
    #[arg(long, default_value_t = sim_core::planner::DEFAULT_HORIZON_STEPS as f64 * sim_core::world::CONTROL_DT)]
    planner_horizon: f64,
    /// Planner: time between replannings, s (a whole number of control steps).
    #[arg(long, default_value_t = sim_core::planner::DEFAULT_REPLAN_STEPS as f64 * sim_core::world::CONTROL_DT)]
    planner_replan: f64,
    /// Planner: the EPM's moment in its model (the copies it rolls candidates on) relative to the true
    /// one; 1 is the exact model (the ceiling), 1.1 a magnet believed 10 % stronger than it is.
    #[arg(long, default_value_t = 1.0)]
    planner_model_epm_scale: f64,
    /// Planner: search on this checkpoint instead of the waypoints (an experiment,
    /// `sim_core::planner::PolicySearch`): --planner-proposal-count samples of the policy rolled forward,
    /// the best one's first actions taken.
    #[arg(long)]
    planner_proposals: Option<String>,
    /// Planner: proposals per replanning with --planner-proposals (the policy sampled with streams 0..K).
    #[arg(long, default_value_t = 8, requires = "planner_proposals")]
    planner_proposal_count: usize,
    /// Episodes to run.
    #[arg(long, default_value_t = 5)]
    episodes: usize,
    /// Seed of the first episode (episode i uses seed + i).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Print JSON.
    #[arg(long)]
    json: bool,
    /// Write episode 1's per-step trace to this CSV.
    #[arg(long)]
    trace: Option<PathBuf>,
    /// Observation set for scripted policies (a checkpoint says its own): paper, extended, relative or frontier.
    #[arg(long, default_value = "paper")]
    observation: String,
    /// How a checkpoint acts: `mean` (deterministic) or `sample[:SEED]` (ML-Agents' default inference: a
    /// sample from the policy, reseeded each episode from SEED and the episode's seed), or
    /// `sample:SEED:SCALE` (the same with the noise's σ times SCALE).
    #[arg(long, default_value = "mean")]
    action_mode: magscan_policy::ActionMode,
    /// Evaluate on every stomach of this set file (one per line: `builtin`, `builtin:SEED`, `family:[FORM:]SEED`, `freeform:SEED` or a mesh path,
    /// optionally a scale; the same episode seeds on each): one row per stomach plus the mean.
    #[arg(long, conflicts_with_all = ["stomach", "stomach_scale", "trace"])]
    stomach_set: Option<PathBuf>,
    #[command(flatten)]
    world: WorldArgs,
}

/// What `magscan eval` runs: a policy from the factory, or the planner (which acts on the world, not on
/// an observation, so it is not a factory policy).
enum EvalPolicy {
    Spec(PolicySpec),
    Planner(PlannerConfig),
    /// The frontier seeker, alone or as the stall fallback of a factory policy.
    Seeker(Option<PolicySpec>, StallConfig),
    /// Search on a policy's samples (`--planner-proposals`): the planner's horizon and model, the
    /// policy, the number of samples, the policy's path.
    Search(PlannerConfig, PolicySpec, usize, String),
}

impl EvalArgs {
    /// The planner's configuration from `--planner-*` (seconds to whole control steps).
    fn planner_config(&self) -> anyhow::Result<PlannerConfig> {
        let c = PlannerConfig {
            directions: self.planner_directions,
            rings: self.planner_rings,
            horizon_steps: control_steps(self.planner_horizon, "planner-horizon")?,
            replan_steps: control_steps(self.planner_replan, "planner-replan")?,
            model_epm_scale: self.planner_model_epm_scale,
        };
        c.check()?;
        Ok(c)
    }

    /// The first `--planner-*` flag set to other than its default, if any: they apply to `--policy
    /// planner` only, and another policy would silently ignore them.
    fn planner_flag_given(&self) -> Option<&'static str> {
        let given = [
            ("planner-directions", self.planner_directions != sim_core::planner::DEFAULT_DIRECTIONS),
            ("planner-rings", self.planner_rings != sim_core::planner::DEFAULT_RINGS),
            ("planner-horizon", self.planner_horizon != sim_core::planner::DEFAULT_HORIZON_STEPS as f64 * sim_core::world::CONTROL_DT),
            ("planner-replan", self.planner_replan != sim_core::planner::DEFAULT_REPLAN_STEPS as f64 * sim_core::world::CONTROL_DT),
            ("planner-model-epm-scale", self.planner_model_epm_scale != 1.0),
            ("planner-proposals", self.planner_proposals.is_some()),
        ];
        given.into_iter().find(|(_, g)| *g).map(|(flag, _)| flag)
    }

    /// The stall fallback's settings from `--stall-*` and `--resume-gain`.
    fn stall_config(&self) -> anyhow::Result<StallConfig> {
        let c = StallConfig { window_steps: control_steps(self.stall_window, "stall-window")?, stall_gain_pct: self.stall_gain, resume_gain_pct: self.resume_gain };
        c.check()?;
        Ok(c)
    }
}

/// `s` seconds as whole control steps, or a one-line error naming `--flag`.
fn control_steps(s: f64, flag: &str) -> anyhow::Result<usize> {
    let n = s / sim_core::world::CONTROL_DT;
    if !(n.is_finite() && n >= 0.5 && (n - n.round()).abs() < 1e-6) {
        bail!("--{flag} must be a positive multiple of {} s, got {s}", sim_core::world::CONTROL_DT);
    }
    Ok(n.round() as usize)
}

/// The results of `--episodes` episodes on one world.
struct WorldEval {
    episodes: Vec<sim_core::rollout::EpisodeResult>,
    steps: u64,
    secs: f64,
    camera: sim_core::camera::CameraModel,
    policy_name: String,
    /// The planner's cost, when it ran.
    planner: Option<sim_core::planner::PlannerStats>,
    /// What the frontier seeker did, when it ran.
    seeker: Option<SeekerStats>,
}

impl WorldEval {
    fn json_episodes(&self) -> Vec<serde_json::Value> {
        self.episodes
            .iter()
            .map(|e| serde_json::json!({"coverage_at": e.coverage_at, "final_coverage": e.final_coverage, "steps": e.steps, "reason": e.reason, "wall_recoveries": e.wall_recoveries, "frozen_steps": e.frozen_steps, "wall_pushes": e.wall_pushes, "magnet_clearance_min_m": e.magnet_clearance_min_m}))
            .collect()
    }
}

/// The episodes that ended before the time limit, by reason, with the range of their end times:
/// `capsule_speed ×3 at 18.2-24.0 s`, or `none` (the human form of the JSON's per-episode `reason`).
fn early_ends(episodes: &[sim_core::rollout::EpisodeResult]) -> String {
    let mut by_reason: std::collections::BTreeMap<&str, Vec<f64>> = Default::default();
    for e in episodes.iter().filter(|e| e.reason != sim_core::episode::EndReason::TimeLimit) {
        by_reason.entry(e.reason.as_str()).or_default().push(e.steps as f64 * sim_core::world::CONTROL_DT);
    }
    if by_reason.is_empty() {
        return "none".to_string();
    }
    let range = |t: &[f64]| {
        let (lo, hi) = t.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &x| (lo.min(x), hi.max(x)));
        if lo == hi { format!("{lo:.1} s") } else { format!("{lo:.1}-{hi:.1} s") }
    };
    by_reason.iter().map(|(reason, t)| format!("{reason} ×{} at {}", t.len(), range(t))).collect::<Vec<_>>().join(", ")
}

/// Runs the episodes of `a` on `world` with the policy `a.policy` (`checkpoint` when it is one).
fn eval_world(
    a: &EvalArgs,
    world: sim_core::world::WorldConfig,
    observation: ObsSet,
    policy: &EvalPolicy,
    progress: &indicatif::ProgressBar,
) -> anyhow::Result<WorldEval> {
    if sim_core::env::per_episode_stomach(&world.stomach).is_some() && matches!(policy, EvalPolicy::Spec(PolicySpec::Lawnmower) | EvalPolicy::Seeker(Some(PolicySpec::Lawnmower), _)) {
        bail!("--stomach {}: a stomach drawn per episode leaves the lawnmower no fixed footprint to sweep; list fixed stomachs in a --stomach-set", world.stomach);
    }
    let config = EnvConfig { world, observation, ..EnvConfig::default() };
    let mut env = CapsuleEnv::new(config)?;
    enum Actor {
        Policy(Box<dyn sim_core::baselines::Policy>),
        Planner(Planner),
        Seeker(Seeker),
        Search(PolicySearch),
    }
    let build = |spec: &PolicySpec| spec.build(observation, a.action_mode, env.world().mesh(), env.config().world.actuator.max_speed_mps);
    let mut actor = match policy {
        EvalPolicy::Spec(spec) => Actor::Policy(build(spec)?),
        EvalPolicy::Planner(c) => Actor::Planner(Planner::new(*c)?),
        EvalPolicy::Seeker(None, _) => Actor::Seeker(Seeker::alone()),
        EvalPolicy::Seeker(Some(spec), stall) => Actor::Seeker(Seeker::fallback_for(build(spec)?, *stall)?),
        EvalPolicy::Search(c, spec, k, _) => {
            let max_speed = env.config().world.actuator.max_speed_mps;
            let proposals = (0..*k as u64).map(|i| spec.build(observation, magscan_policy::ActionMode::Sample(i), env.world().mesh(), max_speed)).collect::<Result<Vec<_>, _>>()?;
            Actor::Search(PolicySearch::new(*c, proposals)?)
        }
    };
    let mut trace = match &a.trace {
        Some(path) => {
            let mut f = std::io::BufWriter::new(std::fs::File::create(path).with_context(|| format!("cannot create {}", path.display()))?);
            writeln!(f, "{TRACE_HEADER}")?;
            Some(f)
        }
        None => None,
    };
    let start = std::time::Instant::now();
    let mut episodes = Vec::new();
    let mut steps = 0u64;
    for i in 0..a.episodes {
        let mut write_err = None;
        let on_step = |row: &sim_core::rollout::TraceRow| {
            if i == 0 {
                if let Some(f) = trace.as_mut() {
                    if let Err(e) = writeln!(f, "{}", row.csv()) {
                        write_err.get_or_insert(e);
                    }
                }
            }
        };
        let seed = a.seed + i as u64;
        let r = match &mut actor {
            Actor::Policy(p) => run_episode(&mut env, p.as_mut(), seed, on_step),
            Actor::Planner(p) => run_planned_episode(&mut env, p, seed, on_step),
            Actor::Seeker(s) => run_seeker_episode(&mut env, s, seed, on_step),
            Actor::Search(s) => run_search_episode(&mut env, s, seed, on_step),
        };
        if let Some(e) = write_err {
            bail!("cannot write the trace: {e}");
        }
        steps += r.steps;
        progress.inc(1);
        episodes.push(r);
    }
    if let Some(mut f) = trace {
        f.flush()?;
    }
    let (policy_name, planner, seeker) = match &actor {
        Actor::Policy(p) => (p.name(), None, None),
        Actor::Planner(p) => ("planner".to_string(), Some(*p.stats()), None),
        Actor::Seeker(s) => (s.name(), None, Some(*s.stats())),
        Actor::Search(s) => ("planner-search".to_string(), Some(*s.stats()), None),
    };
    Ok(WorldEval { episodes, steps, secs: start.elapsed().as_secs_f64(), camera: env.world().camera(), policy_name, planner, seeker })
}

/// Runs the evaluation and prints the design's JSON.
pub fn eval(mut a: EvalArgs) -> anyhow::Result<()> {
    if a.world.world_config.is_none() {
        a.world.world_config = magscan_policy::commands::world_beside(std::path::Path::new(&a.policy));
        if let Some(w) = &a.world.world_config {
            eprintln!("world: {} (the policy's own; --world-config overrides)", w.display());
        }
    }
    if a.episodes == 0 {
        bail!("--episodes must be at least 1");
    }
    match a.env.as_str() {
        "pendulum" => {
            if matches!(a.policy.as_str(), "random" | "lawnmower") {
                bail!("pendulum evaluation needs a checkpoint, not '{}'", a.policy);
            }
            let r = magscan_policy::commands::eval_pendulum(std::path::Path::new(&a.policy), a.episodes, a.seed)?;
            if a.json {
                println!("{}", serde_json::to_string(&r)?);
            } else {
                println!("mean return {:.1} over {} episodes", r.mean_return, r.returns.len());
            }
            return Ok(());
        }
        "capsule" => {}
        other => bail!("unknown --env '{other}' (use capsule or pendulum)"),
    }
    // `--observation` must name a set even when a checkpoint's own is used (as before the factory).
    a.observation.parse::<ObsSet>()?;
    if a.policy != "planner" {
        if let Some(flag) = a.planner_flag_given() {
            bail!("--{flag} applies to --policy planner, not to --policy {}", a.policy);
        }
    }
    let (policy, observation) = if a.policy == "planner" {
        if a.action_mode != magscan_policy::ActionMode::Mean {
            bail!("action mode `{}` applies to checkpoints, not to the planner", a.action_mode);
        }
        if a.stall_fallback {
            bail!("--stall-fallback wraps a policy (a checkpoint, lawnmower, ...), not the planner");
        }
        match &a.planner_proposals {
            Some(p) => {
                let spec = PolicySpec::parse(p, magscan_policy::ActionMode::Sample(0))?;
                let observation = spec.observation(&a.observation)?;
                (EvalPolicy::Search(a.planner_config()?, spec, a.planner_proposal_count, p.clone()), observation)
            }
            None => (EvalPolicy::Planner(a.planner_config()?), a.observation.parse::<ObsSet>()?),
        }
    } else if a.policy == "frontier" {
        if a.stall_fallback {
            bail!("--stall-fallback wraps a policy (a checkpoint, lawnmower, ...); `frontier` is the seeker itself");
        }
        (EvalPolicy::Seeker(None, a.stall_config()?), a.observation.parse::<ObsSet>()?)
    } else {
        let spec = PolicySpec::parse(&a.policy, a.action_mode)?;
        let observation = spec.observation(&a.observation)?;
        if a.stall_fallback {
            (EvalPolicy::Seeker(Some(spec), a.stall_config()?), observation)
        } else {
            (EvalPolicy::Spec(spec), observation)
        }
    };
    if let Some(set_path) = &a.stomach_set {
        return eval_stomach_set(&a, set_path, observation, &policy);
    }
    let bar = if a.json { indicatif::ProgressBar::hidden() } else { indicatif::ProgressBar::new(a.episodes as u64) };
    let r = eval_world(&a, a.world.world_config()?, observation, &policy, &bar)?;
    bar.finish_and_clear();
    let mean = mean_coverage_at(&r.episodes);
    let mut out = serde_json::json!({
        "policy": r.policy_name,
        "episodes": r.json_episodes(),
        "mean_coverage_at": mean,
        "env_steps_per_s": r.steps as f64 / r.secs,
        "camera": {"fov_deg": r.camera.fov_rad.to_degrees(), "range_m": r.camera.range_m},
    });
    if let Some(j) = planner_json_for(&policy, r.planner.iter()) {
        out["planner"] = j;
    }
    if let Some(j) = seeker_json(&policy, r.seeker.iter()) {
        out["seeker"] = j;
    }
    if a.json {
        println!("{out}");
    } else {
        println!(
            "{}: coverage at 60/120/150 s = {:.2} / {:.2} / {:.2} % (mean of {} episodes), {:.0} env-steps/s",
            r.policy_name,
            mean["60"],
            mean["120"],
            mean["150"],
            a.episodes,
            r.steps as f64 / r.secs
        );
        println!("ended early: {}", early_ends(&r.episodes));
        let pushed: Vec<u64> = r.episodes.iter().map(|e| e.wall_pushes).filter(|&n| n > 0).collect();
        if !pushed.is_empty() {
            println!("capsule pushed out of the wall (wedged into a crease) in {} of {} episodes; pushes: {}", pushed.len(), r.episodes.len(), pushed.iter().sum::<u64>());
        }
        if let Some(below) = magnet_below_stomach_top(&r.episodes) {
            println!("magnet's centre below the stomach's highest point {below}; {MAGNET_BELOW_TOP_ADVICE}");
        }
        if let Some(j) = planner_json_for(&policy, r.planner.iter()) {
            print_planner_cost(&j);
        }
        if let Some(j) = seeker_json(&policy, r.seeker.iter()) {
            print_seeker_share(&j);
        }
    }
    Ok(())
}

/// What the frontier seeker did, summed over `stats` (one per world), with the stall settings when it
/// was a fallback; `None` for other policies.
fn seeker_json<'a>(policy: &EvalPolicy, stats: impl Iterator<Item = &'a SeekerStats>) -> Option<serde_json::Value> {
    let EvalPolicy::Seeker(inner, stall) = policy else { return None };
    let mut total = SeekerStats::default();
    for s in stats {
        total += s;
    }
    let mut j = serde_json::json!({
        "privileged": false,
        "control_steps": total.control_steps,
        "seeker_steps": total.seeker_steps,
        "seeker_share": if total.control_steps > 0 { total.seeker_steps as f64 / total.control_steps as f64 } else { 0.0 },
        "takeovers": total.takeovers,
        "frontiers_given_up": total.frontiers_given_up,
    });
    if inner.is_some() {
        j["stall"] = serde_json::json!({
            "window_s": stall.window_steps as f64 * sim_core::world::CONTROL_DT,
            "stall_gain_pct": stall.stall_gain_pct,
            "resume_gain_pct": stall.resume_gain_pct,
        });
    }
    Some(j)
}

/// One line on how much the frontier seeker drove.
fn print_seeker_share(j: &serde_json::Value) {
    println!(
        "frontier seeker: drove {:.1} % of the control steps, {} takeovers, {} frontiers given up",
        100.0 * j["seeker_share"].as_f64().unwrap_or(0.0),
        j["takeovers"],
        j["frontiers_given_up"]
    );
}

/// [`planner_json`] for the planner or a search on a policy's samples (its candidates are the
/// samples; no waypoint rings); `None` for other policies.
fn planner_json_for<'a>(policy: &EvalPolicy, stats: impl Iterator<Item = &'a sim_core::planner::PlannerStats>) -> Option<serde_json::Value> {
    match policy {
        EvalPolicy::Planner(c) => Some(planner_json(c, stats)),
        EvalPolicy::Search(c, _, k, path) => {
            let mut j = planner_json(c, stats);
            let o = j.as_object_mut().expect("an object");
            o.remove("directions");
            o.remove("rings");
            o.insert("candidates_per_replan".into(), (*k).into());
            o.insert("proposals".into(), path.clone().into());
            Some(j)
        }
        EvalPolicy::Spec(_) | EvalPolicy::Seeker(..) => None,
    }
}

/// The planner's hyperparameters and cost per control step, summed over `stats` (one per world).
fn planner_json<'a>(c: &PlannerConfig, stats: impl Iterator<Item = &'a sim_core::planner::PlannerStats>) -> serde_json::Value {
    let mut total = sim_core::planner::PlannerStats::default();
    for s in stats {
        total += s;
    }
    let (steps, world_steps, secs) = (total.control_steps, total.world_steps, total.planning_s);
    let per = |x: f64| if steps > 0 { x / steps as f64 } else { 0.0 };
    let mut j = serde_json::json!({
        "directions": c.directions,
        "rings": c.rings,
        "candidates_per_replan": c.candidates_per_replan(),
        "horizon_s": c.horizon_steps as f64 * sim_core::world::CONTROL_DT,
        "replan_s": c.replan_steps as f64 * sim_core::world::CONTROL_DT,
        "privileged": true,
        "control_steps": steps,
        "replans": total.replans,
        "frontier_replans": total.frontier_replans,
        "frontiers_given_up": total.frontiers_given_up,
        "world_steps_per_control_step": per(world_steps as f64),
        // Wall time; the candidates are rolled forward on `threads` threads.
        "threads": sim_core::planner::rollout_threads(),
        "ms_per_control_step": per(secs * 1e3),
        "ms_per_world_step": if world_steps > 0 { secs * 1e3 / world_steps as f64 } else { 0.0 },
    });
    // Only when the model is not exact, so the ceiling's JSON reads as before.
    if c.model_epm_scale != 1.0 {
        j["model_epm_scale"] = c.model_epm_scale.into();
    }
    j
}

fn print_planner_cost(p: &serde_json::Value) {
    let candidates = match p.get("proposals") {
        Some(policy) => format!("{} samples of {policy}", p["candidates_per_replan"]),
        None => format!("{} candidates: {} rings of {} waypoints, stay and the frontier", p["candidates_per_replan"], p["rings"], p["directions"]),
    };
    println!(
        "planner ({candidates}; horizon {} s, replanning every {} s; privileged: it sees the true world): {:.1} world steps and {:.2} ms of planning per control step on {} threads ({:.3} ms of wall time per world step)",
        p["horizon_s"], p["replan_s"], p["world_steps_per_control_step"].as_f64().unwrap_or(0.0), p["ms_per_control_step"].as_f64().unwrap_or(0.0), p["threads"], p["ms_per_world_step"].as_f64().unwrap_or(0.0)
    );
}

/// The episodes whose magnet went below the stomach's highest point, where no magnet outside the body can
/// be (the model has no body): `in 2 of 4 episodes, lowest 3.5 mm below it`, or `None`.
fn magnet_below_stomach_top(episodes: &[sim_core::rollout::EpisodeResult]) -> Option<String> {
    let below = episodes.iter().filter(|e| e.magnet_clearance_min_m < 0.0).count();
    (below > 0).then(|| format!("in {below} of {} episodes, lowest {:.1} mm below it", episodes.len(), -magnet_clearance_min(episodes) * 1e3))
}

/// The lowest [`sim_core::rollout::EpisodeResult::magnet_clearance_min_m`] of `episodes`.
fn magnet_clearance_min(episodes: &[sim_core::rollout::EpisodeResult]) -> f64 {
    episodes.iter().map(|e| e.magnet_clearance_min_m).fold(f64::INFINITY, f64::min)
}

/// What to say when the magnet went below a stomach's top: the figures rest on a magnet inside the body.
const MAGNET_BELOW_TOP_ADVICE: &str = "the model has no body: raise actuator.workspace_min's z above the stomach's top to keep it out, as configs/world_outside_body.yaml does";

/// `magscan eval --stomach-set FILE`: the same episodes on every stomach of the set; one row per
/// stomach and the mean over stomachs (each stomach weighs the same).
fn eval_stomach_set(
    a: &EvalArgs,
    set_path: &std::path::Path,
    observation: ObsSet,
    policy: &EvalPolicy,
) -> anyhow::Result<()> {
    let set = sim_core::stomach::StomachSet::load(set_path)?;
    let base = a.world.world_config()?;
    let bar = if a.json { indicatif::ProgressBar::hidden() } else { indicatif::ProgressBar::new((a.episodes * set.entries.len()) as u64) };
    let mut rows = Vec::new();
    for entry in &set.entries {
        let world = sim_core::world::WorldConfig { stomach: entry.source.to_string(), stomach_scale: entry.scale, ..base.clone() };
        let r = eval_world(a, world, observation, policy, &bar).with_context(|| format!("stomach `{}`", entry.label))?;
        rows.push((entry, r));
    }
    bar.finish_and_clear();
    let means: Vec<_> = rows.iter().map(|(_, r)| mean_coverage_at(&r.episodes)).collect();
    let keys: Vec<String> = means[0].keys().cloned().collect();
    let overall: std::collections::BTreeMap<String, f64> =
        keys.iter().map(|k| (k.clone(), means.iter().map(|m| m[k]).sum::<f64>() / means.len() as f64)).collect();
    let (steps, secs) = rows.iter().fold((0u64, 0.0f64), |(n, t), (_, r)| (n + r.steps, t + r.secs));
    let policy_name = rows[0].1.policy_name.clone();
    let planner = planner_json_for(policy, rows.iter().filter_map(|(_, r)| r.planner.as_ref()));
    let seeker = seeker_json(policy, rows.iter().filter_map(|(_, r)| r.seeker.as_ref()));
    if a.json {
        let mut out = serde_json::json!({
            "policy": policy_name,
            "stomach_set": set_path.display().to_string(),
            "stomachs": rows.iter().zip(&means).map(|((e, r), m)| serde_json::json!({
                "stomach": e.label, "scale": e.scale, "mean_coverage_at": m, "magnet_clearance_min_m": magnet_clearance_min(&r.episodes), "episodes": r.json_episodes(),
            })).collect::<Vec<_>>(),
            "mean_coverage_at": overall,
            "env_steps_per_s": steps as f64 / secs,
        });
        if let Some(p) = planner {
            out["planner"] = p;
        }
        if let Some(j) = &seeker {
            out["seeker"] = j.clone();
        }
        println!("{out}");
    } else {
        let width = rows.iter().map(|(e, _)| e.label.len()).max().unwrap_or(0).max(12);
        println!("{policy_name}, {} episodes per stomach from seed {}: coverage (%) at", a.episodes, a.seed);
        println!("{:width$}  {:>7} {:>7} {:>7}  ended early", "stomach", "60 s", "120 s", "150 s");
        let row = |label: &str, m: &std::collections::BTreeMap<String, f64>, ends: &str| {
            println!("{}", format!("{label:width$}  {:>7.2} {:>7.2} {:>7.2}  {ends}", m["60"], m["120"], m["150"]).trim_end());
        };
        for ((e, r), m) in rows.iter().zip(&means) {
            row(&e.label, m, &early_ends(&r.episodes));
        }
        row(&format!("mean of {}", rows.len()), &overall, "");
        println!("{:.0} env-steps/s", steps as f64 / secs);
        let below: Vec<String> = rows.iter().filter_map(|(e, r)| magnet_below_stomach_top(&r.episodes).map(|b| format!("{} ({b})", e.label))).collect();
        if !below.is_empty() {
            println!("magnet's centre below the stomach's highest point on {}; {MAGNET_BELOW_TOP_ADVICE}", below.join(", "));
        }
        if let Some(p) = &planner {
            print_planner_cost(p);
        }
        if let Some(j) = &seeker {
            print_seeker_share(j);
        }
    }
    Ok(())
}
