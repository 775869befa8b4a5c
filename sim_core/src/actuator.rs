//! The EPM actuator model: the one place where the magnet's velocity, acceleration and workspace limits
//! are enforced. Shared by the in-process environment and `magnet_actuator_node`.

use crate::Vec3;
use serde::{Deserialize, Serialize};

/// How the magnet's height is chosen.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum HeightMode {
    /// Hold `gap_m` vertically above the capsule's centre (as VR-Caps does), within the z workspace.
    Gap,
    /// Keep the magnet at a fixed height `fixed_z_m`.
    Fixed,
}

/// Limits and height regulation of the EPM actuator (SI).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ActuatorConfig {
    /// Largest horizontal speed, m/s (the policy's action ±1 maps to ±max_speed per axis, then the norm is clamped).
    pub max_speed_mps: f64,
    /// Largest horizontal acceleration, m/s².
    pub max_accel_mps2: f64,
    /// Height regulation mode.
    pub height_mode: HeightMode,
    /// Vertical gap held above the capsule centre in `Gap` mode, m.
    pub gap_m: f64,
    /// Magnet height in `Fixed` mode, m (world frame).
    pub fixed_z_m: f64,
    /// Largest vertical speed of the height regulation, m/s.
    pub max_vertical_speed_mps: f64,
    /// Workspace lower corner (x, y, z), m.
    pub workspace_min: [f64; 3],
    /// Workspace upper corner (x, y, z), m.
    pub workspace_max: [f64; 3],
    /// `Gap` mode, lift-off damping, s: while the capsule rises faster than `lift_deadband_mps`, the gap
    /// target grows by this times the excess rise speed. The pull grows as the gap shrinks (≈ 1/gap⁴:
    /// 15 mN at 70 mm, 20 mN at 65 mm against the capsule's 15.5 mN net weight), so a capsule that lifts
    /// off the floor of a tall stomach runs away towards the magnet unless the magnet backs off early.
    /// 0 turns it off.
    #[serde(default)]
    pub lift_gain_s: f64,
    /// Rise speed below which lift-off damping does nothing, m/s.
    #[serde(default)]
    pub lift_deadband_mps: f64,
}

impl ActuatorConfig {
    /// Checks every limit is finite and in range and the workspace is not empty; names the first bad value.
    /// The one check of an actuator config, used by the world and by `magnet_actuator_node`.
    pub fn check(&self) -> Result<(), crate::error::ConfigError> {
        let a = self;
        let vals = [
            ("max_speed_mps", a.max_speed_mps),
            ("max_accel_mps2", a.max_accel_mps2),
            ("max_vertical_speed_mps", a.max_vertical_speed_mps),
        ];
        for (n, v) in vals {
            if !(v.is_finite() && v > 0.0) {
                return Err(crate::error::ConfigError::NotPositive { section: "actuator", name: n, value: v });
            }
        }
        if !a.gap_m.is_finite() || !a.fixed_z_m.is_finite() {
            return Err(crate::error::ConfigError::ActuatorHeightNotFinite);
        }
        for (n, v) in [("lift_gain_s", a.lift_gain_s), ("lift_deadband_mps", a.lift_deadband_mps)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(crate::error::ConfigError::Negative { section: "actuator", name: n, value: v });
            }
        }
        for i in 0..3 {
            if !(a.workspace_min[i].is_finite() && a.workspace_max[i].is_finite() && a.workspace_min[i] <= a.workspace_max[i]) {
                return Err(crate::error::ConfigError::WorkspaceAxis(i));
            }
        }
        Ok(())
    }
}

/// The magnet's kinematic state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MagnetState {
    /// Position of the dipole centre, m.
    pub position: Vec3,
    /// Velocity, m/s.
    pub velocity: Vec3,
}

/// Why a command was not applied as given.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CommandIssue {
    /// A component was NaN or infinite; the magnet was commanded to stop instead.
    NotFinite,
}

/// The EPM actuator: state plus limits; `advance` is the only way the magnet moves.
#[derive(Clone, Debug)]
pub struct Actuator {
    /// Limits and height regulation.
    pub config: ActuatorConfig,
    /// Current state.
    pub state: MagnetState,
    /// The capsule height of the previous `advance` (its rise speed drives lift-off damping).
    last_capsule_z: Option<f64>,
}

impl Actuator {
    /// An actuator at `position` (clamped into the workspace), at rest.
    pub fn new(config: ActuatorConfig, position: Vec3) -> Self {
        let position = clamp_to_workspace(&config, position);
        Actuator { config, state: MagnetState { position, velocity: Vec3::zeros() }, last_capsule_z: None }
    }

    /// Advances by `dt` s towards the commanded horizontal velocity `cmd_xy` (m/s), respecting speed,
    /// acceleration and workspace limits, and regulating the height against `capsule_z` (m).
    /// A non-finite command stops the magnet (decelerating within limits) and is reported.
    pub fn advance(&mut self, cmd_xy: [f64; 2], capsule_z: f64, dt: f64) -> Result<(), CommandIssue> {
        let finite = cmd_xy.iter().all(|c| c.is_finite());
        let cmd = if finite { cmd_xy } else { [0.0, 0.0] };
        let c = &self.config;
        // Speed limit on the horizontal norm (keeps direction).
        let mut target = nalgebra::Vector2::new(cmd[0], cmd[1]);
        let speed = target.norm();
        if speed > c.max_speed_mps {
            target *= c.max_speed_mps / speed;
        }
        // Acceleration limit on the velocity change.
        let current = nalgebra::Vector2::new(self.state.velocity.x, self.state.velocity.y);
        let mut dv = target - current;
        let max_dv = c.max_accel_mps2 * dt;
        if dv.norm() > max_dv {
            dv *= max_dv / dv.norm();
        }
        let v = current + dv;
        let mut p = self.state.position;
        p.x += v.x * dt;
        p.y += v.y * dt;
        // Height regulation, rate limited.
        let rise_mps = self.last_capsule_z.map(|z0| (capsule_z - z0) / dt).unwrap_or(0.0);
        self.last_capsule_z = Some(capsule_z);
        let z_target = match c.height_mode {
            HeightMode::Gap => capsule_z + c.gap_m + c.lift_gain_s * (rise_mps - c.lift_deadband_mps).max(0.0),
            HeightMode::Fixed => c.fixed_z_m,
        };
        let max_dz = c.max_vertical_speed_mps * dt;
        let dz = (z_target - p.z).clamp(-max_dz, max_dz);
        p.z += dz;
        let clamped = clamp_to_workspace(c, p);
        // Velocity is what actually happened (a wall of the workspace stops that axis).
        self.state.velocity = (clamped - self.state.position) / dt;
        self.state.position = clamped;
        if finite { Ok(()) } else { Err(CommandIssue::NotFinite) }
    }
}

fn clamp_to_workspace(c: &ActuatorConfig, p: Vec3) -> Vec3 {
    Vec3::new(
        p.x.clamp(c.workspace_min[0], c.workspace_max[0]),
        p.y.clamp(c.workspace_min[1], c.workspace_max[1]),
        p.z.clamp(c.workspace_min[2], c.workspace_max[2]),
    )
}
