//! A model-based planner: the coverage ceiling of the actuator (issue 9, item 5).
//!
//! **Privileged**: the planner sees the true world (it clones the whole environment, capsule, contacts
//! and coverage included, and simulates candidate actions on the copies), which no deployable policy
//! can. It measures how much of the stomach the actuator can show in a given time at all, not what a
//! controller on the real system's observations could do.
//!
//! **Same actuator**: it chooses actions in the policies' action space ([-1, 1]², mapped by
//! [`crate::env::action_to_velocity`]), and both the candidates and the episode itself are stepped by
//! [`CapsuleEnv::step`], so the actuator's speed, acceleration, workspace and height regulation and the
//! episode's bounds are the same as for every policy.
//!
//! **Candidates are waypoints for the magnet**, driven to as the lawnmower drives to its own
//! ([`crate::baselines::action_towards`]: full speed, stopping at the waypoint): `rings` rings of
//! `directions` waypoints around the magnet (ring k at k / rings of the distance the magnet covers in
//! the horizon at full speed), kept within the stomach's footprint grown by
//! [`crate::baselines::SWEEP_MARGIN_M`] as the lawnmower's sweep is; "stay where you are"; and the
//! current frontier waypoint (below). Every `replan_steps` control steps each candidate is rolled
//! forward `horizon_steps` steps on a copy of the environment (the copies run in parallel), and the
//! planner commits to the best for the next `replan_steps` steps.
//!
//! Best: the largest coverage gain over the horizon among the candidates that do not end the episode on
//! a bound (ties go to the earlier candidate, so the planner is deterministic). When none gains at least
//! [`MIN_GAIN_PCT`], the capsule's surroundings are seen, and the planner heads for the **frontier**:
//! the unseen vertex nearest to the capsule, the magnet driven to above it. A frontier reached (magnet
//! within [`FRONTIER_REACHED_M`]) that still shows nothing new is given up, with every unseen vertex
//! within [`FRONTIER_GIVE_UP_M`] of it, so the planner moves on instead of stalling where the actuator
//! cannot show what is left. (A greedy planner without the frontier stalled at 45 % by 60 s.)

use crate::baselines::{action_towards, SWEEP_MARGIN_M};
use crate::env::{CapsuleEnv, Environment};
use crate::error::ConfigError;
use crate::world::CONTROL_DT;
use rayon::prelude::*;
use serde::Serialize;

/// Waypoints per ring, evenly spaced around the magnet.
pub const DEFAULT_DIRECTIONS: usize = 8;
/// Rings of waypoints around the magnet.
pub const DEFAULT_RINGS: usize = 2;
/// Look-ahead of each candidate, control steps (20 = 2 s: the capsule trails the magnet by about 1 s
/// when it is dragged along the wall).
pub const DEFAULT_HORIZON_STEPS: usize = 20;
/// Control steps the chosen action is held before planning again (5 = 0.5 s).
pub const DEFAULT_REPLAN_STEPS: usize = 5;
/// Coverage gain over the horizon (percentage points) below which a candidate counts as gaining
/// nothing and the frontier decides (0.02 % ≈ 5 of the default stomach's 24,822 vertices).
pub const MIN_GAIN_PCT: f64 = 0.02;
/// The magnet is at the frontier waypoint when this close to it (horizontally), m.
pub const FRONTIER_REACHED_M: f64 = 0.003;
/// Unseen vertices within this distance of a frontier given up are given up with it, m.
pub const FRONTIER_GIVE_UP_M: f64 = 0.01;

/// The planner's hyperparameters (defaults: the constants above).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct PlannerConfig {
    /// Waypoints per ring ([`DEFAULT_DIRECTIONS`]).
    pub directions: usize,
    /// Rings of waypoints ([`DEFAULT_RINGS`]).
    pub rings: usize,
    /// Look-ahead, control steps ([`DEFAULT_HORIZON_STEPS`]).
    pub horizon_steps: usize,
    /// Control steps between replannings ([`DEFAULT_REPLAN_STEPS`]).
    pub replan_steps: usize,
    /// The EPM's moment in the copies the candidates are rolled on, relative to the true one (1: the
    /// exact model, the ceiling). Other values measure what a planner with a miscalibrated model of the
    /// magnet (as a real system's would be) loses.
    pub model_epm_scale: f64,
}

