//! The planar robots' data, transcribed from Gymnasium's MuJoCo XML files
//! (`hopper.xml`, `walker2d.xml`, `half_cheetah.xml`, v4).

use crate::planar::{Geom, Hinge, Link, PlanarModel, geom_axisangle};

const DEG: f32 = std::f32::consts::PI / 180.0;

fn geom(a: [f32; 2], b: [f32; 2], radius: f32, friction: f32) -> Geom {
    Geom {
        a,
        b,
        radius,
        friction,
    }
}

/// A hinge about MuJoCo's (0, -1, 0), the axis of the Hopper and Walker2d joints.
fn hinge_neg_y(
    anchor: [f32; 2],
    range_deg: [f32; 2],
    damping: f32,
    armature: f32,
    gear: f32,
) -> Hinge {
    Hinge {
        anchor,
        sign: 1.0,
        range: [range_deg[0] * DEG, range_deg[1] * DEG],
        damping,
        armature,
        stiffness: 0.0,
        gear,
    }
}

/// One Hopper/Walker2d leg (thigh, leg, foot) hanging from link `parent`; `first` is the
/// index the thigh will get.
fn leg(
    parent: usize,
    first: usize,
    foot: Geom,
    damping: f32,
    armature: f32,
    gear: f32,
) -> [Link; 3] {
    [
        Link {
            parent: Some(parent),
            hinge: Some(hinge_neg_y(
                [0.0, 1.05],
                [-150.0, 0.0],
                damping,
                armature,
                gear,
            )),
            geoms: vec![geom([0.0, 1.05], [0.0, 0.6], 0.05, 0.9)],
        },
        Link {
            parent: Some(first),
            hinge: Some(hinge_neg_y(
                [0.0, 0.6],
                [-150.0, 0.0],
                damping,
                armature,
                gear,
            )),
            geoms: vec![geom([0.0, 0.6], [0.0, 0.1], 0.04, 0.9)],
        },
        Link {
            parent: Some(first + 1),
            hinge: Some(hinge_neg_y(
                [0.0, 0.1],
                [-45.0, 45.0],
                damping,
                armature,
                gear,
            )),
            geoms: vec![foot],
        },
    ]
}

fn torso() -> Link {
    Link {
        parent: None,
        hinge: None,
        geoms: vec![geom([0.0, 1.45], [0.0, 1.05], 0.05, 0.9)],
    }
}

/// Hopper: torso, thigh, leg, foot; gear 200; armature 1, damping 1.
pub(crate) fn hopper() -> PlanarModel {
    let mut links = vec![torso()];
    links.extend(leg(
        0,
        1,
        geom([-0.13, 0.1], [0.26, 0.1], 0.06, 2.0),
        1.0,
        1.0,
        200.0,
    ));
    PlanarModel {
        links,
        root: [0.0, 1.25],
        root_sign: -1.0,
        density: 1000.0,
        total_mass: None,
        floor_friction: 1.0,
        physics_steps: 1,
        physics_dt: 0.008,
        substeps: 4,
    }
}

/// Walker2d: torso and two Hopper-like legs with 0.2 m feet; gear 100; armature 0.01,
/// damping 0.1; both feet friction 1.9 (as in v5).
pub(crate) fn walker2d() -> PlanarModel {
    let foot = || geom([0.0, 0.1], [0.2, 0.1], 0.06, 1.9);
    let mut links = vec![torso()];
    links.extend(leg(0, 1, foot(), 0.1, 0.01, 100.0));
    links.extend(leg(0, 4, foot(), 0.1, 0.01, 100.0));
    PlanarModel {
        links,
        root: [0.0, 1.25],
        root_sign: -1.0,
        density: 1000.0,
        total_mass: None,
        floor_friction: 0.7,
        physics_steps: 1,
        physics_dt: 0.008,
        substeps: 4,
    }
}

/// HalfCheetah: torso with head, back and front legs of three links each, joint springs,
/// total mass 14 kg. Body positions below are the XML's local offsets summed up.
pub(crate) fn halfcheetah() -> PlanarModel {
    const R: f32 = 0.046;
    const F: f32 = 0.4;
    // Joint about MuJoCo's (0, 1, 0): turns against rapier's angle.
    let hinge =
        |anchor: [f32; 2], range: [f32; 2], stiffness: f32, damping: f32, gear: f32| Hinge {
            anchor,
            sign: -1.0,
            range,
            damping,
            armature: 0.1,
            stiffness,
            gear,
        };
    let link = |parent: usize, hinge: Hinge, centre: [f32; 2], angle: f32, half: f32| Link {
        parent: Some(parent),
        hinge: Some(hinge),
        geoms: vec![geom_axisangle(centre, angle, half, R, F)],
    };
    let links = vec![
        Link {
            parent: None,
            hinge: None,
            geoms: vec![
                geom([-0.5, 0.7], [0.5, 0.7], R, F),
                geom_axisangle([0.6, 0.8], 0.87, 0.15, R, F),
            ],
        },
        link(
            0,
            hinge([-0.5, 0.7], [-0.52, 1.05], 240.0, 6.0, 120.0),
            [-0.4, 0.57],
            -3.8,
            0.145,
        ),
        link(
            1,
            hinge([-0.34, 0.45], [-0.785, 0.785], 180.0, 4.5, 90.0),
            [-0.48, 0.38],
            -2.03,
            0.15,
        ),
        link(
            2,
            hinge([-0.62, 0.31], [-0.4, 0.785], 120.0, 3.0, 60.0),
            [-0.59, 0.213],
            -0.27,
            0.094,
        ),
        link(
            0,
            hinge([0.5, 0.7], [-1.0, 0.7], 180.0, 4.5, 120.0),
            [0.43, 0.58],
            0.52,
            0.133,
        ),
        link(
            4,
            hinge([0.36, 0.46], [-1.2, 0.87], 120.0, 3.0, 60.0),
            [0.425, 0.37],
            -0.6,
            0.106,
        ),
        link(
            5,
            hinge([0.49, 0.28], [-0.5, 0.5], 60.0, 1.5, 30.0),
            [0.535, 0.21],
            -0.6,
            0.07,
        ),
    ];
    PlanarModel {
        links,
        root: [0.0, 0.7],
        root_sign: -1.0,
        density: 1.0,
        total_mass: Some(14.0),
        floor_friction: F,
        physics_steps: 2,
        physics_dt: 0.025,
        substeps: 1,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hopper_masses_match_mujoco() {
        let m = hopper().link_masses();
        let expect = [3.665, 4.058, 2.781, 5.316];
        for (got, want) in m.iter().zip(expect) {
            assert!((got - want).abs() < 5e-3, "{m:?}");
        }
    }

    #[test]
    fn walker_is_a_torso_and_two_hopper_legs() {
        let m = walker2d().link_masses();
        assert_eq!(m.len(), 7);
        assert!((m[1] - m[4]).abs() < 1e-6 && (m[3] - m[6]).abs() < 1e-6);
        assert!((m[0] - 3.665).abs() < 5e-3);
    }

    #[test]
    fn halfcheetah_total_and_torso_mass_match_mujoco() {
        let model = halfcheetah();
        assert!((model.total_mass() - 14.0).abs() < 1e-4);
        let torso = model.link_masses()[0];
        assert!((torso - 6.25).abs() < 0.01, "{torso}");
    }
}
