//! humanoid.xml as data: its constants, bodies, hinges and geoms, with the
//! `<default>` classes applied (every number and its source in
//! `sim/docs/humanoid-v4.md`), and MuJoCo's collision filter over them.

use rapier3d::prelude::*;

pub(super) const DEG: f32 = std::f32::consts::PI / 180.0;
/// MuJoCo's default geom density (kg/m³).
pub(super) const DENSITY: f32 = 1000.0;
/// MuJoCo timestep and frame_skip of Humanoid-v4.
pub(super) const TIMESTEP: f32 = 0.003;
pub(super) const FRAME_SKIP: usize = 5;
/// The floor's sliding friction (condim 3); body-body contacts are frictionless (condim 1).
pub(super) const FLOOR_FRICTION: f32 = 1.0;
/// Every motor's ctrlrange is ±0.4: darl's actions in [-1, 1] are `ctrl / CTRL_RANGE`.
pub(crate) const CTRL_RANGE: f32 = 0.4;
/// The knee angle both knees start at. MuJoCo starts them at 0, outside their range
/// of [-160°, -2°], and lets the soft limit push them in; rapier joints must start
/// inside, so they start 0.015 rad inside the limit, out of reach of the ±0.01 noise.
pub(crate) const KNEE_INIT: f32 = -2.0 * DEG - 0.015;

/// Bodies in MuJoCo's id order (id = index + 1; id 0 is the world).
pub(crate) const N_BODIES: usize = 13;
/// Hinges (dofs after the free root).
pub(crate) const N_HINGES: usize = 17;
/// The XML's actuator order as dof indices: abdomen_y comes before abdomen_z.
pub(crate) const ACTUATOR_TO_DOF: [usize; N_HINGES] =
    [1, 0, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16];

/// A collision shape in its body's frame.
#[derive(Debug, Clone, Copy)]
pub(super) enum Shape {
    Capsule { from: [f32; 3], to: [f32; 3] },
    Sphere { pos: [f32; 3] },
}

#[derive(Debug, Clone, Copy)]
pub(super) struct Geom {
    pub(super) shape: Shape,
    pub(super) radius: f32,
}

/// One hinge: axis in its body's frame (normalized at build), range in degrees.
#[derive(Debug, Clone, Copy)]
pub(super) struct Hinge {
    pub(super) axis: [f32; 3],
    pub(super) range: [f32; 2],
    pub(super) damping: f32,
    pub(super) armature: f32,
    pub(super) stiffness: f32,
    pub(super) gear: f32,
}

/// One MuJoCo body: parent id (0 = world), `pos`/`quat` (w, x, y, z) in the parent's
/// frame, the anchor its hinges share, its hinges in order, its geoms.
#[derive(Debug, Clone, Copy)]
pub(super) struct BodyDef {
    pub(super) parent: usize,
    pub(super) pos: [f32; 3],
    pub(super) quat: [f32; 4],
    pub(super) anchor: [f32; 3],
    pub(super) hinges: &'static [Hinge],
    pub(super) geoms: &'static [Geom],
}

const fn cap(from: [f32; 3], to: [f32; 3], radius: f32) -> Geom {
    Geom {
        shape: Shape::Capsule { from, to },
        radius,
    }
}
const fn sph(pos: [f32; 3], radius: f32) -> Geom {
    Geom {
        shape: Shape::Sphere { pos },
        radius,
    }
}
const fn hinge(axis: [f32; 3], range: [f32; 2], d: f32, arm: f32, k: f32, gear: f32) -> Hinge {
    Hinge {
        axis,
        range,
        damping: d,
        armature: arm,
        stiffness: k,
        gear,
    }
}
const ID: [f32; 4] = [1.0, 0.0, 0.0, 0.0];
const TILT: [f32; 4] = [1.0, 0.0, -0.002, 0.0];
const O: [f32; 3] = [0.0, 0.0, 0.0];