impl Default for PlannerConfig {
    fn default() -> Self {
        PlannerConfig { directions: DEFAULT_DIRECTIONS, rings: DEFAULT_RINGS, horizon_steps: DEFAULT_HORIZON_STEPS, replan_steps: DEFAULT_REPLAN_STEPS, model_epm_scale: 1.0 }
    }
}

impl PlannerConfig {
    /// Checks every count is at least 1 and the model's EPM scale is finite and positive.
    pub fn check(&self) -> Result<(), ConfigError> {
        for (name, v) in [("directions", self.directions), ("rings", self.rings), ("horizon_steps", self.horizon_steps), ("replan_steps", self.replan_steps)] {
            if v == 0 {
                return Err(ConfigError::ZeroCount { section: "planner", name });
            }
        }
        if !(self.model_epm_scale.is_finite() && self.model_epm_scale > 0.0) {
            return Err(ConfigError::NotPositive { section: "planner", name: "model_epm_scale", value: self.model_epm_scale });
        }
        Ok(())
    }

    /// Candidates rolled forward per replanning: the rings, "stay", and the frontier when there is one.
    pub fn candidates_per_replan(&self) -> usize {
        self.directions * self.rings + 2
    }
}

/// What the planning cost so far.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct PlannerStats {
    /// Control steps acted.
    pub control_steps: u64,
    /// Replannings.
    pub replans: u64,
    /// Replannings that headed for the frontier (no candidate gained).
    pub frontier_replans: u64,
    /// Frontiers given up (reached, nothing new shown).
    pub frontiers_given_up: u64,
    /// Control steps simulated on copies while planning.
    pub world_steps: u64,
    /// Wall time spent planning (cloning and rolling candidates), s.
    pub planning_s: f64,
}

impl std::ops::AddAssign<&PlannerStats> for PlannerStats {
    /// Adds another run's cost (several worlds of one evaluation).
    fn add_assign(&mut self, o: &PlannerStats) {
        self.control_steps += o.control_steps;
        self.replans += o.replans;
        self.frontier_replans += o.frontier_replans;
        self.frontiers_given_up += o.frontiers_given_up;
        self.world_steps += o.world_steps;
        self.planning_s += o.planning_s;
    }
}

/// The planner (see the module docs). Not a [`crate::baselines::Policy`]: it acts on the environment,
/// not on an observation.
#[derive(Clone, Debug)]
pub struct Planner {
    config: PlannerConfig,
    /// The committed waypoint (magnet x, y), m.
    waypoint: Option<[f64; 2]>,
    hold: usize,
    frontier: Frontier,
    stats: PlannerStats,
}

/// One candidate's outcome: its waypoint and the coverage gain over the horizon (`None`: it left a bound).
struct Outcome {
    waypoint: [f64; 2],
    gain: Option<f64>,
}

impl Planner {
    /// A planner with `config` (refused when a value is 0).
    pub fn new(config: PlannerConfig) -> Result<Planner, ConfigError> {
        config.check()?;
        Ok(Planner { config, waypoint: None, hold: 0, frontier: Frontier::default(), stats: PlannerStats::default() })
    }

    /// The hyperparameters.
    pub fn config(&self) -> &PlannerConfig {
        &self.config
    }

    /// Cost so far (kept across episodes).
    pub fn stats(&self) -> &PlannerStats {
        &self.stats
    }

    /// Forgets the plan and the frontiers given up (call at the start of every episode).
    pub fn reset(&mut self) {
        self.waypoint = None;
        self.hold = 0;
        self.frontier.reset();
    }

