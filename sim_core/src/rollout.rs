//! Running a policy through whole capsule episodes: coverage at given times, the per-step trace, and
//! the summary `magscan eval` prints; reading a trace back and replaying its coverage
//! ([`parse_trace`], [`replay_coverage`], for `magscan render --trace`).

use crate::baselines::Policy;
use crate::env::{CapsuleEnv, Environment};
pub use crate::episode::REPORT_TIMES_S;
use crate::episode::EndReason;
use crate::planner::{Planner, PolicySearch};
use crate::seeker::Seeker;
use serde::Serialize;
use std::collections::BTreeMap;

/// One control step of an episode, as the `--trace` CSV writes it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TraceRow {
    /// Simulated time after the step, s.
    pub t: f64,
    /// Optical centre, m.
    pub cam: [f64; 3],
    /// Optical-frame orientation x, y, z, w (+z = optical axis).
    pub cam_q: [f64; 4],
    /// Capsule centre, m.
    pub capsule: [f64; 3],
    /// EPM position, m.
    pub magnet: [f64; 3],
    /// Coverage, percent.
    pub coverage: f64,
    /// Reward of the step.
    pub reward: f64,
}

/// The trace CSV header (docs/ARCHITECTURE.md's CLI contract).
pub const TRACE_HEADER: &str = "t,cam_x,cam_y,cam_z,cam_qx,cam_qy,cam_qz,cam_qw,capsule_x,capsule_y,capsule_z,magnet_x,magnet_y,magnet_z,coverage,reward";

/// Why a trace CSV line is not a [`TraceRow`].
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum TraceRowError {
    /// Not 16 comma-separated fields.
    #[error("{0} fields, not 16")]
    Fields(usize),
    /// A field that is not a number.
    #[error("{name} = {value:?} is not a number")]
    NotANumber {
        /// The column (from [`TRACE_HEADER`]).
        name: &'static str,
        /// The field's text.
        value: String,
    },
}

/// Why a trace could not be read or replayed ([`parse_trace`], [`replay_coverage`]).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum TraceError {
    /// The first line is not [`TRACE_HEADER`].
    #[error("line 1 is not the trace header {:?} (a `magscan eval --trace` CSV)", TRACE_HEADER)]
    Header,
    /// A row that does not parse.
    #[error("line {line}: {error}")]
    Line {
        /// Line number (1 = the header).
        line: usize,
        /// What is wrong (not the `source`: the message already includes it).
        error: TraceRowError,
    },
    /// Only the header.
    #[error("no rows after the header")]
    NoRows,
    /// The replay's coverage differs from the trace's.
    #[error("row {row} (t = {t} s): the replay gives {replay:.4} % where the trace says {trace:.4} %; give the traced run's world options and seed")]
    Mismatch {
        /// Row number (1 = the first after the header).
        row: usize,
        /// The row's time, s.
        t: f64,
        /// The replay's coverage, percent.
        replay: f64,
        /// The trace's coverage, percent.
        trace: f64,
    },
}

impl TraceRow {
    /// Parses a line written by [`TraceRow::csv`]: the same values, bit for bit.
    pub fn from_csv(line: &str) -> Result<TraceRow, TraceRowError> {
        let fields: Vec<&str> = line.trim_end_matches('\r').split(',').collect();
        if fields.len() != 16 {
            return Err(TraceRowError::Fields(fields.len()));
        }
        let mut v = [0.0f64; 16];
        for (x, (s, name)) in v.iter_mut().zip(fields.iter().zip(TRACE_HEADER.split(','))) {
            *x = s.trim().parse().map_err(|_| TraceRowError::NotANumber { name, value: s.to_string() })?;
        }
        Ok(TraceRow {
            t: v[0],
            cam: [v[1], v[2], v[3]],
            cam_q: [v[4], v[5], v[6], v[7]],
            capsule: [v[8], v[9], v[10]],
            magnet: [v[11], v[12], v[13]],
            coverage: v[14],
            reward: v[15],
        })
    }

    /// The row as CSV (full precision, so a run can be re-checked exactly).
    pub fn csv(&self) -> String {
        let v: Vec<String> = std::iter::once(self.t)
            .chain(self.cam)
            .chain(self.cam_q)
            .chain(self.capsule)
            .chain(self.magnet)
            .chain([self.coverage, self.reward])
            .map(|x| format!("{x}"))
            .collect();
        v.join(",")
    }
}

