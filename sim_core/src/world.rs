//! The world: stomach + capsule physics + EPM position + coverage, stepped one 0.1 s control step at a
//! time. No actuator logic (see [`crate::actuator`]) and no reward (see [`crate::env`]).

use crate::actuator::{Actuator, ActuatorConfig, HeightMode};
use crate::camera::{CameraModel, CameraPreset};
use crate::coverage::{Coverage, CoverageGeometry};
use crate::error::ConfigError;
use crate::mesh::TriMesh;
use crate::physics::{CapsulePhysics, CapsuleState, PhysicsConfig};
use crate::stomach::StomachSource;
use crate::{magnetics, Vec3};
use nalgebra::UnitQuaternion;
use rand::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// Control step, s (10 Hz, the paper's decision rate). The one home of the step length: stamps
/// (`magscan_ros::stamp`), the actuator, the physics substeps and the report times derive from it.
pub const CONTROL_DT: f64 = 0.1;
/// [`CONTROL_DT`] in nanoseconds, exact, for ROS stamps (step k is stamped k · 100 ms, never drifting).
pub const CONTROL_DT_NS: i64 = 100_000_000;
const _: () = assert!(CONTROL_DT_NS as f64 / 1e9 == CONTROL_DT, "CONTROL_DT_NS is CONTROL_DT");

/// Everything that defines a world. Serde form is what configs and checkpoints carry.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct WorldConfig {
    /// `builtin`, `builtin:SEED`, `family:[FORM:]SEED`, `freeform:SEED` or a mesh file.
    pub stomach: String,
    /// Scale applied to the stomach mesh (a file in millimetres needs 0.001).
    pub stomach_scale: f64,
    /// Camera preset.
    pub camera: CameraPreset,
    /// Capsule, fluid, wall and EPM physics.
    pub physics: PhysicsConfig,
    /// EPM actuator limits and height regulation.
    pub actuator: ActuatorConfig,
    /// Radius around the preferred start point within which the seeded start position is drawn, m.
    pub start_jitter_m: f64,
}

impl Default for WorldConfig {
    fn default() -> Self {
        WorldConfig {
            stomach: "builtin".into(),
            stomach_scale: 1.0,
            camera: CameraPreset::Vrcaps,
            physics: PhysicsConfig::default(),
            actuator: default_actuator(),
            start_jitter_m: 0.01,
        }
    }
}

/// Default EPM actuator: a gantry moving ≤ 10 cm/s, ≤ 0.5 m/s², holding the configured gap above the capsule,
/// within a 0.4 m × 0.4 m × 0.4 m workspace over the stomach.
pub fn default_actuator() -> ActuatorConfig {
    ActuatorConfig {
        max_speed_mps: 0.1,
        max_accel_mps2: 0.5,
        height_mode: HeightMode::Gap,
        gap_m: 0.07,
        fixed_z_m: 0.15,
        max_vertical_speed_mps: 0.05,
        // Off by default: it changes the built-in world the shipped policies were trained in (see
        // configs/world_tall_stomach.yaml).
        lift_gain_s: 0.0,
        lift_deadband_mps: 0.0,
        workspace_min: [-0.2, -0.2, 0.03],
        workspace_max: [0.2, 0.2, 0.43],
    }
}

