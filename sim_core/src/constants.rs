//! Physical constants, each with its source. SI units.

/// μ0/4π in T·m/A. CODATA 2018 gives μ0 = 1.256 637 062 12(19)e-6 N/A², so μ0/4π = 1.000 000 000 55e-7;
/// the 5.5e-17 difference from the pre-2019 exact value 1e-7 is far below f64 noise for our forces.
pub const MU0_OVER_4PI: f64 = 1.000_000_000_55e-7;

/// Standard gravity, m/s² (CGPM 1901, rounded as in the design: 9.81).
pub const GRAVITY: f64 = 9.81;

/// Density of water at 37 °C, kg/m³ (IAPWS-95: 993.3 kg/m³ at 310 K). Gastric fluid after a water load is
/// close to water.
pub const WATER_DENSITY_37C: f64 = 993.3;

/// Dynamic viscosity of water at 37 °C, Pa·s (IAPWS 2008 viscosity formulation: 0.6913 mPa·s at 310 K).
pub const WATER_VISCOSITY_37C: f64 = 0.6913e-3;
