//! `magscan train` and `magscan sweep` (argument parsing only; the logic is in
//! `magscan_policy::commands`; `magscan eval --env pendulum` calls
//! `magscan_policy::commands::eval_pendulum`).

use std::path::PathBuf;

use anyhow::bail;
use clap::{Args, ValueEnum};
use magscan_policy::commands::{self, EnvSpec};
use sim_core::env::{EnvConfig, ObsSet};

use crate::world_cmds::WorldArgs;

/// Environment to learn on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum LearnEnv {
    /// The capsule coverage task.
    Capsule,
    /// Gymnasium's Pendulum-v1 (validation).
    Pendulum,
}

/// Builds the environment spec: the capsule world from the world options and observation set.
fn env_spec(env: LearnEnv, world: &WorldArgs, observation: &str) -> anyhow::Result<EnvSpec> {
    Ok(match env {
        LearnEnv::Pendulum => EnvSpec::Pendulum,
        LearnEnv::Capsule => {
            let observation: ObsSet = observation.parse()?;
            EnvSpec::Capsule(EnvConfig { world: world.world_config()?, observation, ..EnvConfig::default() })
        }
    })
}

/// Learning algorithm.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Algo {
    /// Proximal policy optimisation.
    Ppo,
    /// Soft actor-critic.
    Sac,
}

/// `magscan train`.
#[derive(Args, Debug)]
pub struct TrainArgs {
    /// Environment.
    #[arg(long, value_enum, default_value = "capsule")]
    pub env: LearnEnv,
    /// Trainer config (ML-Agents YAML shape), e.g. configs/ppo.yaml.
    #[arg(long)]
    pub config: PathBuf,
    /// Output directory (progress.csv, curves/, checkpoint.safetensors, policy.safetensors).
    #[arg(long)]
    pub out: PathBuf,
    /// Continue from this checkpoint (a run's checkpoint.safetensors continues exactly).
    #[arg(long)]
    pub resume: Option<PathBuf>,
    /// Start a new run from this policy's networks and observation normalisation (fine-tuning, e.g. the
    /// shipped generalist on your own stomachs): step 0, a fresh optimizer, the config's seeds and
    /// schedules. The policy must have the config's algorithm, network_settings and observation set.
    #[arg(long, conflicts_with = "resume")]
    pub init_from: Option<PathBuf>,
    /// Override the config's max_steps (e.g. to extend a finished run with --resume).
    #[arg(long)]
    pub max_steps: Option<u64>,
    /// Observation set for the capsule task: paper, extended, relative or frontier (sim_core::env::ObsSet).
    #[arg(long, default_value = "paper")]
    pub observation: String,
    #[command(flatten)]
    pub compute: ComputeArgs,
    #[command(flatten)]
    world: WorldArgs,
}

/// The network arithmetic's thread count, for `magscan train` and `magscan sweep`.
#[derive(Args, Debug)]
pub struct ComputeArgs {
    /// Threads for network arithmetic (the same bits on any count). 2 pays for SAC with
    /// `concurrent_actor_update: true` (its critic and actor steps run side by side); otherwise 1 is as
    /// fast and leaves the other core to the environments.
    #[arg(long, default_value_t = 1)]
    pub compute_threads: usize,
}

/// `magscan curves`.
#[derive(Args, Debug)]
pub struct CurvesArgs {
    /// A run to draw, `LABEL=DIR` (DIR holds progress.csv and training.txt); repeat for several.
    #[arg(long = "run", required = true)]
    pub runs: Vec<String>,
    /// Output directory for the PNGs.
    #[arg(long)]
    pub out: PathBuf,
    /// progress.csv columns to draw.
    #[arg(long, value_delimiter = ',', default_value = "coverage_150,cumulative_reward,episode_length,value_mean,entropy_coef")]
    pub columns: Vec<String>,
}

