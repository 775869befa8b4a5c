//! Running a policy through whole capsule episodes: coverage at given times, the per-step trace, and
//! the summary `magscan eval` prints.

use crate::baselines::Policy;
use crate::env::{CapsuleEnv, Environment};
pub use crate::episode::REPORT_TIMES_S;
use crate::episode::EndReason;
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

impl TraceRow {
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
}

/// Runs one episode of `policy` from `seed`; calls `on_step` with every step's trace row.
pub fn run_episode(env: &mut CapsuleEnv, policy: &mut dyn Policy, seed: u64, mut on_step: impl FnMut(&TraceRow)) -> EpisodeResult {
    let mut obs = env.reset(seed);
    policy.reset(seed);
    let mut total_reward = 0.0;
    loop {
        let action = policy.act(&obs);
        let step = env.step(&action);
        total_reward += step.reward as f64;
        let w = env.world();
        let state = w.capsule_state();
        let (cam, q) = state.camera_pose();
        let qq = q.quaternion();
        let m = w.magnet_position();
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
            return EpisodeResult { coverage_at, final_coverage, steps: w.steps(), reason, total_reward };
        }
    }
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
