//! The capsule camera: presets and where it sits on the capsule.
//!
//! Capsule frame: origin at the capsule's centre of mass, +z along the long axis towards the camera dome.
//! The optical centre is on that axis at the dome's apex, [`OPTICAL_CENTRE_OFFSET_M`] = 13 mm from the centre
//! (half of the 26 mm length); the optical axis is +z. The optical frame (REP-103 optical convention:
//! +z forward, +x right, +y down) is the capsule frame translated to the optical centre, so the camera's
//! orientation equals the capsule's. The capsule's magnetic moment points along −z (the camera looks away
//! from the magnet's north pole; see `physics`).

use serde::{Deserialize, Serialize};

/// Distance from the capsule centre to the optical centre along +z (capsule frame), m: half the 26 mm
/// PillCam length, i.e. the apex of the front dome.
pub const OPTICAL_CENTRE_OFFSET_M: f64 = 0.013;

/// A camera preset name.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum CameraPreset {
    /// VR-Caps' coverage camera: 77° full cone, 25 mm range (the default).
    Vrcaps,
    /// A PillCam-like wide camera: 140° full cone, 30 mm range.
    Pillcam,
}

impl std::str::FromStr for CameraPreset {
    type Err = crate::error::ParseError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "vrcaps" => Ok(CameraPreset::Vrcaps),
            "pillcam" => Ok(CameraPreset::Pillcam),
            other => Err(crate::error::ParseError::CameraPreset(other.to_string())),
        }
    }
}

/// The camera's viewing cone.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraModel {
    /// Full cone angle, rad.
    pub fov_rad: f64,
    /// Largest distance at which a vertex counts as seen, m.
    pub range_m: f64,
}

impl CameraPreset {
    /// The cone of this preset.
    pub fn model(self) -> CameraModel {
        match self {
            // VR-Caps coverage camera (design: 77° full cone, 25 mm).
            CameraPreset::Vrcaps => CameraModel { fov_rad: 77f64.to_radians(), range_m: 0.025 },
            // PillCam SB 3 has a 156° field of view; the design's preset uses 140° and 30 mm.
            CameraPreset::Pillcam => CameraModel { fov_rad: 140f64.to_radians(), range_m: 0.030 },
        }
    }
}