/// Runs `magscan curves`: overlays of several runs against environment steps and wall time.
pub fn curves(a: CurvesArgs) -> anyhow::Result<()> {
    let runs = a
        .runs
        .iter()
        .map(|r| match r.split_once('=') {
            Some((label, dir)) if !label.is_empty() && !dir.is_empty() => Ok((label.to_string(), PathBuf::from(dir))),
            _ => bail!("--run `{r}`: expected LABEL=DIR"),
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    for (_, dir) in &runs {
        let csv = dir.join(magscan_policy::trainer::CSV_FILE);
        if !csv.exists() {
            bail!("{} does not exist", csv.display());
        }
    }
    let columns: Vec<&str> = a.columns.iter().map(String::as_str).collect();
    magscan_policy::plots::plot_runs_by_steps_and_wall(&runs, &columns, &a.out)?;
    println!("wrote {} PNGs to {}", 2 * columns.len(), a.out.display());
    Ok(())
}

/// `magscan sweep`.
#[derive(Args, Debug)]
pub struct SweepArgs {
    /// Algorithm.
    #[arg(long, value_enum)]
    pub algo: Algo,
    /// Learning rates, comma separated (paper: SAC 1e-3,5e-4,1e-4,5e-5; PPO 5e-3,1e-3,5e-4,1e-4).
    #[arg(long, value_delimiter = ',', required = true)]
    pub lr: Vec<f64>,
    /// Output directory (one run per rate, overlay PNGs, ppo_vs_sac.png when both algorithms ran).
    #[arg(long)]
    pub out: PathBuf,
    /// Override max_steps of the config.
    #[arg(long)]
    pub max_steps: Option<u64>,
    /// Environment.
    #[arg(long, value_enum, default_value = "capsule")]
    pub env: LearnEnv,
    /// Config (default configs/{algo}.yaml, or configs/pendulum_{algo}.yaml for --env pendulum).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Observation set for the capsule task: paper, extended, relative or frontier (sim_core::env::ObsSet).
    #[arg(long, default_value = "paper")]
    pub observation: String,
    #[command(flatten)]
    pub compute: ComputeArgs,
    #[command(flatten)]
    world: WorldArgs,
}

fn command_line() -> String {
    std::env::args().collect::<Vec<_>>().join(" ")
}

/// Runs `magscan train`.
pub fn train(a: TrainArgs) -> anyhow::Result<()> {
    let spec = env_spec(a.env, &a.world, &a.observation)?;
    magscan_policy::set_compute_threads(a.compute.compute_threads)?;
    let s = commands::train_command(&spec, &a.config, &a.out, a.resume.as_deref(), a.init_from.as_deref(), a.max_steps, &command_line())?;
    eprintln!("{} (in {})", s.line(), a.out.display());
    Ok(())
}

/// `magscan imitate`.
#[derive(Args, Debug)]
pub struct ImitateArgs {
    /// A PPO config: its network_settings shape the student, its env_settings give the stomachs (in turn,
    /// one per episode), the reward and the seed.
    #[arg(long)]
    pub config: PathBuf,
    /// Output directory (policy.safetensors after every round, progress.csv, config.yaml, command.txt,
    /// world.yaml); refused when it already holds a run.
    #[arg(long)]
    pub out: PathBuf,
    /// Rounds: the planner drives the first, the student the others.
    #[arg(long, default_value_t = 6)]
    pub rounds: usize,
    /// Episodes recorded per round.
    #[arg(long, default_value_t = 12)]
    pub episodes_per_round: usize,
    /// Observation set of the student: paper, extended, relative or frontier (sim_core::env::ObsSet).
    #[arg(long, default_value = "relative")]
    pub observation: String,
    /// What the student learns: `mse` (the planner's action, written as a PPO policy) or `classes` (which of
    /// 16 full-speed headings, by cross-entropy; a dagger_classes policy).
    #[arg(long, default_value = "mse")]
    pub student: String,
    /// Who teaches: `planner` (DAgger on the privileged planner) or `search` (expert iteration: the search on
    /// the student's own samples drives every round and its actions are the labels; needs --from).
    #[arg(long, default_value = "planner")]
    pub teacher: String,
    /// The trained PPO policy expert iteration starts from (--teacher search).
    #[arg(long)]
    pub from: Option<PathBuf>,
    /// Samples of the student the search rolls forward at each replanning (--teacher search).
    #[arg(long, default_value_t = magscan_policy::imitation::SEARCH_PROPOSALS)]
    pub proposal_count: usize,
    #[command(flatten)]
    world: WorldArgs,
}

/// Runs `magscan imitate`.
pub fn imitate(a: ImitateArgs) -> anyhow::Result<()> {
    let spec = env_spec(LearnEnv::Capsule, &a.world, &a.observation)?;
    let EnvSpec::Capsule(env) = &spec else { unreachable!("a capsule spec") };
    let behavior = magscan_policy::config::load_config(&a.config)?;
    if behavior.trainer.name() != "ppo" {
        bail!("{}: imitation writes a PPO policy, so it takes a PPO config (this one is {})", a.config.display(), behavior.trainer.name());
    }
    let head = a.student.parse()?;
    use magscan_policy::imitation::Teacher;
    let teacher = match (a.teacher.as_str(), &a.from) {
        ("planner", None) => Teacher::Planner,
        ("planner", Some(_)) => bail!("--from is the policy expert iteration starts from; it takes --teacher search"),
        ("search", Some(from)) => Teacher::Search { from: from.clone(), proposals: a.proposal_count },
        ("search", None) => bail!("--teacher search starts from a trained PPO policy: give it --from POLICY"),
        (other, _) => bail!("unknown teacher `{other}` (planner or search)"),
    };
    let opts = magscan_policy::imitation::ImitationOptions { rounds: a.rounds, episodes_per_round: a.episodes_per_round, out: a.out.clone(), head, teacher };
    opts.check()?;
    opts.starting_policy(env)?;
    if a.out.join("progress.csv").exists() {
        bail!("{} already holds a run; choose another --out", a.out.display());
    }
    let text = std::fs::read_to_string(&a.config).map_err(|e| anyhow::anyhow!("cannot read {}: {e}", a.config.display()))?;
    commands::write_run_record(&a.out, false, &text, &command_line(), &spec)?;
    let start = std::time::Instant::now();
    let rounds = magscan_policy::imitation::imitate(env, &behavior, &opts)?;
    let pairs = rounds.last().map_or(0, |r| r.pairs);
    let line = format!("{} rounds, {pairs} pairs in {:.1} s; policy {}", rounds.len(), start.elapsed().as_secs_f64(), magscan_policy::imitation::policy_path(&a.out).display());
    std::fs::write(a.out.join("training.txt"), format!("{line}\n"))?;
    eprintln!("{line}");
    Ok(())
}

/// Runs `magscan sweep`.
pub fn sweep(a: SweepArgs) -> anyhow::Result<()> {
    let algo = match a.algo {
        Algo::Ppo => "ppo",
        Algo::Sac => "sac",
    };
    let config = a.config.unwrap_or_else(|| match a.env {
        LearnEnv::Capsule => PathBuf::from(format!("configs/{algo}.yaml")),
        LearnEnv::Pendulum => PathBuf::from(format!("configs/pendulum_{algo}.yaml")),
    });
    let behavior = magscan_policy::config::load_config(&config)?;
    if behavior.trainer.name() != algo {
        bail!("{} is a {} config, --algo asks for {algo}", config.display(), behavior.trainer.name());
    }
    let spec = env_spec(a.env, &a.world, &a.observation)?;
    magscan_policy::set_compute_threads(a.compute.compute_threads)?;
    let results = commands::sweep_command(&spec, &behavior, &a.lr, &a.out, a.max_steps, &command_line())?;
    for (lr, s) in results {
        println!("{algo} lr {lr:e}: {} steps, {:.0} env-steps/s, last mean return {:?}", s.steps, s.steps_per_s, s.last_mean_return);
    }
    Ok(())
}

/// `magscan bench`.
#[derive(Args, Debug)]
pub struct BenchArgs {
    /// Timed repetitions of each (the median is printed).
    #[arg(long, default_value_t = 50)]
    pub reps: usize,
    /// Observation length (13: the paper's).
    #[arg(long, default_value_t = 13)]
    pub obs_dim: usize,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// Runs `magscan bench`: the Table I networks (2 × 128, batch 512) for ReLU and Swish.
pub fn bench(a: BenchArgs) -> anyhow::Result<()> {
    if a.reps == 0 || a.obs_dim == 0 {
        bail!("--reps and --obs-dim must be positive");
    }
    let peak = magscan_policy::cpu::peak_flops_per_core();
    let rows: Vec<_> = ["relu", "swish"].iter().map(|act| commands::bench(a.obs_dim, 2, a.reps, act)).collect();
    if a.json {
        let v: Vec<serde_json::Value> = rows
            .iter()
            .map(|r| serde_json::json!({
                "activation": r.activation, "sac_update_ms": r.sac_update_ms, "sac_update_flops": r.sac_update_flops,
                "sac_update_concurrent_2_threads_ms": r.sac_update_concurrent_2_threads_ms,
                "sac_update_fused_ms": r.sac_update_fused_ms,
                "ppo_minibatch_ms": r.ppo_minibatch_ms, "ppo_minibatch_flops": r.ppo_minibatch_flops,
                "ppo_minibatch_fused_ms": r.ppo_minibatch_fused_ms,
                "ppo_pendulum_minibatch_ms": r.ppo_pendulum_minibatch_ms, "ppo_pendulum_minibatch_flops": r.ppo_pendulum_minibatch_flops,
                "inference_us": r.inference_us, "peak_flops_per_core": peak, "cpu": magscan_policy::cpu::describe(),
            }))
            .collect();
        println!("{}", serde_json::to_string(&v)?);
        return Ok(());
    }
    println!("{}", magscan_policy::cpu::describe());
    match peak {
        Some(p) => println!("peak of one core: {:.1} GFLOP/s (f32 FMA lanes x 2 x clock)", p / 1e9),
        None => println!("peak of one core: unknown"),
    }
    println!("{:<8} {:<30} {:>10} {:>9} {:>9} {:>8}", "hidden", "work (batch 512, 2 x 128)", "MFLOP", "ms", "GFLOP/s", "of peak");
    let print = |activation: &str, name: &str, flops: f64, ms: f64, cores: f64| {
        let rate = flops / (ms * 1e-3);
        // Two threads are held to the peak of two cores.
        let of_peak = peak.map(|p| format!("{:.0} %", 100.0 * rate / (p * cores))).unwrap_or_else(|| "-".into());
        println!("{:<8} {:<30} {:>10.1} {:>9.3} {:>9.1} {:>8}", activation, name, flops / 1e6, ms, rate / 1e9, of_peak);
    };
    for r in &rows {
        for (name, flops, ms, cores) in [
            ("SAC update", r.sac_update_flops, r.sac_update_ms, 1.0),
            ("SAC update, concurrent, 2 thr", r.sac_update_flops, r.sac_update_concurrent_2_threads_ms, 2.0),
            ("SAC update, fused learner", r.sac_update_flops, r.sac_update_fused_ms[0], 1.0),
            ("the same, concurrent, 2 thr", r.sac_update_flops, r.sac_update_fused_ms[1], 2.0),
            ("PPO minibatch", r.ppo_minibatch_flops, r.ppo_minibatch_ms, 1.0),
            ("PPO minibatch, fused learner", r.ppo_minibatch_flops, r.ppo_minibatch_fused_ms, 1.0),
        ] {
            print(&r.activation, name, flops, ms, cores);
        }
        println!("{:<8} {:<30} {:>10} {:>9.2} (µs per deterministic action, plain Rust)", r.activation, "inference", "", r.inference_us);
    }
    // SB3's Pendulum PPO networks (batch 64, 2 x 64 tanh; configs/pendulum_ppo{,_fused}.yaml).
    let r = &rows[0];
    print("tanh", "Pendulum PPO mb (64, 2 x 64)", r.ppo_pendulum_minibatch_flops, r.ppo_pendulum_minibatch_ms[0], 1.0);
    print("tanh", "the same, fused learner", r.ppo_pendulum_minibatch_flops, r.ppo_pendulum_minibatch_ms[1], 1.0);
    Ok(())
}
