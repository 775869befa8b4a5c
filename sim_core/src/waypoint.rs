//! Waypoint actions (extension, issue 9): the policy names where the magnet should go, in units of the
//! stomach's extent, and a fixed controller drives it there at full speed, as the lawnmower drives to its
//! own waypoints ([`crate::baselines::action_towards`]).
//!
//! Why: the generalist's velocity actions circle, so the capsule passes the ends of a long stomach looking
//! sideways, while the lawnmower's straight drives look into the end caps (docs/RESULTS.md, stop 31). A
//! waypoint is one decision for a whole drive ("go to the far end"), decisions come every
//! `hold_steps` control steps (a shorter horizon for credit assignment), and a waypoint in units of the
//! extent means the same place in every stomach size.
//!
//! The action a ∈ [-1, 1]² maps to the magnet target (relative to the stomach's centre, m)
//! a · (half-extent + [`SWEEP_MARGIN_M`]) per horizontal axis: ±1 is the lawnmower's sweep edge. The target
//! is kept [`BOUND_CLEARANCE_M`] inside the magnet's bound. Everything is read from the relative
//! observation ([`layout::EXTENT`], [`layout::MAGNET_IN_STOMACH`]), so the environment, `magscan eval`
//! and policy_node drive alike, bit for bit.
//!
//! The same [`WaypointDriver`] runs inside [`crate::env::CapsuleEnv`] for training (one environment step =
//! `hold_steps` control steps) and beside a trained policy for acting (the policy is asked every
//! `hold_steps` control steps; in between the driver steers), so both see the same states.

use crate::baselines::{action_towards, SWEEP_MARGIN_M};
use crate::env::layout;

/// The target is kept this far inside the magnet's bound (`RewardConfig::magnet_bounds_m`), m, so that a
/// drive to the edge does not end the episode on the bound.
pub const BOUND_CLEARANCE_M: f64 = 0.005;

/// The magnet is at its target when this close, m (the lawnmower's tolerance).
pub const REACHED_M: f64 = 0.001;

/// The controller between decisions (module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct WaypointDriver {
    hold_steps: u64,
    max_speed_mps: f64,
    bound_m: f64,
    /// Control steps driven since the episode began.
    steps: u64,
    /// The current target, relative to the stomach's centre, m.
    target: [f64; 2],
}

impl WaypointDriver {
    /// A driver that takes a decision every `hold_steps` (≥ 1) control steps, for an actuator of top speed
    /// `max_speed_mps` and a magnet bound of `magnet_bound_m` from the stomach's centre per axis.
    pub fn new(hold_steps: u64, max_speed_mps: f64, magnet_bound_m: f64) -> WaypointDriver {
        WaypointDriver { hold_steps: hold_steps.max(1), max_speed_mps, bound_m: (magnet_bound_m - BOUND_CLEARANCE_M).max(0.0), steps: 0, target: [0.0; 2] }
    }

    /// Control steps per decision.
    pub fn hold_steps(&self) -> u64 {
        self.hold_steps
    }

    /// Starts an episode.
    pub fn reset(&mut self) {
        self.steps = 0;
        self.target = [0.0; 2];
    }

    /// Whether the next control step begins with a decision.
    pub fn wants_decision(&self) -> bool {
        self.steps.is_multiple_of(self.hold_steps)
    }

    /// Takes the decision `action` (a waypoint in units of the extent) on the relative observation `obs`.
    pub fn decide(&mut self, action: &[f32], obs: &[f32]) {
        let extent = &obs[layout::EXTENT];
        self.target = std::array::from_fn(|axis| {
            let a = action.get(axis).copied().filter(|a| a.is_finite()).unwrap_or(0.0).clamp(-1.0, 1.0) as f64;
            (a * (extent[axis] as f64 + SWEEP_MARGIN_M)).clamp(-self.bound_m, self.bound_m)
        });
    }

    /// The target, relative to the stomach's centre, m.
    pub fn target(&self) -> [f64; 2] {
        self.target
    }

    /// The magnet-velocity action ([-1, 1]², as [`crate::env::action_to_velocity`] reads it) for this
    /// control step on the relative observation `obs`, and counts the step.
    pub fn velocity_action(&mut self, obs: &[f32]) -> [f32; 2] {
        self.steps += 1;
        let magnet = &obs[layout::MAGNET_IN_STOMACH];
        let (dx, dy) = (self.target[0] - magnet[0] as f64, self.target[1] - magnet[1] as f64);
        let d = (dx * dx + dy * dy).sqrt();
        if d <= REACHED_M {
            return [0.0; 2];
        }
        action_towards(dx, dy, d, self.max_speed_mps)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn obs_with(extent: [f32; 3], magnet: [f32; 3]) -> Vec<f32> {
        let mut obs = vec![0.0; layout::RANGES.end];
        obs[layout::EXTENT].copy_from_slice(&extent);
        obs[layout::MAGNET_IN_STOMACH].copy_from_slice(&magnet);
        obs
    }

    #[test]
    fn a_waypoint_is_a_place_in_units_of_the_extent_driven_to_at_full_speed_and_held() {
        let mut d = WaypointDriver::new(3, 0.02, 0.15);
        let obs = obs_with([0.05, 0.02, 0.03], [0.0, 0.0, 0.2]);
        assert!(d.wants_decision());
        d.decide(&[1.0, -0.5], &obs);
        let [tx, ty] = d.target();
        assert!((tx - 0.08).abs() < 1e-6 && (ty + 0.025).abs() < 1e-6, "{tx} {ty}");
        // Full speed towards it: the action has unit length.
        let a = d.velocity_action(&obs);
        assert!(((a[0] * a[0] + a[1] * a[1]).sqrt() - 1.0).abs() < 1e-5 && a[0] > 0.0 && a[1] < 0.0, "{a:?}");
        assert!(!d.wants_decision());
        d.velocity_action(&obs);
        d.velocity_action(&obs);
        assert!(d.wants_decision(), "a decision every 3 control steps");
        // Beyond the bound, and NaN: clamped, and 0.
        d.decide(&[f32::NAN, -9.0], &obs_with([0.2, 0.2, 0.1], [0.0; 3]));
        let [tx, ty] = d.target();
        assert!(tx == 0.0 && (ty + 0.145).abs() < 1e-12, "{tx} {ty}");
        // At the target: stop.
        let at = obs_with([0.2, 0.2, 0.1], [0.0, -0.145, 0.2]);
        assert_eq!(d.velocity_action(&at), [0.0, 0.0]);
    }
}
