//! The frontier seeker (issue 9): a scripted controller that is **not privileged**, and a stall fallback
//! for a policy.
//!
//! It drives the magnet above the [`Frontier`], the unseen vertex nearest to the capsule, and gives a
//! frontier up (with the unseen vertices around it) once the magnet is there and nothing new has come
//! into view in [`REVIEW_STEPS`] control steps, as the planner does, but without simulating anything:
//! it reads the scan (the mesh), the coverage map, the capsule's position and the magnet's, all of which
//! a real system has (the coverage map from the capsule's poses and the camera model, as the `frontier`
//! observation assumes).
//!
//! With a policy it is a **stall fallback**: the policy acts while coverage grows; when it has grown
//! less than [`StallConfig::stall_gain_pct`] in [`StallConfig::window_steps`], the seeker drives until
//! coverage has grown [`StallConfig::resume_gain_pct`], and the policy acts again. Learned policies
//! mostly lose by stalling, circling where everything is seen (docs/RESULTS.md, "Stop 37").

use crate::baselines::Policy;
use crate::env::CapsuleEnv;
use crate::error::ConfigError;
use crate::planner::{towards, Frontier, MIN_GAIN_PCT};
use std::collections::VecDeque;

/// Control steps between two looks at the frontier (0.5 s, the planner's replanning interval).
pub const REVIEW_STEPS: usize = crate::planner::DEFAULT_REPLAN_STEPS;
/// Default stall window, control steps (3 s).
pub const DEFAULT_WINDOW_STEPS: usize = 30;
/// Default stall: less than this coverage gain (percentage points) in the window.
pub const DEFAULT_STALL_GAIN_PCT: f64 = 0.1;
/// Default resume: the policy acts again once the seeker has gained this much (percentage points).
pub const DEFAULT_RESUME_GAIN_PCT: f64 = 0.5;

/// When a policy counts as stalled and when it takes over again.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct StallConfig {
    /// Window over which the coverage gain is measured, control steps.
    pub window_steps: usize,
    /// A gain below this (percentage points) over the window is a stall.
    pub stall_gain_pct: f64,
    /// The seeker hands back once it has gained this much (percentage points) since it took over.
    pub resume_gain_pct: f64,
}

impl Default for StallConfig {
    fn default() -> Self {
        StallConfig { window_steps: DEFAULT_WINDOW_STEPS, stall_gain_pct: DEFAULT_STALL_GAIN_PCT, resume_gain_pct: DEFAULT_RESUME_GAIN_PCT }
    }
}

impl StallConfig {
    /// Checks the window is at least one step and both gains are finite and positive.
    pub fn check(&self) -> Result<(), ConfigError> {
        if self.window_steps == 0 {
            return Err(ConfigError::ZeroCount { section: "stall", name: "window_steps" });
        }
        for (name, v) in [("stall_gain_pct", self.stall_gain_pct), ("resume_gain_pct", self.resume_gain_pct)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(ConfigError::NotPositive { section: "stall", name, value: v });
            }
        }
        Ok(())
    }
}

/// What the seeker did so far (kept across episodes).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct SeekerStats {
    /// Control steps acted.
    pub control_steps: u64,
    /// Control steps the seeker drove (all of them without a policy).
    pub seeker_steps: u64,
    /// Times the policy stalled and the seeker took over.
    pub takeovers: u64,
    /// Frontiers given up.
    pub frontiers_given_up: u64,
}

impl std::ops::AddAssign<&SeekerStats> for SeekerStats {
    /// Adds another run's counts (several worlds of one evaluation).
    fn add_assign(&mut self, o: &SeekerStats) {
        self.control_steps += o.control_steps;
        self.seeker_steps += o.seeker_steps;
        self.takeovers += o.takeovers;
        self.frontiers_given_up += o.frontiers_given_up;
    }
}