/// Why a world could not be built.
#[derive(Debug, thiserror::Error)]
pub enum WorldError {
    /// The stomach mesh was refused. (Not `#[from]`: that would make the mesh error the source too, and
    /// `{:#}` printed its message twice.)
    #[error("stomach: {0}")]
    Mesh(crate::mesh::MeshError),
    /// A configuration value is invalid. (`transparent`: the message is the config error's, once.)
    #[error(transparent)]
    Config(#[from] crate::error::ConfigError),
    /// The stomach spec does not parse.
    #[error(transparent)]
    Stomach(#[from] crate::error::ParseError),
    /// Waypoint actions without the stomach's frame in the observation (the set's name).
    #[error("waypoint actions (waypoint_hold_steps > 0) need the relative or frontier observation, not `{0}`")]
    WaypointObservation(&'static str),
}

impl From<crate::mesh::MeshError> for WorldError {
    fn from(e: crate::mesh::MeshError) -> Self {
        WorldError::Mesh(e)
    }
}

/// What one control step did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepReport {
    /// Vertices first seen during this step.
    pub newly_seen: usize,
    /// Coverage after the step, percent.
    pub coverage_pct: f64,
    /// Coverage gain of this step, percentage points.
    pub gain_pct: f64,
    /// Simulated time after the step, s.
    pub time_s: f64,
}

/// The world. [`Clone`] copies the episode in progress (the meshes and BVHs are shared): a copy stepped
/// with the same magnet poses follows the original bit for bit, and stepping it leaves the original alone.
#[derive(Clone)]
pub struct World {
    config: WorldConfig,
    mesh: Arc<TriMesh>,
    collision: Arc<TriMesh>,
    inside: Arc<CoverageGeometry>,
    coverage: Coverage,
    physics: CapsulePhysics,
    magnet: Vec3,
    time_s: f64,
    steps: u64,
    wall_recoveries: u64,
    /// Times [`World::push_out_of_wall`] moved the capsule since the world was built.
    wall_pushes: u64,
    /// Control steps since the world was built in which every substep was undone.
    frozen_steps: u64,
    /// Where episodes start: the deepest start point and those within `start_jitter_m` of it, deepest
    /// first ([`start_candidates`]).
    start_candidates: Arc<Vec<Vec3>>,
    /// A point known to be inside the stomach and its distance to the wall: every point nearer to it than
    /// that distance is inside too, which spares the ray-parity test in most substeps.
    interior_ball: Option<(Vec3, f64)>,
}

impl World {
    /// Builds the world for `config` (loads or generates the stomach, builds BVHs).
    pub fn new(config: &WorldConfig) -> Result<World, WorldError> {
        let source: StomachSource = config.stomach.parse()?;
        let (mesh, collision) = crate::stomach::build_with_collision(&source, config.stomach_scale)?;
        let mesh = Arc::new(mesh);
        let collision = collision.map(Arc::new).unwrap_or_else(|| mesh.clone());
        World::with_meshes(config, mesh, collision)
    }

    /// Builds the world around an already built, validated coverage mesh and the collision surface (the same
    /// mesh or a coarser one), shared between batched environments.
    pub fn with_meshes(config: &WorldConfig, mesh: Arc<TriMesh>, collision: Arc<TriMesh>) -> Result<World, WorldError> {
        config.physics.check()?;
        config.actuator.check()?;
        if !(config.start_jitter_m.is_finite() && config.start_jitter_m >= 0.0) {
            return Err(ConfigError::StartJitter(config.start_jitter_m).into());
        }
        let camera = config.camera.model();
        let geometry = CoverageGeometry::new(&mesh, camera.range_m);
        let clearance = start_clearance(&config.physics);
        let start_candidates = Arc::new(start_candidates(&mesh, &geometry, clearance, config.start_jitter_m));
        let inside = geometry.clone();
        if start_candidates.is_empty() {
            return Err(ConfigError::NoRoom { clearance_mm: clearance * 1e3 }.into());
        }
        let start = CapsuleState { position: start_candidates[0], orientation: UnitQuaternion::identity(), linvel: Vec3::zeros(), angvel: Vec3::zeros() };
        let physics = CapsulePhysics::new(config.physics.clone(), &collision, &start)?;
        let mut world = World {
            config: config.clone(),
            coverage: Coverage::new(geometry, camera),
            mesh,
            collision,
            inside,
            physics,
            magnet: Vec3::zeros(),
            time_s: 0.0,
            steps: 0,
            wall_recoveries: 0,
            wall_pushes: 0,
            frozen_steps: 0,
            start_candidates,
            interior_ball: None,
        };
        world.reset(0);
        Ok(world)
    }

    /// Starts a new episode: the capsule at a seeded start point, at rest, aligned with the EPM's field; the
    /// magnet above it at the configured gap (or fixed height). Coverage restarts from what is seen there.
    pub fn reset(&mut self, seed: u64) {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        // The candidates are the deepest start point and those within `start_jitter_m` of it.
        let position = self.start_candidates[rng.random_range(0..self.start_candidates.len())];
        let a = &self.config.actuator;
        let magnet_z = match a.height_mode {
            HeightMode::Gap => position.z + a.gap_m,
            HeightMode::Fixed => a.fixed_z_m,
        };
        self.magnet = Actuator::new(a.clone(), Vec3::new(position.x, position.y, magnet_z)).state.position;
        // Align the capsule's moment with the field at its position.
        let b = magnetics::field(&Vec3::from(self.config.physics.epm_moment_am2), &(position - self.magnet));
        let moment_dir = if self.config.physics.capsule_moment_am2 >= 0.0 { b } else { -b };
        let orientation = UnitQuaternion::rotation_between(&Vec3::z(), &moment_dir)
            .unwrap_or_else(|| UnitQuaternion::from_axis_angle(&Vec3::x_axis(), std::f64::consts::PI));
        self.physics.set_state(&CapsuleState { position, orientation, linvel: Vec3::zeros(), angvel: Vec3::zeros() });
        self.interior_ball = None;
        self.time_s = 0.0;
        self.steps = 0;
        self.coverage.reset();
        self.observe();
    }

    fn observe(&mut self) -> usize {
        let state = self.physics.state();
        let (c, _) = state.camera_pose();
        self.coverage.observe(&c, &state.camera_axis())
    }

    /// Advances one control step while the magnet moves linearly to `next_magnet` (m); updates coverage.
    pub fn step_with_magnet(&mut self, next_magnet: Vec3) -> StepReport {
        self.step_with_push(next_magnet, Vec3::zeros())
    }

    /// Scales the EPM's moment by `factor` from the next step on ([`CapsulePhysics::scale_epm_moment`]).
    pub fn scale_epm_moment(&mut self, factor: f64) {
        self.config.physics.epm_moment_am2 = self.config.physics.epm_moment_am2.map(|m| m * factor);
        self.physics.scale_epm_moment(factor);
    }

    /// Like [`World::step_with_magnet`] with an extra constant force on the capsule (N), for tests.
    pub fn step_with_push(&mut self, next_magnet: Vec3, push: Vec3) -> StepReport {
        let before = self.coverage.percent();
        let from = self.magnet;
        let inside = self.inside.clone();
        let ball = std::cell::Cell::new(self.interior_ball);
        let contains = |p: &Vec3| {
            let last = ball.get();
            if last.is_some_and(|(centre, radius)| (p - centre).norm() < radius) {
                return true;
            }
            // Less a micrometre for the f32 point projection's rounding: no wall point is this near `p`.
            let clearance = inside.distance_to_wall(p) - 1e-6;
            // Two overlapping balls free of wall points lie on one side of it, so a ball around `p` that
            // meets the last interior ball is inside too; the ray parity is asked only when they do not
            // meet (it costs three rays across the whole stomach; issue 11).
            let meets_last = last.is_some_and(|(centre, radius)| clearance > 0.0 && (p - centre).norm() < radius + clearance);
            let is_inside = meets_last || inside.contains(p);
            if is_inside {
                ball.set(Some((*p, clearance)));
            }
            is_inside
        };
        let undone = self.physics.step(&from, &next_magnet, &push, &contains);
        self.interior_ball = ball.get();
        self.wall_recoveries += undone as u64;
        if undone == self.config.physics.substeps {
            self.frozen_steps += 1;
        }
        if undone > 0 {
            self.push_out_of_wall();
        }
        self.magnet = next_magnet;
        self.steps += 1;
        self.time_s = self.steps as f64 * CONTROL_DT;
        let newly_seen = self.observe();
        let coverage_pct = self.coverage.percent();
        StepReport { newly_seen, coverage_pct, gain_pct: coverage_pct - before, time_s: self.time_s }
    }

    /// After a substep was undone (the capsule's centre would have crossed the wall), moves a capsule whose
    /// centre is nearer the wall than its radius to where it is a radius and [`WALL_PUSH_MARGIN_M`] clear of
    /// it, at rest ([`CoverageGeometry::clear_of_wall`]): the push the deformed tissue would give.
    /// Without it, a capsule pulled into a crease narrower than itself (the thin rim of a stomach) ended
    /// every later substep across the wall, and each was undone to the same pose: it stayed there, frozen,
    /// for the rest of the episode (`a_capsule_wedged_into_the_rim_is_pushed_out_not_frozen`).
    fn push_out_of_wall(&mut self) {
        let state = self.physics.state();
        let radius = self.config.physics.radius();
        if self.inside.distance_to_wall(&state.position) >= radius {
            return;
        }
        if let Some(position) = self.inside.clear_of_wall(&state.position, radius + WALL_PUSH_MARGIN_M, WALL_PUSH_STEP_M, WALL_PUSH_MAX_MOVES) {
            self.physics.set_state(&CapsuleState { position, linvel: Vec3::zeros(), angvel: Vec3::zeros(), ..state });
            self.wall_pushes += 1;
        }
    }

    /// The coverage mesh's surface (BVH), which the camera sees.
    pub fn surface(&self) -> &Arc<CoverageGeometry> {
        &self.inside
    }

    /// The capsule's state.
    pub fn capsule_state(&self) -> CapsuleState {
        self.physics.state()
    }

    /// The magnet's position, m.
    pub fn magnet_position(&self) -> Vec3 {
        self.magnet
    }

    /// Optical centre and optical-frame orientation (+z = optical axis).
    pub fn camera_pose(&self) -> (Vec3, UnitQuaternion<f64>) {
        self.physics.state().camera_pose()
    }

    /// Coverage state.
    pub fn coverage(&self) -> &Coverage {
        &self.coverage
    }

    /// The stomach mesh in use (vertex order = coverage index order).
    pub fn mesh(&self) -> &Arc<TriMesh> {
        &self.mesh
    }

    /// The surface the capsule collides with.
    pub fn collision_mesh(&self) -> &Arc<TriMesh> {
        &self.collision
    }

    /// Simulated time since reset, s.
    pub fn time_s(&self) -> f64 {
        self.time_s
    }

    /// Physics substeps undone since the world was built because the capsule would have crossed the wall.
    pub fn wall_recoveries(&self) -> u64 {
        self.wall_recoveries
    }

    /// Times the capsule was pushed out of the wall since the world was built ([`World::push_out_of_wall`]).
    pub fn wall_pushes(&self) -> u64 {
        self.wall_pushes
    }

    /// Control steps since the world was built in which every substep was undone (the capsule moved only if it
    /// was then pushed out of the wall; before stop 41 it did not move at all).
    pub fn frozen_steps(&self) -> u64 {
        self.frozen_steps
    }

    /// Control steps since reset.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The configuration.
    pub fn config(&self) -> &WorldConfig {
        &self.config
    }

    /// The camera cone.
    pub fn camera(&self) -> CameraModel {
        self.coverage.camera()
    }

    /// Whether a point is inside the stomach.
    pub fn contains(&self, p: &Vec3) -> bool {
        // The capsule's centre, which the episode's bounds ask about each step, is in the ball the last
        // substep left (it was tested there), so this is nearly always settled without a ray.
        self.interior_ball.is_some_and(|(centre, radius)| (p - centre).norm() < radius) || self.inside.contains(p)
    }

    /// The physics engine (for inspection).
    pub fn physics(&self) -> &CapsulePhysics {
        &self.physics
    }
}


/// The clearance a start point needs from the wall: half the capsule's length and 1 mm, m.
fn start_clearance(physics: &PhysicsConfig) -> f64 {
    physics.capsule_length_m / 2.0 + 0.001
}

/// Spacing of the lattice that start points are drawn from, m.
const START_LATTICE_M: f64 = 0.004;

/// How far beyond its radius [`World::push_out_of_wall`] puts the capsule's centre from the wall, m: half a
/// millimetre, so the pushed capsule starts just out of contact (chosen, not measured).
pub const WALL_PUSH_MARGIN_M: f64 = 5e-4;

/// The step of [`CoverageGeometry::clear_of_wall`]'s climb when it frees a wedged capsule, m.
const WALL_PUSH_STEP_M: f64 = 5e-4;

/// Moves that climb may take: 64 half-millimetre steps, 32 mm, longer than the capsule.
const WALL_PUSH_MAX_MOVES: usize = 64;

/// The 4 mm lattice of start points over a mesh's bounding box: point `[i, j, k]` is
/// `lo + [i, j, k] · START_LATTICE_M` for `0 ≤ i ≤ n[0]`, ... .
struct StartLattice {
    lo: Vec3,
    n: [usize; 3],
}

impl StartLattice {
    fn of(mesh: &TriMesh) -> StartLattice {
        let (lo, hi) = mesh.bounds();
        let n = ((hi - lo) / START_LATTICE_M).map(|c| c.ceil() as usize);
        StartLattice { lo, n: [n.x, n.y, n.z] }
    }

    fn point(&self, [i, j, k]: [usize; 3]) -> Vec3 {
        self.lo + Vec3::new(i as f64, j as f64, k as f64) * START_LATTICE_M
    }

    /// Lattice point `index` as a start point: its distance to the wall and position when it is inside
    /// with at least `clearance`, else `None`.
    fn start_point(&self, index: [usize; 3], inside: &CoverageGeometry, clearance: f64) -> Option<(f64, Vec3)> {
        let p = self.point(index);
        if !inside.contains(&p) {
            return None;
        }
        let d = inside.distance_to_wall(&p);
        (d >= clearance).then_some((d, p))
    }
}

/// A start point's order: deepest first, ties broken by position, so the order is deterministic.
fn deeper_first(a: &(f64, Vec3), b: &(f64, Vec3)) -> std::cmp::Ordering {
    b.0.total_cmp(&a.0).then(a.1.x.total_cmp(&b.1.x)).then(a.1.y.total_cmp(&b.1.y)).then(a.1.z.total_cmp(&b.1.z))
}

/// The points [`World::reset`] draws its start from: the lattice points inside the stomach with at least
/// `clearance` to the wall that lie within `jitter` of the deepest of them, deepest first (that one first).
/// Empty when no point has the clearance.
///
/// The deepest point is found by best-first branch and bound over boxes of the lattice instead of testing
/// every point (a 200 ml-1 l stomach has 10,000-30,000; testing all of them was a third of the time of a
/// `family:*` episode): the distance to the wall is 1-Lipschitz, so no point of a box is deeper than its
/// centre's distance plus the centre's reach to the box's corners; a box whose bound is below the deepest
/// point found is never opened, and a box that the wall does not cross is wholly inside or outside, as its
/// centre is. Every point that can be the deepest, and every point within `jitter` of it, is then tested
/// as each point once was, so the result equals the exhaustive search's
/// (`start_points_equal_the_exhaustive_search`).
fn start_candidates(mesh: &TriMesh, inside: &CoverageGeometry, clearance: f64, jitter: f64) -> Vec<Vec3> {
    use std::cmp::Ordering;
    use std::collections::BinaryHeap;
    // f32 distance queries at this scale are good to well under a micrometre; the bounds keep 1 µm.
    const SLACK_M: f64 = 1e-6;
    let lattice = StartLattice::of(mesh);
    /// A box of lattice indices (inclusive), its centre point, the centre's distance to the wall and its
    /// reach to the box's farthest corner, and so an upper bound on the wall distance of the box's points.
    struct Cell {
        bound: f64,
        lo: [usize; 3],
        hi: [usize; 3],
        centre: Vec3,
        distance: f64,
        reach: f64,
    }
    impl PartialEq for Cell {
        fn eq(&self, other: &Self) -> bool {
            self.bound.total_cmp(&other.bound) == Ordering::Equal
        }
    }
    impl Eq for Cell {}
    impl PartialOrd for Cell {
        fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
            Some(self.cmp(other))
        }
    }
    impl Ord for Cell {
        fn cmp(&self, other: &Self) -> Ordering {
            self.bound.total_cmp(&other.bound).then_with(|| other.lo.cmp(&self.lo))
        }
    }
    let test = |index: [usize; 3]| lattice.start_point(index, inside, clearance);
    let cell = |lo: [usize; 3], hi: [usize; 3]| {
        let middle = [0, 1, 2].map(|a| (lo[a] + hi[a]) / 2);
        let centre = lattice.point(middle);
        let reach = Vec3::from_fn(|a, _| (middle[a] - lo[a]).max(hi[a] - middle[a]) as f64 * START_LATTICE_M).norm();
        let distance = inside.distance_to_wall(&centre);
        Cell { bound: distance + reach + SLACK_M, lo, hi, centre, distance, reach }
    };
    let mut heap = BinaryHeap::from([cell([0; 3], lattice.n)]);
    let mut deepest: Option<(f64, Vec3)> = None;
    while let Some(Cell { bound, lo, hi, centre, distance, reach }) = heap.pop() {
        if deepest.is_some_and(|(d, _)| bound < d) {
            break; // Every box left is bounded below the deepest point found.
        }
        let count: usize = (0..3).map(|a| hi[a] - lo[a] + 1).product();
        if count <= 8 {
            for i in lo[0]..=hi[0] {
                for j in lo[1]..=hi[1] {
                    for k in lo[2]..=hi[2] {
                        if let Some(found) = test([i, j, k]) {
                            if deepest.is_none_or(|best| deeper_first(&found, &best) == Ordering::Less) {
                                deepest = Some(found);
                            }
                        }
                    }
                }
            }
            continue;
        }
        if distance > reach + SLACK_M && !inside.contains(&centre) {
            continue; // The wall does not cross the box and its centre is outside: so is all of it.
        }
        // Split along the longest side.
        let axis = (0..3).max_by_key(|&a| (hi[a] - lo[a], 3 - a)).expect("three axes");
        let mid = (lo[axis] + hi[axis]) / 2;
        let (mut hi_a, mut lo_b) = (hi, lo);
        hi_a[axis] = mid;
        lo_b[axis] = mid + 1;
        heap.push(cell(lo, hi_a));
        heap.push(cell(lo_b, hi));
    }
    let Some((_, preferred)) = deepest else { return Vec::new() };
    // Every lattice point within `jitter` of the deepest, tested as before.
    let range = |a: usize| {
        let first = ((preferred[a] - jitter - lattice.lo[a]) / START_LATTICE_M).floor().max(0.0) as usize;
        let last = (((preferred[a] + jitter - lattice.lo[a]) / START_LATTICE_M).ceil().max(0.0) as usize).min(lattice.n[a]);
        first..=last
    };
    let mut near = Vec::new();
    for i in range(0) {
        for j in range(1) {
            for k in range(2) {
                if (lattice.point([i, j, k]) - preferred).norm() <= jitter {
                    near.extend(test([i, j, k]));
                }
            }
        }
    }
    near.sort_by(deeper_first);
    debug_assert_eq!(near.first().map(|n| n.1), Some(preferred));
    near.into_iter().map(|(_, p)| p).collect()
}

/// The exhaustive search [`start_candidates`] replaced: every lattice point inside with at least
/// `clearance` to the wall, deepest first.
#[cfg(test)]
fn all_start_points(mesh: &TriMesh, inside: &CoverageGeometry, clearance: f64) -> Vec<Vec3> {
    let lattice = StartLattice::of(mesh);
    let mut out: Vec<(f64, Vec3)> = Vec::new();
    for i in 0..=lattice.n[0] {
        for j in 0..=lattice.n[1] {
            for k in 0..=lattice.n[2] {
                out.extend(lattice.start_point([i, j, k], inside, clearance));
            }
        }
    }
    out.sort_by(deeper_first);
    out.into_iter().map(|(_, p)| p).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The branch and bound gives the start points the exhaustive search gave, in the same order, on
    /// every kind of stomach (so every episode starts where it did), for several jitters.
    #[test]
    fn start_points_equal_the_exhaustive_search() {
        let data = concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/data/");
        let mut stomachs: Vec<(String, f64)> = ["builtin", "builtin:1", "builtin:3", "builtin:77"].iter().map(|s| (s.to_string(), 1.0)).collect();
        stomachs.extend((0..24).map(|seed| (format!("family:{seed}"), 1.0)));
        stomachs.extend((0..8).map(|seed| (format!("freeform:{seed}"), 1.0)));
        stomachs.extend(["bean_300ml", "bean_900ml", "cascade_600ml"].iter().map(|m| (format!("{data}{m}.obj"), 0.001)));
        for (stomach, scale) in stomachs {
            let world = World::new(&WorldConfig { stomach: stomach.clone(), stomach_scale: scale, ..WorldConfig::default() }).unwrap();
            let clearance = start_clearance(&world.config.physics);
            let all = all_start_points(&world.mesh, &world.inside, clearance);
            for jitter in [0.0, 0.004, 0.01, 0.03] {
                let near: Vec<Vec3> = all.iter().copied().filter(|p| (p - all[0]).norm() <= jitter).collect();
                assert_eq!(start_candidates(&world.mesh, &world.inside, clearance, jitter), near, "{stomach}, jitter {jitter} m");
            }
            assert_eq!(*world.start_candidates, all.iter().copied().filter(|p| (p - all[0]).norm() <= world.config.start_jitter_m).collect::<Vec<_>>());
        }
        // No room at all: no start point either way.
        let world = World::new(&WorldConfig::default()).unwrap();
        assert!(start_candidates(&world.mesh, &world.inside, 1.0, 0.01).is_empty());
        assert!(all_start_points(&world.mesh, &world.inside, 1.0).is_empty());
    }

    #[test]
    fn contains_is_not_fooled_by_a_ray_through_an_edge() {
        // 11 mm from the wall of the default stomach; the single ray the test used to cast passes
        // through a mesh edge here and counted an even number of crossings.
        let world = World::new(&WorldConfig::default()).unwrap();
        let p = Vec3::new(-0.021_464_200_690_388_68, -0.038_393_005_728_721_62, 0.004_618_688_020_855_188);
        assert!(world.inside.distance_to_wall(&p) > 0.010);
        assert!(world.contains(&p));
    }
}
