//! One capsule episode, stepped: the world, the bounds rules that end it, the reward, and the coverage
//! at the report times. This is the only place that spells out the order of a control step
//! (world → coverage at the report times → reward → bounds, whose penalty replaces the reward → time
//! limit) and what ends an episode; the RL environment
//! ([`crate::env::CapsuleEnv`], which puts the actuator in front), `magscan eval` (through the
//! environment and [`crate::rollout`]) and `sim_node` (which gets the magnet pose over DDS) all drive
//! an [`Episode`].

use crate::env::RewardConfig;
use crate::world::{StepReport, World, CONTROL_DT};
use crate::Vec3;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Times at which coverage is reported, whole seconds of episode time (the paper's Table II).
pub const REPORT_TIMES_S: [u64; 3] = [60, 120, 150];

/// Why an episode ended. The string forms are what `/episode`'s `reason`, the eval JSON and the traces
/// carry.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EndReason {
    /// The episode ran its control steps.
    TimeLimit,
    /// The capsule moved faster than `RewardConfig::max_capsule_speed_mps` (it escaped control).
    CapsuleSpeed,
    /// The capsule's centre left the stomach (its grown bounding box, or the mesh).
    CapsuleBounds,
    /// The EPM went farther than `RewardConfig::magnet_bounds_m` from the stomach's centre.
    MagnetBounds,
    /// The node was asked to stop (sim_node only).
    Shutdown,
}

impl EndReason {
    /// Every reason, in declaration order.
    pub const ALL: [EndReason; 5] = [EndReason::TimeLimit, EndReason::CapsuleSpeed, EndReason::CapsuleBounds, EndReason::MagnetBounds, EndReason::Shutdown];

    /// The wire form: `time_limit`, `capsule_speed`, `capsule_bounds`, `magnet_bounds`, `shutdown`.
    pub fn as_str(self) -> &'static str {
        match self {
            EndReason::TimeLimit => "time_limit",
            EndReason::CapsuleSpeed => "capsule_speed",
            EndReason::CapsuleBounds => "capsule_bounds",
            EndReason::MagnetBounds => "magnet_bounds",
            EndReason::Shutdown => "shutdown",
        }
    }

    /// True for the bounds rules (Algorithm 2's "out of bounds", which the reward penalises).
    pub fn is_out_of_bounds(self) -> bool {
        matches!(self, EndReason::CapsuleSpeed | EndReason::CapsuleBounds | EndReason::MagnetBounds)
    }
}

impl std::fmt::Display for EndReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl std::str::FromStr for EndReason {
    type Err = crate::error::ParseError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        EndReason::ALL.into_iter().find(|r| r.as_str() == s).ok_or_else(|| crate::error::ParseError::EndReason(s.to_string()))
    }
}

/// The bounds rules of one stomach: [`Bounds::check`] after each step says whether the episode ends
/// there and why.
#[derive(Clone, Debug)]
pub struct Bounds {
    rules: RewardConfig,
    lo: Vec3,
    hi: Vec3,
}

impl Bounds {
    /// The rules of `rules` on the stomach of `world` (its mesh's bounding box).
    pub fn of(world: &World, rules: &RewardConfig) -> Bounds {
        let (lo, hi) = world.mesh().bounds();
        Bounds { rules: rules.clone(), lo, hi }
    }

