//! The RL environment API shared by the capsule task and any other task (e.g. Pendulum in the trainer).

pub use crate::episode::EndReason;

/// What one `step` returns (gymnasium's 5-tuple).
#[derive(Clone, Debug, PartialEq)]
pub struct Step {
    /// Observation after the step.
    pub obs: Vec<f32>,
    /// Reward for the step.
    pub reward: f32,
    /// The episode ended by a terminal condition (out of bounds, goal).
    pub terminated: bool,
    /// The episode ended by the time limit.
    pub truncated: bool,
    /// Task-specific diagnostics.
    pub info: StepInfo,
}

/// Diagnostics of one step.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StepInfo {
    /// Simulated time since reset, s.
    pub time_s: f64,
    /// Coverage so far, percent (0 for tasks without coverage).
    pub coverage_pct: f64,
    /// Why the episode ended, if it did.
    pub reason: Option<EndReason>,
}

/// A reinforcement-learning environment with continuous actions in [-1, 1]^action_dim.
pub trait Environment: Send {
    /// Length of the observation vector.
    fn obs_dim(&self) -> usize;
    /// Length of the action vector.
    fn action_dim(&self) -> usize;
    /// Starts a new episode; the same seed gives a bit-identical trajectory.
    fn reset(&mut self, seed: u64) -> Vec<f32>;
    /// Applies one action (each component in [-1, 1]; out-of-range values are clamped, NaN is rejected
    /// by the caller) for one control step.
    fn step(&mut self, action: &[f32]) -> Step;
}

/// One environment's result inside a batched step. When the episode ended, `step.obs` is the first
/// observation of the next episode (auto-reset) and `final_obs` the last observation of the old one.
#[derive(Clone, Debug)]
pub struct BatchedStep {
    /// The step (with `obs` already from the next episode when it ended).
    pub step: Step,
    /// Last observation of the episode that just ended (for bootstrapping a truncated episode).
    pub final_obs: Option<Vec<f32>>,
}

/// Why a [`VecEnv`] refused a share, counts or a replay.
#[derive(Debug, thiserror::Error)]
pub enum EnvError {
    /// The share does not fit the set.
    #[error("environments {first}..{end} do not fit a set of {total}")]
    Share {
        /// First environment of the share.
        first: usize,
        /// One past the last environment of the share.
        end: usize,
        /// Size of the whole set.
        total: usize,
    },
    /// Not one episode count per environment.
    #[error("{counts} episode counts for {envs} environments")]
    EpisodeCounts {
        /// Counts given.
        counts: usize,
        /// Environments.
        envs: usize,
    },
    /// The replayed episode ended before its last action.
    #[error("environment {env}: the replayed episode ended at action {action} of {actions}")]
    ReplayEnded {
        /// The environment.
        env: usize,
        /// The action at which it ended.
        action: usize,
        /// Actions to replay.
        actions: usize,
    },
}

/// Several environments stepped in parallel over a rayon pool, with automatic reset.
///
/// Episode `k` of environment `i` is reset with seed `base_seed + i + k * n_envs`, so a batch is
/// reproducible whatever the thread count. A share of a larger set ([`VecEnv::share`], distributed
/// training) uses the global index and count, so its episodes are the ones the whole set would run.
pub struct VecEnv<E: Environment> {
    envs: Vec<E>,
    episode_counts: Vec<u64>,
    base_seed: u64,
    /// Global index of `envs[0]` and the size of the whole set.
    first: usize,
    total: usize,
    pool: rayon::ThreadPool,
}

