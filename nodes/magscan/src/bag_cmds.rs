//! `magscan compare` (the paper's Table II from bags) and `magscan play` (republish a bag over
//! DDS). The logic lives in `magscan_bag::{compare, play}` and the DDS publisher in
//! `recorder_node::dds`; this file is the CLI surface.

use std::path::PathBuf;

use anyhow::{bail, Context as _};
use clap::Args;
use magscan_bag::compare;

/// `magscan compare BAG_A BAG_B... [--times 60,120,150] [--json] [--plot FILE.png]`
#[derive(Args, Debug)]
pub struct CompareArgs {
    /// Bag directories (or .mcap files) to compare, labelled by their names.
    #[arg(required = true, num_args = 1..)]
    pub bags: Vec<PathBuf>,
    /// Times since the episode start (s) at which to report coverage, comma-separated [default: 60,120,150,
    /// `sim_core::episode::REPORT_TIMES_S`].
    #[arg(long)]
    pub times: Option<String>,
    /// Print JSON: {"times":[…],"bags":[{"name":…,"episodes":N,"coverage_at":{"60":mean,…},"std_at":{…},…}]}
    /// (`magscan_bag::compare::report_json`).
    #[arg(long)]
    pub json: bool,
    /// Also draw coverage against time, one curve per bag, into this PNG (never overwritten).
    #[arg(long, value_name = "FILE.png")]
    pub plot: Option<PathBuf>,
}

/// Run `magscan compare`.
pub fn compare(args: CompareArgs) -> anyhow::Result<()> {
    let times = match &args.times {
        Some(t) => compare::parse_times(t)?,
        None => sim_core::episode::REPORT_TIMES_S.map(|t| t as f64).to_vec(),
    };
    if let Some(plot) = &args.plot {
        if plot.exists() {
            bail!("{} already exists; not overwriting it", plot.display());
        }
    }
    let mut curves = Vec::new();
    for bag in &args.bags {
        curves.push(compare::bag_coverage(bag)?);
    }
    compare::dedup_names(&mut curves);
    if args.json {
        println!("{}", compare::report_json(&times, &curves));
    } else {
        print!("{}", compare::report_table(&times, &curves));
    }
    if let Some(plot) = &args.plot {
        compare::plot_png(plot, &times, &curves)?;
        if !args.json {
            println!("plot: {}", plot.display());
        }
    }
    Ok(())
}

/// `magscan play BAG [--rate F] [--delay S]`
#[derive(Args, Debug)]
pub struct PlayArgs {
    /// Bag directory (or .mcap file) to republish.
    pub bag: PathBuf,
    /// Replay speed: 2 = twice as fast as recorded.
    #[arg(long, default_value_t = 1.0)]
    pub rate: f64,
    /// Wait this long (s of wall time) after creating the publishers before the first message, so
    /// that subscribers match and miss nothing (as `ros2 bag play --delay`).
    #[arg(long, default_value_t = 0.5)]
    pub delay: f64,
}

/// Run `magscan play`: every message on its recorded topic, at the recorded timing / rate, over
/// DDS (ROS_DOMAIN_ID honoured; localhost only unless ROS_AUTOMATIC_DISCOVERY_RANGE says otherwise).
pub fn play(args: PlayArgs) -> anyhow::Result<()> {
    if !(args.delay.is_finite() && args.delay >= 0.0) {
        bail!("--delay {}: must be a finite number of seconds >= 0", args.delay);
    }
    let net = magscan_ros::NetworkConfig::from_env()?;
    let delay = std::time::Duration::from_secs_f64(args.delay);
    let stats = recorder_node::dds::play_bag(&args.bag, args.rate, delay, net, magscan_ros::stop_on_signal())
        .with_context(|| format!("playing {}", args.bag.display()))?;
    eprintln!("played {} messages (latest {:.1} ms behind schedule)", stats.published, stats.max_late.as_secs_f64() * 1e3);
    Ok(())
}