/// Result of one episode.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct EpisodeResult {
    /// Coverage (percent) at each report time; an episode that ended earlier keeps its final coverage.
    pub coverage_at: BTreeMap<String, f64>,
    /// Coverage at the end, percent.
    pub final_coverage: f64,
    /// Control steps run.
    pub steps: u64,
    /// Why it ended.
    pub reason: EndReason,
    /// Sum of rewards.
    pub total_reward: f64,
    /// Physics substeps undone in the episode because the capsule's centre would have crossed the wall
    /// ([`crate::world::World::wall_recoveries`]).
    pub wall_recoveries: u64,
    /// Control steps in the episode in which every substep was undone ([`crate::world::World::frozen_steps`]).
    pub frozen_steps: u64,
    /// Times the capsule was pushed out of the wall in the episode ([`crate::world::World::wall_pushes`]).
    pub wall_pushes: u64,
    /// The magnet's centre's lowest height above the stomach's highest point after any of the episode's control
    /// steps, m (negative: below it). The model has no body, so nothing but the workspace floor keeps the magnet
    /// out of the abdomen: this says how close to the stomach a real magnet would have had to be.
    pub magnet_clearance_min_m: f64,
}

/// Runs one episode of `policy` from `seed`; calls `on_step` with every step's trace row.
pub fn run_episode(env: &mut CapsuleEnv, policy: &mut dyn Policy, seed: u64, on_step: impl FnMut(&TraceRow)) -> EpisodeResult {
    let obs = env.reset(seed);
    policy.reset(seed);
    run_from(env, obs, |_, obs| policy.act(obs), on_step)
}

/// Runs one episode of the [`Planner`] from `seed`: the same loop as [`run_episode`], but the planner
/// gets the environment itself (it is privileged: it sees the true world).
pub fn run_planned_episode(env: &mut CapsuleEnv, planner: &mut Planner, seed: u64, on_step: impl FnMut(&TraceRow)) -> EpisodeResult {
    let obs = env.reset(seed);
    planner.reset();
    run_from(env, obs, |env, _| planner.act(env), on_step)
}

/// Runs one episode of the [`Seeker`] (alone or as a policy's stall fallback) from `seed`.
pub fn run_seeker_episode(env: &mut CapsuleEnv, seeker: &mut Seeker, seed: u64, on_step: impl FnMut(&TraceRow)) -> EpisodeResult {
    let obs = env.reset(seed);
    seeker.reset(seed);
    run_from(env, obs, |env, obs| seeker.act(env, obs), on_step)
}

/// Runs one episode of the [`PolicySearch`] from `seed`.
pub fn run_search_episode(env: &mut CapsuleEnv, search: &mut PolicySearch, seed: u64, on_step: impl FnMut(&TraceRow)) -> EpisodeResult {
    let obs = env.reset(seed);
    search.reset(seed);
    run_from(env, obs, |env, _| search.act(env), on_step)
}

/// Steps `env` from observation `obs` with the actions of `act` (given the environment and the
/// observation) until the episode ends.
fn run_from(env: &mut CapsuleEnv, mut obs: Vec<f32>, mut act: impl FnMut(&CapsuleEnv, &[f32]) -> Vec<f32>, mut on_step: impl FnMut(&TraceRow)) -> EpisodeResult {
    let mut total_reward = 0.0;
    let w = env.world();
    let (recoveries_before, frozen_before, pushes_before) = (w.wall_recoveries(), w.frozen_steps(), w.wall_pushes());
    let stomach_top_z = w.mesh().bounds().1.z;
    let mut magnet_clearance_min_m = f64::INFINITY;
    loop {
        let action = act(env, &obs);
        let step = env.step(&action);
        total_reward += step.reward as f64;
        let w = env.world();
        let state = w.capsule_state();
        let (cam, q) = state.camera_pose();
        let qq = q.quaternion();
        let m = w.magnet_position();
        magnet_clearance_min_m = magnet_clearance_min_m.min(m.z - stomach_top_z);
        let row = TraceRow {
            t: step.info.time_s,
            cam: [cam.x, cam.y, cam.z],
            cam_q: [qq.i, qq.j, qq.k, qq.w],
            capsule: [state.position.x, state.position.y, state.position.z],
            magnet: [m.x, m.y, m.z],
            coverage: step.info.coverage_pct,
            reward: step.reward as f64,
        };
        on_step(&row);
        obs = step.obs;
        if let Some(reason) = step.info.reason {
            let final_coverage = step.info.coverage_pct;
            let coverage_at = env.episode().report_coverage().finished_map(final_coverage);
            let (wall_recoveries, wall_pushes) = (w.wall_recoveries() - recoveries_before, w.wall_pushes() - pushes_before);
            let frozen_steps = w.frozen_steps() - frozen_before;
            return EpisodeResult { coverage_at, final_coverage, steps: w.steps(), reason, total_reward, wall_recoveries, frozen_steps, wall_pushes, magnet_clearance_min_m };
        }
    }
}