impl<E: Environment> VecEnv<E> {
    /// Wraps `envs`, stepping them on `threads` worker threads.
    pub fn new(envs: Vec<E>, base_seed: u64, threads: usize) -> Self {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads.max(1))
            .build()
            .expect("a rayon pool with a positive thread count always builds");
        let n = envs.len();
        VecEnv { envs, episode_counts: vec![0; n], base_seed, first: 0, total: n, pool }
    }

    /// Environments `first..first + envs.len()` of a set of `total` seeded from `base_seed`, as
    /// [`VecEnv::new`] would seed them in the whole set. Errors when the share does not fit.
    pub fn share(envs: Vec<E>, base_seed: u64, threads: usize, first: usize, total: usize) -> Result<Self, EnvError> {
        if envs.is_empty() || first + envs.len() > total {
            return Err(EnvError::Share { first, end: first + envs.len(), total });
        }
        let mut v = Self::new(envs, base_seed, threads);
        v.first = first;
        v.total = total;
        Ok(v)
    }

    /// Number of environments.
    pub fn len(&self) -> usize {
        self.envs.len()
    }

    /// True when there are no environments.
    pub fn is_empty(&self) -> bool {
        self.envs.is_empty()
    }

    /// Observation length.
    pub fn obs_dim(&self) -> usize {
        self.envs[0].obs_dim()
    }

    /// Action length.
    pub fn action_dim(&self) -> usize {
        self.envs[0].action_dim()
    }

    /// The base seed episodes are derived from.
    pub fn base_seed(&self) -> u64 {
        self.base_seed
    }

    /// How many episodes each environment has finished.
    pub fn episode_counts(&self) -> &[u64] {
        &self.episode_counts
    }

    /// Sets the finished-episode counts (exact resume: the next `reset_all` starts each environment's
    /// current episode again). Errors when the length is not the number of environments.
    pub fn set_episode_counts(&mut self, counts: Vec<u64>) -> Result<(), EnvError> {
        if counts.len() != self.envs.len() {
            return Err(EnvError::EpisodeCounts { counts: counts.len(), envs: self.envs.len() });
        }
        self.episode_counts = counts;
        Ok(())
    }

    /// Steps environment `i` through `actions` without auto-reset and returns its last observation
    /// (`None` when `actions` is empty); exact resume rebuilds an episode in progress this way, since
    /// environments are deterministic. Errors when the episode ends before the last action.
    pub fn replay(&mut self, i: usize, actions: &[Vec<f32>]) -> Result<Option<Vec<f32>>, EnvError> {
        let mut last = None;
        for (k, a) in actions.iter().enumerate() {
            let step = self.envs[i].step(a);
            if (step.terminated || step.truncated) && k + 1 < actions.len() {
                return Err(EnvError::ReplayEnded { env: i, action: k, actions: actions.len() });
            }
            last = Some(step.obs);
        }
        Ok(last)
    }

    fn seed_for(&self, i: usize) -> u64 {
        self.base_seed + (self.first + i) as u64 + self.episode_counts[i] * self.total as u64
    }

    /// Resets every environment; returns their observations.
    pub fn reset_all(&mut self) -> Vec<Vec<f32>> {
        let seeds: Vec<u64> = (0..self.envs.len()).map(|i| self.seed_for(i)).collect();
        let envs = &mut self.envs;
        self.pool.install(|| {
            use rayon::prelude::*;
            envs.par_iter_mut().zip(seeds).map(|(e, s)| e.reset(s)).collect()
        })
    }

    /// Steps every environment with its action (`actions[i]` for env `i`), resetting finished ones.
    pub fn step(&mut self, actions: &[Vec<f32>]) -> Vec<BatchedStep> {
        assert_eq!(actions.len(), self.envs.len(), "one action per environment");
        let (n, first) = (self.total as u64, self.first as u64);
        let base = self.base_seed;
        let counts = &mut self.episode_counts;
        let envs = &mut self.envs;
        self.pool.install(|| {
            use rayon::prelude::*;
            envs.par_iter_mut()
                .zip(counts.par_iter_mut())
                .zip(actions.par_iter())
                .enumerate()
                .map(|(i, ((env, count), action))| {
                    let mut step = env.step(action);
                    let mut final_obs = None;
                    if step.terminated || step.truncated {
                        *count += 1;
                        let seed = base + first + i as u64 + *count * n;
                        final_obs = Some(std::mem::replace(&mut step.obs, env.reset(seed)));
                    }
                    BatchedStep { step, final_obs }
                })
                .collect()
        })
    }
}

// ---------------------------------------------------------------------------------------------------------
// The capsule coverage task.
// ---------------------------------------------------------------------------------------------------------

use crate::actuator::Actuator;
use crate::episode::Episode;
use crate::physics::CapsuleState;
use crate::waypoint::WaypointDriver;
use crate::world::{World, WorldConfig, WorldError};
use crate::Vec3;
use serde::{Deserialize, Serialize};

/// Which observation the policy gets.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ObsSet {
    /// The paper's: capsule position (3), rotation quaternion x,y,z,w (4), velocity in the capsule frame (3),
    /// EPM position (3). 13 values, SI.
    Paper,
    /// The paper's plus what a real system also knows: elapsed time fraction, coverage fraction, and the
    /// seen fraction of each of [`COARSE_MAP_CELLS`] regions of the stomach (a 4 × 4 × 2 grid over its
    /// bounding box).
    Extended,
    /// What transfers between stomachs (issue 9): the extended set with the capsule's position in the
    /// stomach's own extent instead of metres, the magnet relative to the capsule instead of the world
    /// origin, the stomach's half-extent, the magnet relative to the stomach's centre (where its bound is
    /// measured from), and [`RANGE_RAYS`] wall distances seen from the camera (as depth from the image
    /// would give). See [`layout`].
    Relative,
    /// The relative set plus where the unseen wall is, from the coarse map and the stomach's scan (issue 9:
    /// what the planner's frontier knows and the policy had to infer): the unseen vertices' centroid and the
    /// nearest region with at least [`FRONTIER_MIN_UNSEEN_SHARE`] of the wall unseen, each relative to the
    /// capsule in units of the stomach's half-extent. A real system has both: the scan, the capsule's pose
    /// and the camera model give the coverage map. See [`layout`].
    Frontier,
}

impl std::str::FromStr for ObsSet {
    type Err = crate::error::ParseError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "paper" => Ok(ObsSet::Paper),
            "extended" => Ok(ObsSet::Extended),
            "relative" => Ok(ObsSet::Relative),
            "frontier" => Ok(ObsSet::Frontier),
            o => Err(crate::error::ParseError::ObsSet(o.to_string())),
        }
    }
}

/// Cells of the extended observation's coarse coverage map per axis (x, y, z) over the stomach's
/// bounding box; a vertex's region index is (ix · 4 + iy) · 2 + iz.
pub const COARSE_GRID: [usize; 3] = [4, 4, 2];
/// Number of regions in the extended observation's coarse coverage map.
pub const COARSE_MAP_CELLS: usize = COARSE_GRID[0] * COARSE_GRID[1] * COARSE_GRID[2];

