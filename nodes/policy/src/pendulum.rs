//! Pendulum-v1 with gymnasium's exact dynamics, reward, limits, random start and 200-step limit
//! (gymnasium/envs/classic_control/pendulum.py, `TimeLimit(max_episode_steps=200)`).
//!
//! The action is in [-1, 1] and maps linearly to the torque range [-2, 2] N·m, as Stable-Baselines3
//! rescales a squashed action to the action space.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sim_core::env::{Environment, Step, StepInfo};

/// Maximum angular speed, rad/s (gymnasium `max_speed = 8`).
pub const MAX_SPEED: f64 = 8.0;
/// Maximum torque, N·m (gymnasium `max_torque = 2.0`).
pub const MAX_TORQUE: f64 = 2.0;
/// Time step, s (gymnasium `dt = 0.05`).
pub const DT: f64 = 0.05;
/// Gravity, m/s² (gymnasium's default `g = 10.0`).
pub const GRAVITY: f64 = 10.0;
/// Mass, kg (gymnasium `m = 1.0`).
pub const MASS: f64 = 1.0;
/// Length, m (gymnasium `l = 1.0`).
pub const LENGTH: f64 = 1.0;
/// Episode length (gymnasium registers Pendulum-v1 with `max_episode_steps=200`).
pub const MAX_EPISODE_STEPS: u32 = 200;

/// The pendulum swing-up task.
#[derive(Clone, Debug)]
pub struct Pendulum {
    theta: f64,
    theta_dot: f64,
    steps: u32,
}

impl Default for Pendulum {
    fn default() -> Self {
        Self::new()
    }
}

/// Wraps an angle to [-π, π) like gymnasium's `angle_normalize` (Python's modulo is non-negative).
pub fn angle_normalize(x: f64) -> f64 {
    use std::f64::consts::PI;
    (x + PI).rem_euclid(2.0 * PI) - PI
}

impl Pendulum {
    /// A pendulum hanging down at rest (call `reset` before stepping).
    pub fn new() -> Self {
        Pendulum { theta: std::f64::consts::PI, theta_dot: 0.0, steps: 0 }
    }

    /// Sets the state (for tests).
    pub fn set_state(&mut self, theta: f64, theta_dot: f64) {
        self.theta = theta;
        self.theta_dot = theta_dot;
        self.steps = 0;
    }

    /// (θ, θ̇).
    pub fn state(&self) -> (f64, f64) {
        (self.theta, self.theta_dot)
    }

    fn observation(&self) -> Vec<f32> {
        vec![self.theta.cos() as f32, self.theta.sin() as f32, self.theta_dot as f32]
    }
}

impl Environment for Pendulum {
    fn obs_dim(&self) -> usize {
        3
    }

    fn action_dim(&self) -> usize {
        1
    }

    fn reset(&mut self, seed: u64) -> Vec<f32> {
        // gymnasium: high = [π, 1]; state = uniform(-high, high).
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        self.theta = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
        self.theta_dot = rng.random_range(-1.0..1.0);
        self.steps = 0;
        self.observation()
    }

    fn step(&mut self, action: &[f32]) -> Step {
        let u = (f64::from(action[0]).clamp(-1.0, 1.0) * MAX_TORQUE).clamp(-MAX_TORQUE, MAX_TORQUE);
        let (th, thdot) = (self.theta, self.theta_dot);
        let cost = angle_normalize(th).powi(2) + 0.1 * thdot.powi(2) + 0.001 * u.powi(2);
        let new_thdot = (thdot
            + (3.0 * GRAVITY / (2.0 * LENGTH) * th.sin() + 3.0 / (MASS * LENGTH * LENGTH) * u) * DT)
            .clamp(-MAX_SPEED, MAX_SPEED);
        self.theta = th + new_thdot * DT;
        self.theta_dot = new_thdot;
        self.steps += 1;
        let truncated = self.steps >= MAX_EPISODE_STEPS;
        Step {
            obs: self.observation(),
            reward: -cost as f32,
            terminated: false,
            truncated,
            info: StepInfo {
                time_s: f64::from(self.steps) * DT,
                coverage_pct: 0.0,
                reason: truncated.then_some(sim_core::env::EndReason::TimeLimit),
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_step_matches_gymnasium_formula() {
        let mut p = Pendulum::new();
        p.set_state(0.5, -0.3);
        let s = p.step(&[0.25]); // torque 0.5 N·m
        let u = 0.5;
        let cost = 0.25 + 0.1 * 0.09 + 0.001 * u * u;
        let thdot = -0.3 + (15.0 * 0.5f64.sin() + 3.0 * u) * 0.05;
        assert!((s.reward as f64 + cost).abs() < 1e-6);
        let (th, w) = p.state();
        assert!((w - thdot).abs() < 1e-12);
        assert!((th - (0.5 + thdot * 0.05)).abs() < 1e-12);
        assert_eq!(s.obs.len(), 3);
    }

    #[test]
    fn speed_is_clipped_and_episode_truncates_at_200() {
        let mut p = Pendulum::new();
        p.reset(3);
        for k in 0..200 {
            let s = p.step(&[1.0]);
            assert!(p.state().1.abs() <= MAX_SPEED);
            assert_eq!(s.truncated, k == 199);
            assert!(!s.terminated);
        }
    }

    #[test]
    fn angle_normalize_wraps_like_python_modulo() {
        assert!((angle_normalize(3.0 * std::f64::consts::PI) + std::f64::consts::PI).abs() < 1e-12);
        assert!((angle_normalize(-0.5) + 0.5).abs() < 1e-12);
    }
}
