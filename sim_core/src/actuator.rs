//! The EPM actuator model: the one place where the magnet's velocity, acceleration and workspace limits
//! are enforced. Shared by the in-process environment and `magnet_actuator_node`.

use crate::Vec3;
use serde::{Deserialize, Serialize};

/// How the magnet's height is chosen.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HeightMode {
    /// Hold `gap_m` vertically above the capsule's centre (as VR-Caps does), within the z workspace.
    Gap,
    /// Keep the magnet at a fixed height `fixed_z_m`.
    Fixed,
}

/// Limits and height regulation of the EPM actuator (SI).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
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
}

impl Actuator {
    /// An actuator at `position` (clamped into the workspace), at rest.
    pub fn new(config: ActuatorConfig, position: Vec3) -> Self {
        let position = clamp_to_workspace(&config, position);
        Actuator { config, state: MagnetState { position, velocity: Vec3::zeros() } }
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
        let z_target = match c.height_mode {
            HeightMode::Gap => capsule_z + c.gap_m,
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