/// Wall-distance rays of the relative observation: the optical axis and six around it.
pub const RANGE_RAYS: usize = 7;
/// Angle of the six outer range rays from the optical axis, rad: 30°, inside the narrower camera's
/// 38.5° half-cone (VR-Caps, [`crate::camera::CameraPreset`]), so every ray is in the image.
pub const RANGE_RAY_ANGLE_RAD: f64 = std::f64::consts::PI / 6.0;
/// Farthest wall distance a range reading reports, m (farther reads as this). An assumption, not a sensor
/// specification: 10 cm is past any distance across which a capsule camera's light shows the gastric
/// wall well enough for depth from the image.
pub const RANGE_MAX_M: f64 = 0.1;
/// Share of the whole wall's vertices a coarse region must still have unseen to be the frontier
/// observation's nearest unseen region: 0.5 %, about a sixth of an average region (1/32 of the wall), so a
/// few stray vertices at a region's edge do not pull the policy there.
pub const FRONTIER_MIN_UNSEEN_SHARE: f64 = 0.005;

/// Where each quantity sits in the observation vector (the paper's 13 values first; the extended and
/// relative sets append the rest). All SI; the quaternion is x, y, z, w.
pub mod layout {
    use std::ops::Range;
    /// Capsule position, m. Relative set: (position − stomach centre) / half-extent per axis, so the
    /// stomach's bounding box spans −1..1.
    pub const POSITION: Range<usize> = 0..3;
    /// Capsule orientation quaternion x, y, z, w.
    pub const ORIENTATION: Range<usize> = 3..7;
    /// Capsule velocity in its own frame, m/s.
    pub const BODY_VELOCITY: Range<usize> = 7..10;
    /// EPM position, m. Relative set: EPM position − capsule position, m.
    pub const MAGNET: Range<usize> = 10..13;
    /// Length of the paper's observation.
    pub const PAPER_LEN: usize = 13;
    /// Extended: elapsed fraction of the episode.
    pub const TIME_FRACTION: usize = 13;
    /// Extended: coverage fraction.
    pub const COVERAGE_FRACTION: usize = 14;
    /// Extended: seen fraction of each coarse region.
    pub const COARSE_MAP: Range<usize> = 15..15 + super::COARSE_MAP_CELLS;
    /// Relative: the stomach's half-extent (half its bounding box) per axis, m.
    pub const EXTENT: Range<usize> = COARSE_MAP.end..COARSE_MAP.end + 3;
    /// Relative: EPM position − the stomach's centre, m (the EPM's bound, `RewardConfig::magnet_bounds_m`, is
    /// a distance from that centre in metres).
    pub const MAGNET_IN_STOMACH: Range<usize> = EXTENT.end..EXTENT.end + 3;
    /// Relative: wall distance along each range ray over [`super::RANGE_MAX_M`] (0 = touching, 1 = that far
    /// or farther); the optical axis first, then the rays at [`super::RANGE_RAY_ANGLE_RAD`] around it from
    /// the capsule's +x axis towards +y.
    pub const RANGES: Range<usize> = MAGNET_IN_STOMACH.end..MAGNET_IN_STOMACH.end + super::RANGE_RAYS;
    /// Frontier: (centroid of the unseen vertices − capsule position) / half-extent per axis, the centroid
    /// estimated from the coarse map (each region's unseen count at the mean of its vertices); 0 when all
    /// is seen.
    pub const UNSEEN_CENTROID: Range<usize> = RANGES.end..RANGES.end + 3;
    /// Frontier: (mean of the nearest region's vertices − capsule position) / half-extent, for the region
    /// nearest the capsule with at least [`super::FRONTIER_MIN_UNSEEN_SHARE`] of the wall unseen; 0 when
    /// there is none.
    pub const NEAREST_UNSEEN: Range<usize> = UNSEEN_CENTROID.end..UNSEEN_CENTROID.end + 3;
}

impl ObsSet {
    /// The name configs, checkpoints and parameters use: `paper`, `extended`, `relative` or `frontier`.
    pub fn name(self) -> &'static str {
        match self {
            ObsSet::Paper => "paper",
            ObsSet::Extended => "extended",
            ObsSet::Relative => "relative",
            ObsSet::Frontier => "frontier",
        }
    }

    /// Whether the set carries the coverage and the coarse map (so a node needs `/coverage/regions`).
    pub fn uses_coverage(self) -> bool {
        self != ObsSet::Paper
    }

    /// Observation length.
    pub fn dim(self) -> usize {
        match self {
            ObsSet::Paper => layout::PAPER_LEN,
            ObsSet::Extended => layout::COARSE_MAP.end,
            ObsSet::Relative => layout::RANGES.end,
            ObsSet::Frontier => layout::NEAREST_UNSEEN.end,
        }
    }

    /// Whether the set needs the stomach's frame ([`StomachFrame`]: its extent and surface).
    pub fn uses_stomach_frame(self) -> bool {
        matches!(self, ObsSet::Relative | ObsSet::Frontier)
    }
}

