//! `magscan render`: a picture of a scan, from a bag or from a `magscan eval --trace` CSV. The bag
//! reading and the drawing live in `magscan_bag::render`, the trace replay in
//! `sim_core::rollout::{parse_trace, replay_coverage}`; this file is the CLI surface.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context as _};
use clap::Args;
use magscan_bag::render::{self, Scene};

use crate::world_cmds::WorldArgs;

/// `magscan render (BAG | --trace FILE.csv [world options] [--seed N]) --out FILE.png [--views top,side,front]`
#[derive(Args, Debug)]
pub struct RenderArgs {
    /// Bag directory (or .mcap file): its first episode's last /coverage/map, /capsule/odom and /magnet/pose.
    #[arg(required_unless_present = "trace", conflicts_with = "trace")]
    pub bag: Option<PathBuf>,
    /// A `magscan eval --trace` CSV instead of a bag: the seen state is recomputed by replaying its camera
    /// poses in the world the options below select (those of the traced run).
    #[arg(long, value_name = "FILE.csv")]
    pub trace: Option<PathBuf>,
    /// With --trace: the traced episode's seed (`magscan eval --seed`, default 0), for its start pose.
    #[arg(long, requires = "trace")]
    pub seed: Option<u64>,
    /// The PNG to write (never overwritten).
    #[arg(long, value_name = "FILE.png")]
    pub out: PathBuf,
    /// Views side by side, two or three of top (x-y), side (y-z), front (x-z).
    #[arg(long, default_value = render::DEFAULT_VIEWS)]
    pub views: String,
    #[command(flatten)]
    pub world: WorldArgs,
}

/// Run `magscan render`.
pub fn render(args: RenderArgs) -> anyhow::Result<()> {
    let views = render::parse_views(&args.views)?;
    render::check_out(&args.out)?;
    let scene = match (&args.bag, &args.trace) {
        (Some(bag), None) => {
            let w = &args.world;
            if w.stomach.is_some() || w.stomach_scale.is_some() || w.camera.is_some() || w.world_config.is_some() {
                bail!("--stomach, --stomach-scale, --camera and --world-config go with --trace (a bag carries its own stomach and coverage)");
            }
            render::scene_from_bag(bag)?
        }
        (None, Some(trace)) => scene_from_trace(trace, &args.world, args.seed.unwrap_or(0))?,
        _ => bail!("give a bag or --trace FILE.csv"),
    };
    render::write_png(&args.out, &scene, &views)?;
    let names: Vec<&str> = views.iter().map(|v| v.name()).collect();
    println!(
        "{}: {} of {} vertices seen ({:.2} %) at {:.1} s, capsule path {} points, magnet path {} points, views {}",
        args.out.display(),
        scene.seen_count(),
        scene.vertices.len(),
        scene.coverage_pct(),
        scene.time_s,
        scene.capsule.len(),
        scene.magnet.len(),
        names.join(",")
    );
    Ok(())
}

/// The scene of a trace: the world of `world`, the seen state replayed from the rows' camera poses,
/// the paths from the episode's start pose and the rows' capsule and magnet columns.
pub fn scene_from_trace(path: &Path, world: &WorldArgs, seed: u64) -> anyhow::Result<Scene> {
    let text = std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    let rows = sim_core::rollout::parse_trace(&text).with_context(|| path.display().to_string())?;
    let mut world = sim_core::world::World::new(&world.world_config()?)?;
    let coverage = sim_core::rollout::replay_coverage(&mut world, seed, &rows).with_context(|| path.display().to_string())?;
    let arr = |v: sim_core::Vec3| [v.x, v.y, v.z];
    let capsule = std::iter::once(arr(world.capsule_state().position)).chain(rows.iter().map(|r| r.capsule)).collect();
    let magnet = std::iter::once(arr(world.magnet_position())).chain(rows.iter().map(|r| r.magnet)).collect();
    let name = path.file_stem().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| path.display().to_string());
    Ok(Scene {
        name,
        vertices: world.mesh().vertices.iter().map(|v| arr(*v)).collect(),
        seen: coverage.seen().to_vec(),
        time_s: rows.last().map_or(0.0, |r| r.t),
        capsule,
        magnet,
    })
}