    /// Whether the next [`Planner::act`] replans (the first of an episode, then every `replan_steps`).
    pub fn replans_next(&self) -> bool {
        self.hold == 0
    }

    /// The action for the environment's current state (replanning when the last plan has been held
    /// `replan_steps` steps).
    pub fn act(&mut self, env: &CapsuleEnv) -> Vec<f32> {
        if self.hold == 0 {
            let start = std::time::Instant::now();
            self.waypoint = Some(self.plan(env));
            self.stats.planning_s += start.elapsed().as_secs_f64();
            self.stats.replans += 1;
            self.hold = self.config.replan_steps;
        }
        self.hold -= 1;
        self.stats.control_steps += 1;
        match self.waypoint {
            Some(w) => towards(env, w).to_vec(),
            None => vec![0.0, 0.0],
        }
    }

    /// Rolls every candidate forward on a copy of `env` and returns the best waypoint.
    fn plan(&mut self, env: &CapsuleEnv) -> [f64; 2] {
        let world = env.world();
        let magnet = world.magnet_position();
        let here = [magnet.x, magnet.y];
        let (lo, hi) = world.mesh().bounds();
        let clamp = |x: f64, y: f64| [x.clamp(lo.x - SWEEP_MARGIN_M, hi.x + SWEEP_MARGIN_M), y.clamp(lo.y - SWEEP_MARGIN_M, hi.y + SWEEP_MARGIN_M)];
        let reach = env.config().world.actuator.max_speed_mps * self.config.horizon_steps as f64 * CONTROL_DT;
        let mut waypoints = Vec::with_capacity(self.config.candidates_per_replan());
        for ring in 1..=self.config.rings {
            let r = reach * ring as f64 / self.config.rings as f64;
            for k in 0..self.config.directions {
                let a = std::f64::consts::TAU * k as f64 / self.config.directions as f64;
                waypoints.push(clamp(here[0] + r * a.cos(), here[1] + r * a.sin()));
            }
        }
        waypoints.push(here);
        if let Some(f) = self.frontier.target(world, false) {
            waypoints.push(f);
        }
        let before = world.coverage().percent();
        let (horizon, model_epm_scale) = (self.config.horizon_steps, self.config.model_epm_scale);
        let outcomes: Vec<(Outcome, u64)> = waypoints
            .par_iter()
            .map(|&w| {
                let mut sim = model_of(env, model_epm_scale);
                let mut steps = 0;
                for _ in 0..horizon {
                    let step = sim.step(&towards(&sim, w));
                    steps += 1;
                    if step.terminated {
                        return (Outcome { waypoint: w, gain: None }, steps);
                    }
                    if step.truncated {
                        break;
                    }
                }
                (Outcome { waypoint: w, gain: Some(sim.world().coverage().percent() - before) }, steps)
            })
            .collect();
        self.stats.world_steps += outcomes.iter().map(|o| o.1).sum::<u64>();
        let best = outcomes.iter().filter_map(|(o, _)| o.gain.map(|g| (o.waypoint, g))).reduce(|b, c| if c.1 > b.1 { c } else { b });
        if let Some((w, g)) = best {
            if g >= MIN_GAIN_PCT {
                return w;
            }
        }
        let given_up_before = self.frontier.given_up_count();
        let target = self.frontier.target(world, true);
        self.stats.frontiers_given_up += self.frontier.given_up_count() - given_up_before;
        match target {
            Some(f) => {
                self.stats.frontier_replans += 1;
                f
            }
            // Nothing left to head for: stay.
            None => here,
        }
    }
}

/// The frontier: the unseen vertex nearest to the capsule, the magnet to be driven to above it, and the
/// frontiers given up. It reads only the scan (the mesh), the coverage map, the capsule's position and
/// the magnet's, which a real system has (the coverage map from the capsule's poses and the camera
/// model), so the non-privileged [`crate::seeker::Seeker`] uses it as well as the planner.
#[derive(Clone, Debug, Default)]
pub struct Frontier {
    /// Vertices the frontier no longer picks (given up), per mesh vertex; sized at the first use.
    given_up: Vec<bool>,
    /// Frontiers given up since the last reset.
    given_up_count: u64,
}