/// What an observation is made of (all available to a node from its subscriptions).
#[derive(Clone, Debug)]
pub struct ObsInputs<'a> {
    /// The capsule state (position, orientation, world-frame velocity).
    pub capsule: CapsuleState,
    /// EPM position, m.
    pub magnet: Vec3,
    /// Simulated time since the episode started, s.
    pub time_s: f64,
    /// Episode length, s.
    pub episode_s: f64,
    /// Coverage, percent.
    pub coverage_pct: f64,
    /// Seen fraction per coarse region (len [`COARSE_MAP_CELLS`]); used by `Extended`, `Relative` and `Frontier`.
    pub coarse_map: &'a [f32],
    /// The stomach's extent and surface; used by `Relative` and `Frontier` only.
    pub stomach: Option<&'a StomachFrame>,
}

/// What the relative observation knows of the stomach: its bounding box (from the scan the mesh came from)
/// and its surface, for the range readings. Cheap to clone (the surface is shared).
#[derive(Clone)]
pub struct StomachFrame {
    centre: Vec3,
    half_extent: Vec3,
    surface: std::sync::Arc<crate::coverage::CoverageGeometry>,
    /// Vertices of each coarse region and the mean of their positions, m (the frontier observation's
    /// estimate of where a region's unseen wall is).
    regions: std::sync::Arc<[(u32, Vec3); COARSE_MAP_CELLS]>,
}

impl std::fmt::Debug for StomachFrame {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("StomachFrame").field("centre", &self.centre).field("half_extent", &self.half_extent).finish_non_exhaustive()
    }
}

impl StomachFrame {
    /// The frame of `mesh`, whose surface (BVH) is `surface` (the coverage geometry built from it) and whose
    /// vertices' coarse regions are `vertex_regions` ([`coarse_regions`]).
    pub fn new(mesh: &crate::mesh::TriMesh, surface: std::sync::Arc<crate::coverage::CoverageGeometry>, vertex_regions: &[u8]) -> StomachFrame {
        let (lo, hi) = mesh.bounds();
        let mut regions = [(0u32, Vec3::zeros()); COARSE_MAP_CELLS];
        for (v, &r) in mesh.vertices.iter().zip(vertex_regions) {
            regions[r as usize].0 += 1;
            regions[r as usize].1 += v;
        }
        for (n, sum) in regions.iter_mut() {
            *sum /= (*n).max(1) as f64;
        }
        StomachFrame { centre: (lo + hi) / 2.0, half_extent: ((hi - lo) / 2.0).map(|h| h.max(1e-9)), surface, regions: std::sync::Arc::new(regions) }
    }

    /// The frontier observation's readings for a capsule at `p` with the coarse map `seen_fractions`:
    /// the unseen centroid and the nearest unseen region, relative to `p` over the half-extent (see
    /// [`layout::UNSEEN_CENTROID`], [`layout::NEAREST_UNSEEN`]).
    fn frontier(&self, p: &Vec3, seen_fractions: &[f32]) -> ([f64; 3], [f64; 3]) {
        let total: u32 = self.regions.iter().map(|r| r.0).sum();
        let in_extent = |x: Vec3| -> [f64; 3] { std::array::from_fn(|a| (x[a] - p[a]) / self.half_extent[a]) };
        let (mut unseen, mut weighted) = (0.0, Vec3::zeros());
        let mut nearest: Option<(f64, Vec3)> = None;
        for (&(n, mean), &f) in self.regions.iter().zip(seen_fractions) {
            // From the f32 fraction, as a node receives it, so the node's vector is the environment's.
            let u = n as f64 * (1.0 - f as f64).max(0.0);
            unseen += u;
            weighted += mean * u;
            let d = (mean - p).norm();
            if u >= FRONTIER_MIN_UNSEEN_SHARE * total as f64 && nearest.is_none_or(|(best, _)| d < best) {
                nearest = Some((d, mean));
            }
        }
        let centroid = if unseen > 0.0 { in_extent(weighted / unseen) } else { [0.0; 3] };
        (centroid, nearest.map_or([0.0; 3], |(_, m)| in_extent(m)))
    }

    /// The frame of `mesh`, building its BVH (for a node, which has no world).
    pub fn of_mesh(mesh: &crate::mesh::TriMesh) -> StomachFrame {
        StomachFrame::new(mesh, crate::coverage::CoverageGeometry::new(mesh, RANGE_MAX_M), &coarse_regions(mesh))
    }

    /// The relative observation's readings for a capsule in `state`: position in the extent, half-extent,
    /// and the range readings (see [`layout`]).
    fn readings(&self, state: &CapsuleState) -> ([f64; 3], [f64; 3], [f64; RANGE_RAYS]) {
        let p = state.position;
        let rel = std::array::from_fn(|a| (p[a] - self.centre[a]) / self.half_extent[a]);
        let (origin, rotation) = state.camera_pose();
        let ranges = std::array::from_fn(|k| {
            let local = if k == 0 {
                Vec3::z()
            } else {
                let azimuth = (k - 1) as f64 * std::f64::consts::TAU / (RANGE_RAYS - 1) as f64;
                let (s, c) = RANGE_RAY_ANGLE_RAD.sin_cos();
                Vec3::new(s * azimuth.cos(), s * azimuth.sin(), c)
            };
            self.surface.ray_distance(&origin, &(rotation * local), RANGE_MAX_M) / RANGE_MAX_M
        });
        (rel, self.half_extent.into(), ranges)
    }
}