    /// `capsule_speed` (faster than `max_capsule_speed_mps`), `capsule_bounds` (centre outside the
    /// bounding box grown by `capsule_bounds_margin_m`, or outside the stomach mesh), `magnet_bounds`
    /// (EPM farther than `magnet_bounds_m` from the box's centre on x or y), in that order; `None`
    /// while inside.
    pub fn check(&self, world: &World) -> Option<EndReason> {
        let rules = &self.rules;
        let s = world.capsule_state();
        if !(s.linvel.norm() <= rules.max_capsule_speed_mps) {
            return Some(EndReason::CapsuleSpeed);
        }
        let m = rules.capsule_bounds_margin_m;
        let p = s.position;
        let in_box = (0..3).all(|a| p[a] >= self.lo[a] - m && p[a] <= self.hi[a] + m);
        if !in_box || !world.contains(&p) {
            return Some(EndReason::CapsuleBounds);
        }
        let centre = (self.lo + self.hi) / 2.0;
        let g = world.magnet_position();
        if (g.x - centre.x).abs() > rules.magnet_bounds_m || (g.y - centre.y).abs() > rules.magnet_bounds_m {
            return Some(EndReason::MagnetBounds);
        }
        None
    }
}

/// Coverage at the [`REPORT_TIMES_S`], fed step by step. A time counts as reached by the first step
/// that ends at or after it; an episode that ends earlier keeps its final coverage for the later times.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ReportCoverage {
    at: [Option<f64>; REPORT_TIMES_S.len()],
}

impl ReportCoverage {
    /// Books the coverage (percent) after a step ending at `time_s` of episode time; returns the report
    /// times this step reached (`Some(t)` in the slot of each).
    pub fn record(&mut self, time_s: f64, coverage_pct: f64) -> [Option<u64>; REPORT_TIMES_S.len()] {
        let mut reached = [None; REPORT_TIMES_S.len()];
        for ((slot, t), hit) in self.at.iter_mut().zip(REPORT_TIMES_S).zip(&mut reached) {
            // A microsecond of slack: step k ends at k · 0.1 s, which f64 may put a hair before t.
            if slot.is_none() && time_s >= t as f64 - 1e-6 {
                *slot = Some(coverage_pct);
                *hit = Some(t);
            }
        }
        reached
    }

    /// The record of [`ReportCoverage::so_far`] (exact resume restores it).
    pub fn from_so_far(at: [Option<f64>; REPORT_TIMES_S.len()]) -> ReportCoverage {
        ReportCoverage { at }
    }

    /// Coverage at each report time so far (`None` for times not reached).
    pub fn so_far(&self) -> [Option<f64>; REPORT_TIMES_S.len()] {
        self.at
    }

    /// Coverage at each report time of an episode that ended with `final_pct`.
    pub fn finished(&self, final_pct: f64) -> [f64; REPORT_TIMES_S.len()] {
        self.at.map(|c| c.unwrap_or(final_pct))
    }

    /// [`ReportCoverage::finished`] keyed by the time in seconds ("60", "120", "150"), as the JSON
    /// reports carry it.
    pub fn finished_map(&self, final_pct: f64) -> BTreeMap<String, f64> {
        REPORT_TIMES_S.iter().map(|t| t.to_string()).zip(self.finished(final_pct)).collect()
    }
}

/// What one [`Episode::step_with_magnet`] did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Outcome {
    /// The world's report (coverage, gain, time).
    pub report: StepReport,
    /// Algorithm 2's reward for the step.
    pub reward: f64,
    /// Why the episode ended with this step, if it did.
    pub end: Option<EndReason>,
}

/// One episode at a time on a world: reset, then step until [`Outcome::end`] says it is over. [`Clone`]
/// copies the episode in progress (see [`World`]).
#[derive(Clone)]
pub struct Episode {
    world: World,
    rules: RewardConfig,
    bounds: Bounds,
    max_steps: u64,
    end_on_bounds: bool,
    report: ReportCoverage,
}

impl Episode {
    /// Episodes of at most `max_steps` control steps on `world`, rewarded and bounded by `rules`.
    pub fn new(world: World, rules: RewardConfig, max_steps: u64) -> Episode {
        let bounds = Bounds::of(&world, &rules);
        Episode { world, rules, bounds, max_steps, end_on_bounds: true, report: ReportCoverage::default() }
    }

