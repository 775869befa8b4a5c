//! Point-dipole magnetics in closed form (SI): field B (T), force F = ∇(m_c·B) (N), torque τ = m_c × B (N·m).
//!
//! ```
//! use sim_core::magnetics::{field, force_on_dipole};
//! use sim_core::Vec3;
//! // On the axis of a 100 A·m² dipole, 0.1 m away: |B| = μ0/4π · 2m/r³ = 0.02 T.
//! let b = field(&Vec3::new(0.0, 0.0, 100.0), &Vec3::new(0.0, 0.0, 0.1));
//! assert!((b.z - 0.02).abs() < 1e-9);
//! let f = force_on_dipole(&Vec3::new(0.0, 0.0, 100.0), &Vec3::new(0.0, 0.0, 0.1), &Vec3::new(0.0, 0.0, 0.3));
//! assert!(f.z < 0.0); // aligned dipoles on axis attract
//! ```

use crate::constants::MU0_OVER_4PI;
use crate::Vec3;

/// Field (T) of a point dipole of moment `m` (A·m²) at displacement `r` (m) from the dipole.
pub fn field(m: &Vec3, r: &Vec3) -> Vec3 {
    let d = r.norm();
    let rh = r / d;
    MU0_OVER_4PI * (3.0 * m.dot(&rh) * rh - m) / (d * d * d)
}

/// Force (N) on a dipole `mc` at displacement `r` (m) from a source dipole `m`: F = ∇(mc·B).
/// Closed form: 3μ0/(4π|r|⁴) [ (m·r̂) mc + (mc·r̂) m + (m·mc) r̂ − 5 (m·r̂)(mc·r̂) r̂ ].
pub fn force_on_dipole(m: &Vec3, r: &Vec3, mc: &Vec3) -> Vec3 {
    let d = r.norm();
    let rh = r / d;
    let mr = m.dot(&rh);
    let cr = mc.dot(&rh);
    3.0 * MU0_OVER_4PI / d.powi(4) * (mr * mc + cr * m + m.dot(mc) * rh - 5.0 * mr * cr * rh)
}

/// Torque (N·m) on a dipole `mc` in field `b`: τ = mc × B.
pub fn torque_on_dipole(mc: &Vec3, b: &Vec3) -> Vec3 {
    mc.cross(b)
}

/// Field, force and torque on the capsule magnet, as `magscan field` prints them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Interaction {
    /// Field at the capsule magnet, T.
    pub b: Vec3,
    /// Force on the capsule magnet, N.
    pub force: Vec3,
    /// Torque on the capsule magnet, N·m.
    pub torque: Vec3,
}

/// The interaction of an EPM of moment `m_epm` at `p_epm` with a capsule magnet `m_capsule` at `p_capsule`.
pub fn interaction(m_epm: &Vec3, p_epm: &Vec3, m_capsule: &Vec3, p_capsule: &Vec3) -> Interaction {
    let r = p_capsule - p_epm;
    let b = field(m_epm, &r);
    Interaction { b, force: force_on_dipole(m_epm, &r, m_capsule), torque: torque_on_dipole(m_capsule, &b) }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn energy(m: &Vec3, r: &Vec3, mc: &Vec3) -> f64 {
        -mc.dot(&field(m, r))
    }

    #[test]
    fn force_is_minus_gradient_of_energy() {
        let m = Vec3::new(10.0, -40.0, -250.0);
        let mc = Vec3::new(0.1, 0.2, -0.25);
        let r = Vec3::new(0.03, -0.05, -0.12);
        let f = force_on_dipole(&m, &r, &mc);
        let h = 1e-7;
        for axis in 0..3 {
            let mut e = Vec3::zeros();
            e[axis] = h;
            let grad = (energy(&m, &(r + e), &mc) - energy(&m, &(r - e), &mc)) / (2.0 * h);
            assert!((f[axis] + grad).abs() < 1e-6 * f.norm(), "axis {axis}: F {} vs -dU {}", f[axis], -grad);
        }
    }

    #[test]
    fn newtons_third_law_between_two_dipoles() {
        let m1 = Vec3::new(0.0, 30.0, -200.0);
        let m2 = Vec3::new(0.3, -0.1, 0.2);
        let r = Vec3::new(0.02, 0.04, -0.1); // from 1 to 2
        let f_on_2 = force_on_dipole(&m1, &r, &m2);
        let f_on_1 = force_on_dipole(&m2, &(-r), &m1);
        assert!((f_on_2 + f_on_1).norm() < 1e-12 * f_on_2.norm().max(1.0));
    }

    #[test]
    fn on_axis_and_equatorial_field_values() {
        let m = Vec3::new(0.0, 0.0, 200.0);
        let r = 0.15;
        // On axis: B = μ0/4π · 2m/r³ along m.
        let on_axis = field(&m, &Vec3::new(0.0, 0.0, r));
        assert!((on_axis.z - MU0_OVER_4PI * 2.0 * 200.0 / r.powi(3)).abs() < 1e-15);
        assert!(on_axis.x.abs() < 1e-18 && on_axis.y.abs() < 1e-18);
        // Equatorial: B = −μ0/4π · m/r³.
        let eq = field(&m, &Vec3::new(r, 0.0, 0.0));
        assert!((eq.z + MU0_OVER_4PI * 200.0 / r.powi(3)).abs() < 1e-15);
        // Worked number: 200 A·m² at 0.15 m on axis is 0.011 85 T.
        assert!((on_axis.z - 0.011_851_851_9).abs() < 1e-9);
    }

    #[test]
    fn torque_aligns_the_capsule_with_the_field() {
        let b = Vec3::new(0.0, 0.0, -0.01);
        let mc = Vec3::new(0.3, 0.0, 0.0);
        let tau = torque_on_dipole(&mc, &b);
        // Rotating mc about tau by a small angle reduces the angle to b.
        let rot = nalgebra::Rotation3::new(tau.normalize() * 1e-3);
        let turned = rot * mc;
        assert!(turned.angle(&b) < mc.angle(&b));
        assert!((tau.norm() - 0.3 * 0.01).abs() < 1e-15);
    }
}
