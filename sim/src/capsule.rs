//! Mass properties of 3D capsules (MuJoCo computes inertia from geoms, so we do too).

use std::f32::consts::PI;

/// Volume of a capsule with cylinder length `len` and radius `r` (m³).
pub(crate) fn volume(len: f32, r: f32) -> f32 {
    PI * r * r * len + 4.0 / 3.0 * PI * r * r * r
}

/// Moment of inertia of a solid capsule of `mass` about an axis through its centre,
/// perpendicular to its long axis (the axis a planar robot rotates about).
///
/// Cylinder part plus two hemispheres moved by the parallel-axis theorem
/// (hemisphere centroid sits 3r/8 from its flat face).
pub(crate) fn inertia_perpendicular(mass: f32, len: f32, r: f32) -> f32 {
    let v_cyl = PI * r * r * len;
    let v_hemi = 2.0 / 3.0 * PI * r * r * r;
    let rho = mass / (v_cyl + 2.0 * v_hemi);
    let m_cyl = rho * v_cyl;
    let m_hemi = rho * v_hemi;
    let i_cyl = m_cyl * (len * len / 12.0 + r * r / 4.0);
    // Hemisphere about its own centroid (perpendicular axis): 83/320 m r².
    let d = len / 2.0 + 3.0 * r / 8.0;
    let i_hemi = m_hemi * (83.0 / 320.0 * r * r + d * d);
    i_cyl + 2.0 * i_hemi
}

/// Moment of inertia of a solid capsule of `mass` about its long axis: the cylinder's
/// `m r²/2` plus the two hemispheres' (one sphere's) `2/5 m r²` (MuJoCo's formula).
pub(crate) fn inertia_axial(mass: f32, len: f32, r: f32) -> f32 {
    let v_cyl = PI * r * r * len;
    let v_sph = 4.0 / 3.0 * PI * r * r * r;
    let m_cyl = mass * v_cyl / (v_cyl + v_sph);
    let m_sph = mass - m_cyl;
    m_cyl * r * r / 2.0 + 0.4 * m_sph * r * r
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hopper_torso_mass_matches_mujoco() {
        // Hopper torso: r 0.05, length 0.4, density 1000 -> 3.665 kg in MuJoCo.
        let m = 1000.0 * volume(0.4, 0.05);
        assert!((m - 3.665).abs() < 2e-3, "{m}");
    }

    #[test]
    fn zero_length_capsule_is_a_sphere() {
        let m = 2.0;
        let i = inertia_perpendicular(m, 0.0, 0.3);
        assert!((i - 0.4 * m * 0.09).abs() < 1e-6, "{i}");
    }

    #[test]
    fn long_capsule_tends_to_a_rod() {
        let (m, l) = (1.0, 100.0);
        let i = inertia_perpendicular(m, l, 1e-3);
        assert!((i / (m * l * l / 12.0) - 1.0).abs() < 1e-3);
    }
}