/// The capsule's velocity in its own frame (what `/capsule/odom` carries, as REP-105 wants the twist in
/// the child frame).
pub fn body_velocity(state: &CapsuleState) -> Vec3 {
    state.orientation.inverse_transform_vector(&state.linvel)
}

/// Builds the observation vector exactly as the environment does.
pub fn observe(inputs: &ObsInputs, set: ObsSet) -> Vec<f32> {
    let s = &inputs.capsule;
    let q = s.orientation.quaternion();
    let v = body_velocity(s);
    let mut obs: Vec<f32> = [s.position.x, s.position.y, s.position.z, q.i, q.j, q.k, q.w, v.x, v.y, v.z, inputs.magnet.x, inputs.magnet.y, inputs.magnet.z]
        .iter()
        .map(|&x| x as f32)
        .collect();
    debug_assert_eq!(obs.len(), layout::PAPER_LEN);
    if set.uses_coverage() {
        obs.push((inputs.time_s / inputs.episode_s) as f32);
        obs.push((inputs.coverage_pct / 100.0) as f32);
        assert_eq!(inputs.coarse_map.len(), COARSE_MAP_CELLS, "coarse map length");
        obs.extend_from_slice(inputs.coarse_map);
    }
    if set.uses_stomach_frame() {
        let frame = inputs.stomach.expect("the relative and frontier observations need the stomach's frame");
        let (rel, half_extent, ranges) = frame.readings(s);
        for (slot, v) in obs[layout::POSITION].iter_mut().zip(rel) {
            *slot = v as f32;
        }
        for (slot, v) in obs[layout::MAGNET].iter_mut().zip((inputs.magnet - s.position).iter()) {
            *slot = *v as f32;
        }
        let magnet_in_stomach: [f64; 3] = (inputs.magnet - frame.centre).into();
        obs.extend(half_extent.iter().chain(&magnet_in_stomach).chain(&ranges).map(|&v| v as f32));
        if set == ObsSet::Frontier {
            let (centroid, nearest) = frame.frontier(&s.position, inputs.coarse_map);
            obs.extend(centroid.iter().chain(&nearest).map(|&v| v as f32));
        }
    }
    debug_assert_eq!(obs.len(), set.dim());
    obs
}

/// The centre of each coarse region's cell, m (index as in [`coarse_regions`]).
pub fn coarse_cell_centres(mesh: &crate::mesh::TriMesh) -> Vec<[f64; 3]> {
    let (lo, hi) = mesh.bounds();
    let g = COARSE_GRID;
    (0..COARSE_MAP_CELLS)
        .map(|i| {
            let idx = [i / (g[1] * g[2]), (i / g[2]) % g[1], i % g[2]];
            std::array::from_fn(|a| lo[a] + (idx[a] as f64 + 0.5) * (hi[a] - lo[a]) / g[a] as f64)
        })
        .collect()
}

/// An action in [-1, 1]² → the commanded horizontal magnet velocity, m/s: each component clamped, then
/// scaled by the actuator's top speed `max_speed_mps`. A missing or non-finite component becomes 0
/// (callers reject NaN before; this keeps the world finite regardless).
pub fn action_to_velocity(action: &[f32], max_speed_mps: f64) -> [f64; 2] {
    let a = |i: usize| {
        let x = action.get(i).copied().unwrap_or(0.0) as f64;
        if x.is_finite() { x.clamp(-1.0, 1.0) * max_speed_mps } else { 0.0 }
    };
    [a(0), a(1)]
}

/// Which coarse region each vertex belongs to (a 4 × 4 × 2 grid over the mesh's bounding box).
pub fn coarse_regions(mesh: &crate::mesh::TriMesh) -> Vec<u8> {
    let (lo, hi) = mesh.bounds();
    mesh.vertices
        .iter()
        .map(|v| {
            let mut idx = 0;
            for a in 0..3 {
                let f = ((v[a] - lo[a]) / (hi[a] - lo[a]).max(1e-12) * COARSE_GRID[a] as f64).floor() as usize;
                idx = idx * COARSE_GRID[a] + f.min(COARSE_GRID[a] - 1);
            }
            idx as u8
        })
        .collect()
}

/// Seen fraction per coarse region.
pub fn coarse_map(regions: &[u8], seen: &[bool]) -> Vec<f32> {
    RegionCounts::new(regions, seen).fractions()
}

/// Vertices per coarse region and how many of them are seen: the coarse map, kept up to date from each
/// step's newly seen vertices instead of a pass over every vertex.
#[derive(Clone, Debug)]
pub struct RegionCounts {
    total: [u32; COARSE_MAP_CELLS],
    seen: [u32; COARSE_MAP_CELLS],
}

impl RegionCounts {
    /// Counts `seen` (one flag per vertex) by region (`regions`, from [`coarse_regions`]).
    pub fn new(regions: &[u8], seen: &[bool]) -> RegionCounts {
        let mut c = RegionCounts { total: [0; COARSE_MAP_CELLS], seen: [0; COARSE_MAP_CELLS] };
        for (&r, &s) in regions.iter().zip(seen) {
            c.total[r as usize] += 1;
            c.seen[r as usize] += s as u32;
        }
        c
    }