    /// Whether leaving the bounds ends the episode (default true; `false` runs every episode to its
    /// time limit, the reward still penalising the steps outside).
    pub fn with_end_on_bounds(mut self, end_on_bounds: bool) -> Episode {
        self.end_on_bounds = end_on_bounds;
        self
    }

    /// Starts an episode from `seed` (`World::reset`).
    pub fn reset(&mut self, seed: u64) {
        self.world.reset(seed);
        self.report = ReportCoverage::default();
    }

    /// One control step with the magnet moving to `magnet` (m): the world, then the bounds, the reward
    /// and the time limit.
    pub fn step_with_magnet(&mut self, magnet: Vec3) -> Outcome {
        let report = self.world.step_with_magnet(magnet);
        self.report.record(report.time_s, report.coverage_pct);
        let r = &self.rules;
        let mut reward = r.coverage_reward(report.gain_pct, report.coverage_pct - report.gain_pct);
        let mut end = self.bounds.check(&self.world);
        if end.is_some() {
            reward = r.out_of_bounds_penalty;
            if !self.end_on_bounds {
                end = None;
            }
        }
        if end.is_none() && self.world.steps() >= self.max_steps {
            end = Some(EndReason::TimeLimit);
        }
        Outcome { report, reward, end }
    }

    /// The world.
    pub fn world(&self) -> &World {
        &self.world
    }

    /// The world, to change (a model's miscalibration: [`World::scale_epm_moment`]).
    pub fn world_mut(&mut self) -> &mut World {
        &mut self.world
    }

    /// Control steps per episode.
    pub fn max_steps(&self) -> u64 {
        self.max_steps
    }

    /// Episode length, s.
    pub fn duration_s(&self) -> f64 {
        self.max_steps as f64 * CONTROL_DT
    }

    /// Coverage at the report times reached so far in this episode.
    pub fn report_coverage(&self) -> &ReportCoverage {
        &self.report
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_relative_reward_pays_for_a_share_of_what_was_unseen() {
        let paper = RewardConfig::default();
        let relative = RewardConfig { gain_relative_to_unseen: true, ..RewardConfig::default() };
        // From nothing seen, both are 0.1 per point.
        assert_eq!(relative.coverage_reward(2.0, 0.0), paper.coverage_reward(2.0, 0.0));
        // Half of the remaining 4 points at 96 %: as much as 50 points from 0.
        assert!((relative.coverage_reward(2.0, 96.0) - paper.coverage_reward(50.0, 0.0)).abs() < 1e-12);
        assert!((paper.coverage_reward(2.0, 96.0) - 0.2).abs() < 1e-12);
        // Gains below the threshold are idle either way; the factor stops growing below 1 % unseen.
        assert_eq!(relative.coverage_reward(0.01, 90.0), paper.idle_penalty);
        assert_eq!(relative.coverage_reward(0.5, 99.8), relative.coverage_reward(0.5, 99.0));
    }

    #[test]
    fn end_reasons_round_trip_through_their_wire_form() {
        for r in EndReason::ALL {
            assert_eq!(r.as_str().parse::<EndReason>(), Ok(r));
            assert_eq!(serde_json::to_value(r).unwrap(), serde_json::Value::String(r.as_str().into()));
        }
        assert!("out_of_time".parse::<EndReason>().is_err());
    }

    #[test]
    fn report_coverage_books_the_first_step_at_or_after_each_time_and_the_final_value_after_an_early_end() {
        let mut r = ReportCoverage::default();
        let mut reached = Vec::new();
        for k in 1..=1300u64 {
            // Times as the world computes them: k · 0.1.
            reached.extend(r.record(k as f64 * CONTROL_DT, k as f64 / 100.0).into_iter().flatten().map(|t| (k, t)));
        }
        assert_eq!(reached, vec![(600, 60), (1200, 120)]);
        assert_eq!(r.finished(13.0), [6.0, 12.0, 13.0]);
        assert_eq!(r.finished_map(13.0)["150"], 13.0);
    }
}