/// The frontier seeker, alone or as a policy's stall fallback (see the module docs).
pub struct Seeker {
    policy: Option<Box<dyn Policy>>,
    stall: StallConfig,
    frontier: Frontier,
    /// Coverage (percent) at the last `window_steps + 1` steps while the policy drives.
    recent: VecDeque<f64>,
    /// Coverage when the seeker took over; `None` while the policy drives.
    took_over_at: Option<f64>,
    /// The frontier waypoint and the coverage when it was chosen.
    target: Option<[f64; 2]>,
    target_coverage: f64,
    review_in: usize,
    stats: SeekerStats,
}

impl Seeker {
    /// The seeker alone: it drives every step.
    pub fn alone() -> Seeker {
        Seeker::build(None, StallConfig::default())
    }

    /// `policy` with the seeker as its stall fallback (refused when `stall` is not valid).
    pub fn fallback_for(policy: Box<dyn Policy>, stall: StallConfig) -> Result<Seeker, ConfigError> {
        stall.check()?;
        Ok(Seeker::build(Some(policy), stall))
    }

    fn build(policy: Option<Box<dyn Policy>>, stall: StallConfig) -> Seeker {
        Seeker {
            policy,
            stall,
            frontier: Frontier::default(),
            recent: VecDeque::new(),
            took_over_at: None,
            target: None,
            target_coverage: 0.0,
            review_in: 0,
            stats: SeekerStats::default(),
        }
    }

    /// `frontier`, or `frontier+NAME` with the policy's name.
    pub fn name(&self) -> String {
        match &self.policy {
            None => "frontier".to_string(),
            Some(p) => format!("{}+frontier", p.name()),
        }
    }

    /// What it did so far.
    pub fn stats(&self) -> &SeekerStats {
        &self.stats
    }

    /// Starts an episode: the policy drives first, nothing is given up.
    pub fn reset(&mut self, seed: u64) {
        if let Some(p) = &mut self.policy {
            p.reset(seed);
        }
        self.frontier.reset();
        self.recent.clear();
        self.took_over_at = None;
        self.target = None;
        self.review_in = 0;
    }

    /// The action for the environment's state; `obs` is its observation (for the policy).
    pub fn act(&mut self, env: &CapsuleEnv, obs: &[f32]) -> Vec<f32> {
        self.stats.control_steps += 1;
        let coverage = env.world().coverage().percent();
        if self.policy.is_some() && self.took_over_at.is_none() {
            self.recent.push_back(coverage);
            if self.recent.len() > self.stall.window_steps + 1 {
                self.recent.pop_front();
            }
            let stalled = self.recent.len() > self.stall.window_steps && coverage - self.recent[0] < self.stall.stall_gain_pct;
            if !stalled {
                return self.policy.as_mut().map(|p| p.act(obs)).unwrap_or_default();
            }
            self.stats.takeovers += 1;
            self.took_over_at = Some(coverage);
            self.target = None;
            self.review_in = 0;
        }
        if let Some(start) = self.took_over_at {
            if coverage - start >= self.stall.resume_gain_pct {
                self.took_over_at = None;
                self.recent.clear();
                self.recent.push_back(coverage);
                return self.policy.as_mut().map(|p| p.act(obs)).unwrap_or_default();
            }
        }
        self.stats.seeker_steps += 1;
        if self.review_in == 0 {
            // Nothing new since the last look: a frontier the magnet has reached is given up.
            let give_up = self.target.is_some() && coverage - self.target_coverage < MIN_GAIN_PCT;
            let before = self.frontier.given_up_count();
            self.target = self.frontier.target(env.world(), give_up);
            self.stats.frontiers_given_up += self.frontier.given_up_count() - before;
            self.target_coverage = coverage;
            self.review_in = REVIEW_STEPS;
        }
        self.review_in -= 1;
        match self.target {
            Some(w) => towards(env, w).to_vec(),
            None => vec![0.0, 0.0],
        }
    }
}