impl Frontier {
    /// Forgets the frontiers given up (a new episode).
    pub fn reset(&mut self) {
        self.given_up.clear();
        self.given_up_count = 0;
    }

    /// Frontiers given up since the last reset.
    pub fn given_up_count(&self) -> u64 {
        self.given_up_count
    }

    /// The frontier waypoint (magnet x, y, m): above the unseen vertex nearest to the capsule that is not
    /// given up; `None` when none is left. With `give_up` (nothing new in view), a frontier the magnet has
    /// reached (within [`FRONTIER_REACHED_M`]) is given up first, with every unseen vertex within
    /// [`FRONTIER_GIVE_UP_M`] of it.
    pub fn target(&mut self, world: &crate::world::World, give_up: bool) -> Option<[f64; 2]> {
        let vertices = &world.mesh().vertices;
        if self.given_up.len() != vertices.len() {
            self.given_up = vec![false; vertices.len()];
        }
        let seen = world.coverage().seen();
        let capsule = world.capsule_state().position;
        let magnet = world.magnet_position();
        loop {
            let nearest = (0..vertices.len())
                .filter(|&i| !seen[i] && !self.given_up[i])
                .map(|i| (i, (vertices[i] - capsule).norm_squared()))
                .reduce(|b, c| if c.1 < b.1 { c } else { b })?
                .0;
            let v = vertices[nearest];
            if !give_up || (v.x - magnet.x).hypot(v.y - magnet.y) > FRONTIER_REACHED_M {
                return Some([v.x, v.y]);
            }
            // Reached and nothing new in view from here: give it up with its neighbours.
            self.given_up_count += 1;
            for (i, u) in vertices.iter().enumerate() {
                if !seen[i] && (u - v).norm() <= FRONTIER_GIVE_UP_M {
                    self.given_up[i] = true;
                }
            }
        }
    }
}

/// Search on a learned policy (issue 9, stop 37; an experiment, `magscan eval --policy planner
/// --planner-proposals P`): every `replan_steps` each of the `proposals` (the same policy with different
/// sampling streams) is rolled `horizon_steps` forward on a copy of the environment, acting on the copy's
/// observations, and the first `replan_steps` actions of the one that gained the most coverage without
/// ending the episode are replayed on the environment (on an exact model they are what the copy did).
/// Privileged as the planner is (it clones the true world); no frontier, no waypoints: only what the
/// policy proposes.
pub struct PolicySearch {
    config: PlannerConfig,
    proposals: Vec<Box<dyn crate::baselines::Policy>>,
    planned: std::collections::VecDeque<Vec<f32>>,
    stats: PlannerStats,
}

impl PolicySearch {
    /// A search over `proposals` with `config`'s horizon, replanning interval and model (refused when a
    /// value is 0 or there is no proposal).
    pub fn new(config: PlannerConfig, proposals: Vec<Box<dyn crate::baselines::Policy>>) -> Result<PolicySearch, ConfigError> {
        config.check()?;
        if proposals.is_empty() {
            return Err(ConfigError::ZeroCount { section: "planner", name: "proposals" });
        }
        Ok(PolicySearch { config, proposals, planned: Default::default(), stats: PlannerStats::default() })
    }

    /// Cost so far (kept across episodes; `frontier_*` stay 0).
    pub fn stats(&self) -> &PlannerStats {
        &self.stats
    }

    /// Starts an episode: each proposal is reset with `seed` and its index.
    pub fn reset(&mut self, seed: u64) {
        self.planned.clear();
        for (k, p) in self.proposals.iter_mut().enumerate() {
            p.reset(seed.wrapping_mul(1_000_003).wrapping_add(k as u64));
        }
    }