/// humanoid.xml, with its `<default>` classes applied (sim/docs/humanoid-v4.md §2-3).
pub(super) const BODIES: [BodyDef; N_BODIES] = [
    // 1 torso (free joint)
    BodyDef {
        parent: 0,
        pos: [0.0, 0.0, 1.4],
        quat: ID,
        anchor: O,
        hinges: &[],
        geoms: &[
            cap([0.0, -0.07, 0.0], [0.0, 0.07, 0.0], 0.07),
            sph([0.0, 0.0, 0.19], 0.09),
            cap([-0.01, -0.06, -0.12], [-0.01, 0.06, -0.12], 0.06),
        ],
    },
    // 2 lwaist: abdomen_z, abdomen_y
    BodyDef {
        parent: 1,
        pos: [-0.01, 0.0, -0.26],
        quat: TILT,
        anchor: [0.0, 0.0, 0.065],
        hinges: &[
            hinge([0.0, 0.0, 1.0], [-45.0, 45.0], 5.0, 0.02, 20.0, 100.0),
            hinge([0.0, 1.0, 0.0], [-75.0, 30.0], 5.0, 0.02, 10.0, 100.0),
        ],
        geoms: &[cap([0.0, -0.06, 0.0], [0.0, 0.06, 0.0], 0.06)],
    },
    // 3 pelvis: abdomen_x
    BodyDef {
        parent: 2,
        pos: [0.0, 0.0, -0.165],
        quat: TILT,
        anchor: [0.0, 0.0, 0.1],
        hinges: &[hinge(
            [1.0, 0.0, 0.0],
            [-35.0, 35.0],
            5.0,
            0.02,
            10.0,
            100.0,
        )],
        geoms: &[cap([-0.02, -0.07, 0.0], [-0.02, 0.07, 0.0], 0.09)],
    },
    // 4 right_thigh: right_hip_x, right_hip_z, right_hip_y
    BodyDef {
        parent: 3,
        pos: [0.0, -0.1, -0.04],
        quat: ID,
        anchor: O,
        hinges: &[
            hinge([1.0, 0.0, 0.0], [-25.0, 5.0], 5.0, 0.01, 10.0, 100.0),
            hinge([0.0, 0.0, 1.0], [-60.0, 35.0], 5.0, 0.01, 10.0, 100.0),
            hinge([0.0, 1.0, 0.0], [-110.0, 20.0], 5.0, 0.008, 20.0, 300.0),
        ],
        geoms: &[cap(O, [0.0, 0.01, -0.34], 0.06)],
    },
    // 5 right_shin: right_knee
    BodyDef {
        parent: 4,
        pos: [0.0, 0.01, -0.403],
        quat: ID,
        anchor: [0.0, 0.0, 0.02],
        hinges: &[hinge(
            [0.0, -1.0, 0.0],
            [-160.0, -2.0],
            1.0,
            0.006,
            0.0,
            200.0,
        )],
        geoms: &[cap(O, [0.0, 0.0, -0.3], 0.049)],
    },
    // 6 right_foot (welded to the shin)
    BodyDef {
        parent: 5,
        pos: [0.0, 0.0, -0.45],
        quat: ID,
        anchor: O,
        hinges: &[],
        geoms: &[sph([0.0, 0.0, 0.1], 0.075)],
    },
    // 7 left_thigh: left_hip_x, left_hip_z, left_hip_y
    BodyDef {
        parent: 3,
        pos: [0.0, 0.1, -0.04],
        quat: ID,
        anchor: O,
        hinges: &[
            hinge([-1.0, 0.0, 0.0], [-25.0, 5.0], 5.0, 0.01, 10.0, 100.0),
            hinge([0.0, 0.0, -1.0], [-60.0, 35.0], 5.0, 0.01, 10.0, 100.0),
            hinge([0.0, 1.0, 0.0], [-110.0, 20.0], 5.0, 0.01, 20.0, 300.0),
        ],
        geoms: &[cap(O, [0.0, -0.01, -0.34], 0.06)],
    },
    // 8 left_shin: left_knee
    BodyDef {
        parent: 7,
        pos: [0.0, -0.01, -0.403],
        quat: ID,
        anchor: [0.0, 0.0, 0.02],
        hinges: &[hinge(
            [0.0, -1.0, 0.0],
            [-160.0, -2.0],
            1.0,
            0.006,
            1.0,
            200.0,
        )],
        geoms: &[cap(O, [0.0, 0.0, -0.3], 0.049)],
    },
    // 9 left_foot (welded to the shin)
    BodyDef {
        parent: 8,
        pos: [0.0, 0.0, -0.45],
        quat: ID,
        anchor: O,
        hinges: &[],
        geoms: &[sph([0.0, 0.0, 0.1], 0.075)],
    },
    // 10 right_upper_arm: right_shoulder1, right_shoulder2
    BodyDef {
        parent: 1,
        pos: [0.0, -0.17, 0.06],
        quat: ID,
        anchor: O,
        hinges: &[
            hinge([2.0, 1.0, 1.0], [-85.0, 60.0], 1.0, 0.0068, 1.0, 25.0),
            hinge([0.0, -1.0, 1.0], [-85.0, 60.0], 1.0, 0.0051, 1.0, 25.0),
        ],
        geoms: &[cap(O, [0.16, -0.16, -0.16], 0.04)],
    },
    // 11 right_lower_arm: right_elbow
    BodyDef {
        parent: 10,
        pos: [0.18, -0.18, -0.18],
        quat: ID,
        anchor: O,
        hinges: &[hinge(
            [0.0, -1.0, 1.0],
            [-90.0, 50.0],
            1.0,
            0.0028,
            0.0,
            25.0,
        )],
        geoms: &[
            cap([0.01, 0.01, 0.01], [0.17, 0.17, 0.17], 0.031),
            sph([0.18, 0.18, 0.18], 0.04),
        ],
    },
    // 12 left_upper_arm: left_shoulder1, left_shoulder2
    BodyDef {
        parent: 1,
        pos: [0.0, 0.17, 0.06],
        quat: ID,
        anchor: O,
        hinges: &[
            hinge([2.0, -1.0, 1.0], [-60.0, 85.0], 1.0, 0.0068, 1.0, 25.0),
            hinge([0.0, 1.0, 1.0], [-60.0, 85.0], 1.0, 0.0051, 1.0, 25.0),
        ],
        geoms: &[cap(O, [0.16, 0.16, -0.16], 0.04)],
    },
    // 13 left_lower_arm: left_elbow
    BodyDef {
        parent: 12,
        pos: [0.18, 0.18, -0.18],
        quat: ID,
        anchor: O,
        hinges: &[hinge(
            [0.0, -1.0, -1.0],
            [-90.0, 50.0],
            1.0,
            0.0028,
            0.0,
            25.0,
        )],
        geoms: &[
            cap([0.01, -0.01, 0.01], [0.17, -0.17, 0.17], 0.031),
            sph([0.18, -0.18, 0.18], 0.04),
        ],
    },
];

/// The rapier body a MuJoCo body lives on: its own, or (a foot) its parent's.
pub(super) fn weld_root(b: usize) -> usize {
    if b > 1 && BODIES[b - 1].hinges.is_empty() {
        weld_root(BODIES[b - 1].parent)
    } else {
        b
    }
}

/// MuJoCo's collision filter: no contacts within a weld group, or between a weld
/// group and its parent group (unless the parent is the world).
pub(crate) fn collides(a: usize, b: usize) -> bool {
    let (wa, wb) = (weld_root(a), weld_root(b));
    let parent = |w: usize| match BODIES[w - 1].parent {
        0 => 0,
        p => weld_root(p),
    };
    wa != wb && parent(wa) != wb && parent(wb) != wa
}

/// An XML position as a vector.
pub(super) fn v3(a: [f32; 3]) -> Vector {
    Vector::new(a[0], a[1], a[2])
}

/// An XML quaternion `(w, x, y, z)` as a rotation.
pub(super) fn quat(q: [f32; 4]) -> Rotation {
    Rotation::from_xyzw(q[1], q[2], q[3], q[0]).normalize()
}