    /// Adds vertices that have just become seen.
    pub fn add_seen(&mut self, regions: &[u8], newly_seen: &[u32]) {
        for &v in newly_seen {
            self.seen[regions[v as usize] as usize] += 1;
        }
    }

    /// Seen fraction per region (1 for a region without vertices).
    pub fn fractions(&self) -> Vec<f32> {
        (0..COARSE_MAP_CELLS).map(|i| if self.total[i] == 0 { 1.0 } else { self.seen[i] as f32 / self.total[i] as f32 }).collect()
    }
}

/// Reward and termination (the paper's Algorithm 2; defaults = the paper's constants).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct RewardConfig {
    /// Reward per percentage point of new coverage when the step's gain exceeds `gain_threshold_pct`.
    pub gain_scale: f64,
    /// Gain (percentage points) a step must exceed to be rewarded.
    pub gain_threshold_pct: f64,
    /// Reward of a step with too little gain.
    pub idle_penalty: f64,
    /// Reward of the step that leaves the bounds (and ends the episode).
    pub out_of_bounds_penalty: f64,
    /// Largest capsule speed, m/s, before the episode ends (a capsule this fast has escaped control).
    pub max_capsule_speed_mps: f64,
    /// The capsule's centre must stay within the stomach's bounding box grown by this margin, m, and inside the
    /// stomach mesh.
    pub capsule_bounds_margin_m: f64,
    /// The EPM must stay within this horizontal distance of the stomach's centre on each axis, m.
    pub magnet_bounds_m: f64,
    /// Extension (default false, the paper's reward): a rewarded gain is worth `gain_scale` per percentage
    /// point *of what was still unseen* before the step, `gain_scale · gain · 100 / max(100 − C, 1)`, so the
    /// last patches of the stomach pay as much as the first (the paper's reward makes 95 → 98 % worth 3 % of an
    /// episode's return). The same as the paper's at C = 0.
    pub gain_relative_to_unseen: bool,
    /// Extension (default 0, off): potential-based shaping towards the frontier (Ng, Harada & Russell 1999,
    /// "Policy invariance under reward transformations"). Each step also pays this much times the decrease of
    /// the capsule's distance to the nearest region still unseen (the frontier observation's
    /// [`layout::NEAREST_UNSEEN`], in half-extents, so the same in every stomach size); the potential is 0 once
    /// no region has [`FRONTIER_MIN_UNSEEN_SHARE`] unseen. It tells a policy which way is new wall before the
    /// coverage reward does, e.g. the poles of a long stomach. Computed by [`CapsuleEnv`] (in process) only.
    pub frontier_shaping: f64,
}

/// The share of the stomach below which [`RewardConfig::gain_relative_to_unseen`] stops growing, percentage points.
pub const MIN_UNSEEN_PCT: f64 = 1.0;

impl RewardConfig {
    /// The first value that is not a finite number, by its key (a NaN reward would train silently on NaN).
    pub fn first_non_finite(&self) -> Option<(&'static str, f64)> {
        [
            ("gain_scale", self.gain_scale),
            ("gain_threshold_pct", self.gain_threshold_pct),
            ("idle_penalty", self.idle_penalty),
            ("out_of_bounds_penalty", self.out_of_bounds_penalty),
            ("max_capsule_speed_mps", self.max_capsule_speed_mps),
            ("capsule_bounds_margin_m", self.capsule_bounds_margin_m),
            ("magnet_bounds_m", self.magnet_bounds_m),
            ("frontier_shaping", self.frontier_shaping),
        ]
        .into_iter()
        .find(|(_, v)| !v.is_finite())
    }

    /// The reward of a step that saw `gain_pct` new percentage points with `coverage_before_pct` seen before
    /// it (Algorithm 2, or its relative form), before the bounds are checked.
    pub fn coverage_reward(&self, gain_pct: f64, coverage_before_pct: f64) -> f64 {
        // Written so that a NaN gain is idle, as before.
        if !(gain_pct > self.gain_threshold_pct) {
            return self.idle_penalty;
        }
        if self.gain_relative_to_unseen {
            self.gain_scale * gain_pct * 100.0 / (100.0 - coverage_before_pct).max(MIN_UNSEEN_PCT)
        } else {
            self.gain_scale * gain_pct
        }
    }
}

impl Default for RewardConfig {
    fn default() -> Self {
        RewardConfig {
            gain_scale: 0.1,
            gain_threshold_pct: 0.02,
            idle_penalty: -0.01,
            out_of_bounds_penalty: -0.1,
            max_capsule_speed_mps: 0.5,
            capsule_bounds_margin_m: 0.002,
            magnet_bounds_m: 0.15,
            gain_relative_to_unseen: false,
            frontier_shaping: 0.0,
        }
    }
}

/// Environment settings: the world, the reward, the observation and the episode length.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EnvConfig {
    /// The world.
    pub world: WorldConfig,
    /// Reward and termination.
    pub reward: RewardConfig,
    /// Observation set.
    pub observation: ObsSet,
    /// Control steps per episode (1500 = 150 s).
    pub max_steps: u64,
    /// Extension (default 0, off: the paper's magnet-velocity actions): the action is a waypoint for the
    /// magnet in units of the stomach's extent, driven to by [`crate::waypoint::WaypointDriver`], and one
    /// environment step is this many control steps (the last step of an episode may be shorter). Needs an
    /// observation with the stomach's frame (relative or frontier).
    pub waypoint_hold_steps: u64,
}

