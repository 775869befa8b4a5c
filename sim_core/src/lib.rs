//! The magscan world: a stomach mesh, a magnetic capsule dragged by an external permanent magnet (EPM),
//! the capsule camera's coverage of the stomach wall, and the reinforcement-learning environment.
//!
//! Units are SI everywhere (m, kg, s, rad, N, T, A·m²); world frame z up (REP-103), gravity (0, 0, −9.81).
//! Internal math is `nalgebra` f64; rapier/parry (glam, f32) are only touched in [`physics`].
#![warn(missing_docs)]

pub mod actuator;
pub mod baselines;
pub mod camera;
pub mod constants;
pub mod contact;
pub mod coverage;
pub mod env;
pub mod episode;
pub mod error;
pub mod magnetics;
pub mod mesh;
pub mod physics;
pub mod planner;
pub mod rollout;
pub mod seeker;
pub mod stomach;
pub mod waypoint;
pub mod world;

pub use nalgebra::{UnitQuaternion, Vector3};

/// A 3-vector in metres (or any SI quantity), f64.
pub type Vec3 = Vector3<f64>;