/// Reads a trace CSV (`magscan eval --trace`): the first line must be [`TRACE_HEADER`]; errors name
/// the line.
pub fn parse_trace(text: &str) -> Result<Vec<TraceRow>, TraceError> {
    let mut lines = text.lines();
    let header = lines.next().unwrap_or_default().trim_end_matches('\r');
    if header != TRACE_HEADER {
        return Err(TraceError::Header);
    }
    let rows: Vec<TraceRow> = lines
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, l)| TraceRow::from_csv(l).map_err(|error| TraceError::Line { line: i + 2, error }))
        .collect::<Result<_, _>>()?;
    if rows.is_empty() {
        return Err(TraceError::NoRows);
    }
    Ok(rows)
}

/// The coverage a traced episode reached, recomputed from its camera poses: `world` is reset with the
/// episode's `seed` (the start pose, which the trace does not hold: its rows follow the steps), then
/// each row's optical centre and axis are observed in order, as the episode's steps did. `world` is
/// left at the episode's start. Fails on the first row whose coverage column the replay does not
/// reproduce exactly (another stomach, camera, world config or seed than the traced run's).
pub fn replay_coverage(world: &mut crate::world::World, seed: u64, rows: &[TraceRow]) -> Result<crate::coverage::Coverage, TraceError> {
    world.reset(seed);
    let mut coverage = world.coverage().clone();
    for (i, row) in rows.iter().enumerate() {
        let [x, y, z, w] = row.cam_q;
        let q = nalgebra::UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(w, x, y, z));
        let c = crate::Vec3::from(row.cam);
        // As `CapsuleState::camera_axis`: the optical frame has the capsule's orientation.
        coverage.observe(&c, &(q * crate::Vec3::z()));
        if coverage.percent() != row.coverage {
            return Err(TraceError::Mismatch { row: i + 1, t: row.t, replay: coverage.percent(), trace: row.coverage });
        }
    }
    Ok(coverage)
}

/// Mean coverage at each report time over episodes.
pub fn mean_coverage_at(episodes: &[EpisodeResult]) -> BTreeMap<String, f64> {
    REPORT_TIMES_S
        .iter()
        .map(|t| {
            let k = t.to_string();
            let mean = episodes.iter().map(|e| e.coverage_at[&k]).sum::<f64>() / episodes.len().max(1) as f64;
            (k, mean)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::env::EnvConfig;

    /// A trace written by `TraceRow::csv` reads back bit for bit, and replaying it through a fresh world
    /// with the episode's seed gives the episode's coverage exactly; another seed or a bad header is refused.
    #[test]
    fn a_trace_reads_back_and_replays_to_the_episodes_coverage() {
        let mut env = CapsuleEnv::new(EnvConfig { max_steps: 40, ..EnvConfig::default() }).unwrap();
        let mut policy = crate::baselines::lawnmower_for(&env);
        let mut text = format!("{TRACE_HEADER}\n");
        let mut rows = Vec::new();
        let result = run_episode(&mut env, &mut policy, 3, |row| {
            text += &format!("{}\n", row.csv());
            rows.push(row.clone());
        });
        assert_eq!(result.steps, 40);
        assert_eq!(parse_trace(&text).unwrap(), rows);
        let mut world = crate::world::World::new(&env.config().world).unwrap();
        let replayed = replay_coverage(&mut world, 3, &rows).unwrap();
        assert_eq!(replayed.seen(), env.world().coverage().seen());
        assert_eq!(replayed.seen_count(), env.world().coverage().seen_count());
        let other_camera = crate::world::WorldConfig { camera: crate::camera::CameraPreset::Pillcam, ..env.config().world.clone() };
        let mut other = crate::world::World::new(&other_camera).unwrap();
        assert!(replay_coverage(&mut other, 3, &rows).err().expect("another world does not replay").to_string().contains("row 1"));
        assert!(parse_trace(&text.replacen("cam_x", "camx", 1)).unwrap_err().to_string().contains("line 1"));
        assert!(parse_trace(&format!("{TRACE_HEADER}\n1,2,3\n")).unwrap_err().to_string().contains("line 2"));
    }
}