impl EnvConfig {
    /// Checks the settings the world does not: waypoint actions need the stomach's frame in the observation.
    pub fn check(&self) -> Result<(), WorldError> {
        if self.waypoint_hold_steps > 0 && !self.observation.uses_stomach_frame() {
            return Err(WorldError::WaypointObservation(self.observation.name()));
        }
        Ok(())
    }
}

impl Default for EnvConfig {
    fn default() -> Self {
        EnvConfig { world: WorldConfig::default(), reward: RewardConfig::default(), observation: ObsSet::Paper, max_steps: 1500, waypoint_hold_steps: 0 }
    }
}

/// The capsule coverage environment: the actuator in front of an [`Episode`] (world, bounds, reward),
/// and the observation. [`Clone`] copies the episode in progress, actuator included: the planner
/// ([`crate::planner`]) rolls candidate actions forward on copies.
#[derive(Clone)]
pub struct CapsuleEnv {
    config: EnvConfig,
    episode: Episode,
    actuator: Actuator,
    regions: Vec<u8>,
    /// The extended observation's coarse map, kept up to date step by step.
    region_counts: RegionCounts,
    /// The relative observation's view of the stomach.
    frame: StomachFrame,
    /// `Some(prefix)` when the stomach is drawn anew each episode ([`per_episode_stomach`]).
    stomach_per_episode: Option<String>,
    /// The frontier shaping's potential of the current state ([`RewardConfig::frontier_shaping`]).
    last_potential: f64,
    /// `Some` with waypoint actions ([`EnvConfig::waypoint_hold_steps`]).
    driver: Option<WaypointDriver>,
    /// With waypoint actions, the observation the last reset or step returned: the next decision's.
    decision_obs: Vec<f32>,
}

/// The spec before the `*` when `spec` draws a new stomach every episode: `family:*`, `family:FORM:*` or
/// `freeform:*` (episode seed S gets the stomach `family:S`, `family:FORM:S` or `freeform:S`); `None` for a
/// fixed stomach.
pub fn per_episode_stomach(spec: &str) -> Option<&str> {
    spec.strip_suffix('*').filter(|prefix| (prefix.starts_with("family:") || *prefix == "freeform:") && prefix.ends_with(':'))
}

/// `config` with the stomach of episode `seed` when its stomach is drawn per episode.
fn with_episode_stomach(config: &WorldConfig, prefix: &str, seed: u64) -> WorldConfig {
    WorldConfig { stomach: format!("{prefix}{seed}"), ..config.clone() }
}

impl CapsuleEnv {
    /// Builds the environment (the world's mesh is built or loaded here).
    /// A stomach drawn per episode (`family:*`, [`per_episode_stomach`]) starts as that of seed 0; every
    /// `reset(seed)` then builds the world anew on the stomach of `seed`.
    pub fn new(config: EnvConfig) -> Result<CapsuleEnv, WorldError> {
        config.check()?;
        let prefix = per_episode_stomach(&config.world.stomach).map(str::to_string);
        let world = match &prefix {
            Some(prefix) => World::new(&with_episode_stomach(&config.world, prefix, 0))?,
            None => World::new(&config.world)?,
        };
        let mut env = Self::from_world(config, world);
        env.stomach_per_episode = prefix;
        Ok(env)
    }

    /// Builds `n` environments sharing one mesh (for batching; a stomach drawn per episode is not shared).
    pub fn many(config: EnvConfig, n: usize) -> Result<Vec<CapsuleEnv>, WorldError> {
        config.check()?;
        if per_episode_stomach(&config.world.stomach).is_some() {
            return (0..n).map(|_| Self::new(config.clone())).collect();
        }
        let first = World::new(&config.world)?;
        let (mesh, collision) = (first.mesh().clone(), first.collision_mesh().clone());
        let mut out = vec![Self::from_world(config.clone(), first)];
        for _ in 1..n {
            out.push(Self::from_world(config.clone(), World::with_meshes(&config.world, mesh.clone(), collision.clone())?));
        }
        Ok(out)
    }

    fn from_world(config: EnvConfig, world: World) -> CapsuleEnv {
        let regions = coarse_regions(world.mesh());
        let actuator = Actuator::new(config.world.actuator.clone(), world.magnet_position());
        let region_counts = RegionCounts::new(&regions, world.coverage().seen());
        let frame = StomachFrame::new(world.mesh(), world.surface().clone(), &regions);
        let episode = Episode::new(world, config.reward.clone(), config.max_steps);
        let driver = (config.waypoint_hold_steps > 0)
            .then(|| WaypointDriver::new(config.waypoint_hold_steps, config.world.actuator.max_speed_mps, config.reward.magnet_bounds_m));
        let mut env = CapsuleEnv { config, episode, actuator, regions, region_counts, frame, stomach_per_episode: None, last_potential: 0.0, driver, decision_obs: Vec::new() };
        env.last_potential = env.frontier_potential();
        if env.driver.is_some() {
            env.decision_obs = env.observation();
        }
        env
    }

    /// The stomach spec of the running episode (`family:S` when drawn per episode, else the config's).
    pub fn stomach(&self) -> &str {
        &self.episode.world().config().stomach
    }

