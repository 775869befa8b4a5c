//! `magscan`: the command line (see docs/ARCHITECTURE.md's CLI contract).

use clap::{Parser, Subcommand};

mod bag_cmds;
mod facts_cmds;
mod learn_cmds;
mod render_cmds;
mod world_cmds;

#[derive(Parser)]
#[command(name = "magscan", version, about = "Magnetic capsule endoscope coverage: world, learning, bags")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Build the stomach mesh in use and export it.
    Stomach(world_cmds::StomachArgs),
    /// Print the EPM field, force and torque on the capsule magnet.
    Field(world_cmds::FieldArgs),
    /// Evaluate a policy (checkpoint, random, lawnmower) on the capsule task or Pendulum.
    Eval(world_cmds::EvalArgs),
    /// Train PPO or SAC on the capsule task or Pendulum (progress bar, CSV + PNG, checkpoints).
    Train(learn_cmds::TrainArgs),
    /// Imitate the privileged planner (DAgger): a PPO-shaped policy from the planner's actions on the
    /// states the policy itself reaches; or, with --teacher search, expert iteration on a trained policy.
    Imitate(learn_cmds::ImitateArgs),
    /// The learning-rate study: one run per rate, overlay PNGs, PPO-vs-SAC comparison.
    Sweep(learn_cmds::SweepArgs),
    /// Learning curves of several runs, by environment steps and by wall time (PNGs).
    Curves(learn_cmds::CurvesArgs),
    /// Coverage at given times from bags (the paper's Table II), as a table or JSON, and a PNG.
    Compare(bag_cmds::CompareArgs),
    /// A picture of a scan from a bag or an eval trace: the stomach from two or three views, seen and
    /// unseen vertices, the capsule's and the magnet's paths (PNG).
    Render(render_cmds::RenderArgs),
    /// Republish a bag over DDS at its recorded timing (x rate).
    Play(bag_cmds::PlayArgs),
    /// Time the learner's arithmetic on one core: one SAC update and one PPO minibatch (FLOPs, ms,
    /// GFLOP/s against this CPU's peak) and one inference.
    Bench(learn_cmds::BenchArgs),
    /// The project's public facts (control step, actuator limits, stomach size, report times, test
    /// DDS domains), read from their Rust homes; `--json` for scripts and the Python tests.
    Facts(facts_cmds::FactsArgs),
}

fn main() {
    // A reader that closes early (`magscan facts | head -1`) ends the process quietly, as any Unix tool,
    // instead of a panic in println!: Rust's runtime ignores SIGPIPE. magscan opens no TCP socket (DDS is
    // UDP), so the default action ends it for nothing else.
    #[cfg(unix)]
    // SAFETY: setting a signal's disposition to its default before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Stomach(a) => world_cmds::stomach(a),
        Command::Field(a) => world_cmds::field(a),
        Command::Eval(a) => world_cmds::eval(a),
        Command::Train(a) => learn_cmds::train(a),
        Command::Imitate(a) => learn_cmds::imitate(a),
        Command::Curves(a) => learn_cmds::curves(a),
        Command::Sweep(a) => learn_cmds::sweep(a),
        Command::Compare(a) => bag_cmds::compare(a),
        Command::Render(a) => render_cmds::render(a),
        Command::Play(a) => bag_cmds::play(a),
        Command::Bench(a) => learn_cmds::bench(a),
        Command::Facts(a) => facts_cmds::facts_cmd(a),
    };
    if let Err(e) = result {
        // One line naming the problem, never a panic.
        eprintln!("magscan: error: {e:#}");
        std::process::exit(1);
    }
}
