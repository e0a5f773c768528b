//! Mass properties as MuJoCo's compiler computes them from the geoms, and the
//! rules that move, scale and join them.

use super::model::{BodyDef, DENSITY, Shape, v3};
use crate::capsule;
use rapier3d::prelude::*;

/// A body's mass, centre of mass and inertia about it, in the body's frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct BodyInertia {
    pub mass: f32,
    pub com: Vector,
    pub inertia: Matrix,
}

/// Mass properties from the geoms, as MuJoCo's compiler computes them
/// (`inertiafromgeom`, density 1000; capsule = cylinder + two hemispheres).
pub(super) fn body_inertia(def: &BodyDef) -> BodyInertia {
    let parts: Vec<(f32, Vector, Matrix)> = def
        .geoms
        .iter()
        .map(|g| {
            let r = g.radius;
            match g.shape {
                Shape::Sphere { pos } => {
                    let m = DENSITY * 4.0 / 3.0 * std::f32::consts::PI * r * r * r;
                    (
                        m,
                        v3(pos),
                        Matrix::from_diagonal(Vector::splat(0.4 * m * r * r)),
                    )
                }
                Shape::Capsule { from, to } => {
                    let (a, b) = (v3(from), v3(to));
                    let len = (b - a).length();
                    let m = DENSITY * capsule::volume(len, r);
                    let (ax, tr) = (
                        capsule::inertia_axial(m, len, r),
                        capsule::inertia_perpendicular(m, len, r),
                    );
                    // tr·E + (ax - tr)·u uᵀ: `ax` about the axis u, `tr` across it.
                    let u = (b - a) / len;
                    let uu = Matrix::from_cols(u * u.x, u * u.y, u * u.z);
                    let i = Matrix::from_diagonal(Vector::splat(tr)) + uu * (ax - tr);
                    (m, (a + b) * 0.5, i)
                }
            }
        })
        .collect();
    let mass: f32 = parts.iter().map(|p| p.0).sum();
    let com = parts.iter().map(|p| p.1 * p.0).sum::<Vector>() / mass;
    let inertia = parts
        .iter()
        .map(|&(m, c, i)| i + parallel_axis(m, c - com))
        .fold(Matrix::ZERO, |acc, i| acc + i);
    BodyInertia { mass, com, inertia }
}

/// `m (|d|² E - d dᵀ)`: the inertia a point mass `m` at offset `d` adds.
pub(super) fn parallel_axis(m: f32, d: Vector) -> Matrix {
    let dd = Matrix::from_cols(d * d.x, d * d.y, d * d.z);
    (Matrix::from_diagonal(Vector::splat(d.length_squared())) - dd) * m
}

/// `b` with mass and inertia multiplied by `k` (the mass perturbation).
pub(super) fn scaled(b: BodyInertia, k: f32) -> BodyInertia {
    BodyInertia {
        mass: b.mass * k,
        com: b.com,
        inertia: b.inertia * k,
    }
}

/// `b` expressed in a frame in which its own frame sits at `pose`.
pub(super) fn moved(b: BodyInertia, pose: Pose) -> BodyInertia {
    let r = Matrix::from_quat(pose.rotation);
    BodyInertia {
        mass: b.mass,
        com: pose.transform_point(b.com),
        inertia: r * b.inertia * r.transpose(),
    }
}

/// Two rigidly joined bodies as one (parallel-axis rule about the joint CoM).
pub(super) fn combined(a: BodyInertia, b: BodyInertia) -> BodyInertia {
    let mass = a.mass + b.mass;
    let com = (a.com * a.mass + b.com * b.mass) / mass;
    let inertia = a.inertia
        + parallel_axis(a.mass, a.com - com)
        + b.inertia
        + parallel_axis(b.mass, b.com - com);
    BodyInertia { mass, com, inertia }
}