    /// The world (capsule, magnet, coverage).
    pub fn world(&self) -> &World {
        self.episode.world()
    }

    /// Scales the EPM's moment by `factor` from the next step on: a model of this environment whose
    /// magnet is miscalibrated ([`World::scale_epm_moment`]; the planner's model-error study).
    pub fn scale_epm_moment(&mut self, factor: f64) {
        self.episode.world_mut().scale_epm_moment(factor);
    }

    /// The episode (bounds, report-time coverage).
    pub fn episode(&self) -> &Episode {
        &self.episode
    }

    /// The configuration.
    pub fn config(&self) -> &EnvConfig {
        &self.config
    }

    /// The current observation.
    pub fn observation(&self) -> Vec<f32> {
        let map = if self.config.observation.uses_coverage() { self.region_counts.fractions() } else { Vec::new() };
        let world = self.episode.world();
        observe(
            &ObsInputs {
                capsule: world.capsule_state(),
                magnet: world.magnet_position(),
                time_s: world.time_s(),
                episode_s: self.episode.duration_s(),
                coverage_pct: world.coverage().percent(),
                coarse_map: &map,
                stomach: Some(&self.frame),
            },
            self.config.observation,
        )
    }

    /// The frontier shaping's potential: minus the distance, in half-extents, from the capsule to the nearest
    /// region still unseen (0 when there is none, or when the shaping is off).
    pub fn frontier_potential(&self) -> f64 {
        if self.config.reward.frontier_shaping == 0.0 {
            return 0.0;
        }
        let p = self.episode.world().capsule_state().position;
        let nearest = self.frame.frontier(&p, &self.region_counts.fractions()).1;
        -nearest.iter().map(|x| x * x).sum::<f64>().sqrt()
    }

    /// [`action_to_velocity`] with this environment's actuator speed limit.
    pub fn action_to_velocity(&self, action: &[f32]) -> [f64; 2] {
        action_to_velocity(action, self.config.world.actuator.max_speed_mps)
    }
}

impl Environment for CapsuleEnv {
    fn obs_dim(&self) -> usize {
        self.config.observation.dim()
    }

    fn action_dim(&self) -> usize {
        2
    }

    fn reset(&mut self, seed: u64) -> Vec<f32> {
        if let Some(prefix) = self.stomach_per_episode.take() {
            match World::new(&with_episode_stomach(&self.config.world, &prefix, seed)) {
                Ok(world) => *self = Self::from_world(self.config.clone(), world),
                // The family's ranges are tested to build; should a seed still fail, the episode runs on the
                // previous stomach (deterministically) rather than stopping a training run.
                Err(e) => eprintln!("warning: stomach {prefix}{seed}: {e}; this episode keeps the previous stomach"),
            }
            self.stomach_per_episode = Some(prefix);
        }
        self.episode.reset(seed);
        let world = self.episode.world();
        self.actuator = Actuator::new(self.config.world.actuator.clone(), world.magnet_position());
        self.region_counts = RegionCounts::new(&self.regions, world.coverage().seen());
        self.last_potential = self.frontier_potential();
        let obs = self.observation();
        if let Some(driver) = &mut self.driver {
            driver.reset();
            self.decision_obs.clone_from(&obs);
        }
        obs
    }

    fn step(&mut self, action: &[f32]) -> Step {
        let Some(mut driver) = self.driver.take() else {
            return self.control_step(action);
        };
        // One decision, then control steps until the next one is due or the episode ends; the rewards add
        // up (undiscounted within the step).
        let mut obs = std::mem::take(&mut self.decision_obs);
        driver.decide(action, &obs);
        let mut reward = 0.0;
        let step = loop {
            let step = self.control_step(&driver.velocity_action(&obs));
            reward += step.reward;
            if step.terminated || step.truncated || driver.wants_decision() {
                break step;
            }
            obs = step.obs;
        };
        self.driver = Some(driver);
        self.decision_obs.clone_from(&step.obs);
        Step { reward, ..step }
    }
}

impl CapsuleEnv {
    /// One control step on the magnet-velocity action `action`.
    fn control_step(&mut self, action: &[f32]) -> Step {
        let cmd = self.action_to_velocity(action);
        let capsule_z = self.episode.world().capsule_state().position.z;
        // The actuator only errs on non-finite commands, which action_to_velocity has already zeroed.
        let _ = self.actuator.advance(cmd, capsule_z, crate::world::CONTROL_DT);
        let out = self.episode.step_with_magnet(self.actuator.state.position);
        self.region_counts.add_seen(&self.regions, self.episode.world().coverage().newly_seen());
        // Potential-based (γ = 1): the shaping of an episode sums to Φ(end) − Φ(start), bounded.
        let potential = self.frontier_potential();
        let shaping = self.config.reward.frontier_shaping * (potential - self.last_potential);
        self.last_potential = potential;
        Step {
            obs: self.observation(),
            reward: (out.reward + shaping) as f32,
            terminated: out.end.is_some_and(EndReason::is_out_of_bounds),
            truncated: out.end == Some(EndReason::TimeLimit),
            info: StepInfo { time_s: out.report.time_s, coverage_pct: out.report.coverage_pct, reason: out.end },
        }
    }
}