    /// The action for the environment's state.
    pub fn act(&mut self, env: &CapsuleEnv) -> Vec<f32> {
        if self.planned.is_empty() {
            let start = std::time::Instant::now();
            self.plan(env);
            self.stats.planning_s += start.elapsed().as_secs_f64();
            self.stats.replans += 1;
        }
        self.stats.control_steps += 1;
        self.planned.pop_front().unwrap_or_else(|| vec![0.0; env.action_dim()])
    }

    fn plan(&mut self, env: &CapsuleEnv) {
        let before = env.world().coverage().percent();
        let obs0 = env.observation();
        let c = self.config;
        let outcomes: Vec<(Option<f64>, Vec<Vec<f32>>, u64)> = self
            .proposals
            .par_iter_mut()
            .map(|policy| {
                let mut sim = model_of(env, c.model_epm_scale);
                let mut obs = obs0.clone();
                let mut first = Vec::with_capacity(c.replan_steps);
                let mut steps = 0;
                for _ in 0..c.horizon_steps {
                    let a = policy.act(&obs);
                    if first.len() < c.replan_steps {
                        first.push(a.clone());
                    }
                    let step = sim.step(&a);
                    steps += 1;
                    if step.terminated {
                        return (None, first, steps);
                    }
                    if step.truncated {
                        break;
                    }
                    obs = step.obs;
                }
                (Some(sim.world().coverage().percent() - before), first, steps)
            })
            .collect();
        self.stats.world_steps += outcomes.iter().map(|o| o.2).sum::<u64>();
        // The largest gain among those that end on no bound (ties: the earlier proposal); none: stay.
        let best = outcomes.into_iter().filter_map(|(g, first, _)| g.map(|g| (g, first))).reduce(|b, c| if c.0 > b.0 { c } else { b });
        match best {
            Some((_, first)) => self.planned.extend(first),
            None => self.planned.extend(std::iter::repeat_n(vec![0.0; env.action_dim()], c.replan_steps)),
        }
    }
}

/// The copy of `env` a candidate is rolled on: exact, or with the EPM's moment times `model_epm_scale`
/// ([`PlannerConfig::model_epm_scale`]).
fn model_of(env: &CapsuleEnv, model_epm_scale: f64) -> CapsuleEnv {
    let mut sim = env.clone();
    if model_epm_scale != 1.0 {
        sim.scale_epm_moment(model_epm_scale);
    }
    sim
}

/// Threads the candidates are rolled forward on (rayon's pool: one per core unless
/// `RAYON_NUM_THREADS` says otherwise).
pub fn rollout_threads() -> usize {
    rayon::current_num_threads()
}

/// The action driving `env`'s magnet to the waypoint `w` (stopping there).
pub fn towards(env: &CapsuleEnv, w: [f64; 2]) -> [f32; 2] {
    let m = env.world().magnet_position();
    let (dx, dy) = (w[0] - m.x, w[1] - m.y);
    let d = dx.hypot(dy);
    if d <= 1e-9 {
        return [0.0, 0.0];
    }
    action_towards(dx, dy, d, env.config().world.actuator.max_speed_mps)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_zero_setting_is_refused_and_the_cost_counts_every_candidate() {
        assert!(PlannerConfig { replan_steps: 0, ..PlannerConfig::default() }.check().is_err());
        assert_eq!(PlannerConfig { rings: 0, ..PlannerConfig::default() }.check().unwrap_err().to_string(), "planner rings must be at least 1");
        let c = PlannerConfig { directions: 8, rings: 2, horizon_steps: 20, replan_steps: 5, model_epm_scale: 1.0 };
        assert_eq!(c.candidates_per_replan(), 18);
    }

    #[test]
    fn stats_add_up_field_by_field() {
        let a = PlannerStats { control_steps: 1, replans: 2, frontier_replans: 3, frontiers_given_up: 4, world_steps: 5, planning_s: 0.5 };
        let mut sum = a;
        sum += &a;
        assert_eq!(sum, PlannerStats { control_steps: 2, replans: 4, frontier_replans: 6, frontiers_given_up: 8, world_steps: 10, planning_s: 1.0 });
    }
}
