//! The errors of configuration checks and of name parsing; each renders as the one-line message a user sees.

/// An invalid configuration value (physics, actuator or world); names the first bad value.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// A value that must be finite and positive is not.
    #[error("{section}.{name} must be a positive number, got {value}")]
    NotPositive {
        /// The config section (`physics`, `actuator`).
        section: &'static str,
        /// The field.
        name: &'static str,
        /// The value given.
        value: f64,
    },
    /// A value that must be finite and non-negative is not.
    #[error("{section}.{name} must be a non-negative number, got {value}")]
    Negative {
        /// The config section (`physics`, `actuator`).
        section: &'static str,
        /// The field.
        name: &'static str,
        /// The value given.
        value: f64,
    },
    /// A count that must be at least 1 is 0.
    #[error("{section} {name} must be at least 1")]
    ZeroCount {
        /// The config section (`planner`).
        section: &'static str,
        /// The field.
        name: &'static str,
    },
    /// `actuator.gap_m` or `actuator.fixed_z_m` is not finite.
    #[error("actuator.gap_m and fixed_z_m must be finite")]
    ActuatorHeightNotFinite,
    /// An actuator workspace axis is empty or not finite.
    #[error("actuator workspace axis {0} is empty or not finite")]
    WorkspaceAxis(usize),
    /// A magnetic moment is not finite.
    #[error("physics magnetic moments must be finite")]
    MomentNotFinite,
    /// The capsule is shorter than it is wide.
    #[error("physics.capsule_length_m must be at least capsule_diameter_m")]
    CapsuleTooShort,
    /// `physics.substeps` is out of range.
    #[error("physics.substeps must be in 1..=10000, got {0}")]
    Substeps(usize),
    /// The physics engine refused the stomach mesh.
    #[error("stomach mesh rejected by the physics engine: {0}")]
    PhysicsMesh(rapier3d::parry::shape::TriMeshBuilderError),
    /// `start_jitter_m` is negative or not finite.
    #[error("start_jitter_m must be a non-negative number, got {0}")]
    StartJitter(f64),
    /// No interior point is far enough from the wall to start the capsule.
    #[error("the stomach has no room for the capsule (no interior point {clearance_mm:.1} mm from the wall)")]
    NoRoom {
        /// The clearance needed, mm.
        clearance_mm: f64,
    },
}

/// A name or spec that does not parse (command-line flags, config values).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum ParseError {
    /// Not a camera preset.
    #[error("unknown camera preset '{0}' (use vrcaps or pillcam)")]
    CameraPreset(String),
    /// Not an observation set.
    #[error("unknown observation set '{0}' (use paper, extended or relative)")]
    ObsSet(String),
    /// Not an end reason.
    #[error("unknown end reason `{0}`")]
    EndReason(String),
    /// `family:[FORM:]SEED` with an unknown form or a seed that is not a number.
    #[error("bad stomach family '{spec}' (use family:SEED or family:FORM:SEED, FORM one of j, bean, cascade)")]
    StomachFamily {
        /// The whole spec.
        spec: String,
    },
    /// `builtin:SEED` with a seed that is not a number.
    #[error("bad stomach seed '{seed}' in '{spec}'")]
    StomachSeed {
        /// The seed text.
        seed: String,
        /// The whole spec.
        spec: String,
    },
    /// Not `constant:AX,AY` with two numbers.
    #[error("policy `{0}`: expected constant:AX,AY with two numbers")]
    ConstantPolicy(String),
}
