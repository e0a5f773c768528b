//! The Ant on rapier3d (Gymnasium's v4 `ant.xml`).
//!
//! A torso sphere with four aux capsules on a free joint and four legs of a hip
//! link (hinge about z) and an ankle link (hinge about a diagonal). qpos/qvel are
//! MuJoCo's: `[x, y, z, qw, qx, qy, qz, hip_1, ankle_1, ..., hip_4, ankle_4]` and
//! `[v (world), ω (body frame), joint rates]`.

use crate::dynamics::DynamicsParams;
use rapier3d::prelude::*;

const DEG: f32 = std::f32::consts::PI / 180.0;
const DENSITY: f32 = 5.0;
const RADIUS: f32 = 0.08;
const FRICTION: f32 = 1.0;
const TORSO_Z: f32 = 0.75;
/// Joint damping and armature of every hinge (ant.xml default class).
const DAMPING: f32 = 1.0;
const ARMATURE: f32 = 1.0;
/// Motor gear of the v4 Ant.
pub(crate) const GEAR: f32 = 150.0;
/// Gears of the DisableAnt variant: working legs and crippled legs.
pub(crate) const DISABLED_GEAR_WORKING: f32 = 30.0;
pub(crate) const DISABLED_GEAR_CRIPPLED: f32 = 1.0;

/// The ankle angle each leg starts at: inside its range, legs pointing down.
/// (MuJoCo starts at 0, outside the range, and lets the limit push it in.)
pub(crate) const ANKLE_INIT: [f32; 4] = [1.0, -1.0, -1.0, 1.0];

/// Legs in XML order: direction in the x-y plane, ankle axis, ankle range (degrees).
const LEGS: [([f32; 2], [f32; 3], [f32; 2]); 4] = [
    ([1.0, 1.0], [-1.0, 1.0, 0.0], [30.0, 70.0]),
    ([-1.0, 1.0], [1.0, 1.0, 0.0], [-70.0, -30.0]),
    ([-1.0, -1.0], [-1.0, 1.0, 0.0], [-70.0, -30.0]),
    ([1.0, -1.0], [1.0, 1.0, 0.0], [30.0, 70.0]),
];

/// The XML's actuator order (hip_4, ankle_4, hip_1, ...) as joint indices (hip_1 = 0, ankle_1 = 1, ...).
pub(crate) const ACTUATOR_TO_JOINT: [usize; 8] = [6, 7, 0, 1, 2, 3, 4, 5];

/// Legs 3 and 4 (the XML's `back_leg` and `right_back_leg`) are the ones DisableAnt cripples.
pub(crate) fn is_crippled_leg(leg: usize) -> bool {
    leg >= 2
}

const ROBOT_GROUP: Group = Group::GROUP_1;
const FLOOR_GROUP: Group = Group::GROUP_2;

/// A live rapier3d world holding one Ant.
pub(crate) struct AntRobot {
    world: PhysicsWorld,
    /// torso, then (hip, ankle) per leg: index 1 + 2·leg + {0, 1}.
    bodies: Vec<RigidBodyHandle>,
    /// Per joint (qpos order): multibody dof, link id, rest axis in the parent frame, gear.
    dof: [usize; 8],
    link_ids: [usize; 8],
    axes: [Vector; 8],
    gears: [f32; 8],
    physics_steps: usize,
    /// Torque per joint (qpos order) for the current control step.
    torques: [f32; 8],
    pub qpos: Vec<f32>,
    pub qvel: Vec<f32>,
}

impl AntRobot {
    /// Builds the Ant; `disabled` gives the DisableAnt model. `dq` displaces MuJoCo qpos
    /// (15 entries, the quaternion part perturbs (w, x, y, z) before renormalizing) from
    /// the rest pose and `v` sets qvel (14 entries).
    pub fn build(params: &DynamicsParams, disabled: bool, dq: &[f32], v: &[f32]) -> Self {
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::new(0.0, 0.0, -9.81 * params.gravity_scale);
        world.integration_parameters.dt = 0.01;
        world.integration_parameters.num_solver_iterations = 1;
        // No CCD: it never acts on our robots and costs time (crate docs).
        world.integration_parameters.max_ccd_substeps = 0;
        // No incremental BVH optimization: it never changes this robot's trajectories
        // and costs time (crate docs; the Humanoid keeps it).
        world.broad_phase =
            BroadPhaseBvh::with_optimization_strategy(BvhOptimizationStrategy::None);
        let friction = FRICTION * params.friction_scale;
        world.insert(
            RigidBodyBuilder::fixed(),
            ColliderBuilder::halfspace(rapier3d::na::Unit::new_unchecked(Vector::Z))
                .friction(friction)
                .friction_combine_rule(CoefficientCombineRule::Max)
                .collision_groups(InteractionGroups::new(
                    FLOOR_GROUP,
                    ROBOT_GROUP,
                    InteractionTestMode::And,
                )),
        );
        let density = DENSITY * params.mass_scale;
        let collider = |shape: ColliderBuilder| {
            shape
                .density(density)
                .friction(friction)
                .friction_combine_rule(CoefficientCombineRule::Max)
                .collision_groups(InteractionGroups::new(
                    ROBOT_GROUP,
                    FLOOR_GROUP,
                    InteractionTestMode::And,
                ))
        };
        let torso = world.insert_body(
            RigidBodyBuilder::dynamic()
                .translation(Vector::new(0.0, 0.0, TORSO_Z))
                .can_sleep(false),
        );
        world.insert_collider(collider(ColliderBuilder::ball(0.25)), Some(torso));
        let mut bodies = vec![torso];
        let mut axes = [Vector::ZERO; 8];
        let mut gears = [0.0; 8];
        for (leg, (d, ankle_axis, ankle_range)) in LEGS.iter().enumerate() {
            let crippled = disabled && is_crippled_leg(leg);
            let scale = if crippled { 0.5 } else { 1.0 };
            let dir = Vector::new(d[0], d[1], 0.0);
            let aux = dir * 0.2;
            world.insert_collider(
                collider(ColliderBuilder::capsule_from_endpoints(
                    Vector::ZERO,
                    aux,
                    RADIUS,
                )),
                Some(torso),
            );
            let hip_pos = Vector::new(aux.x, aux.y, TORSO_Z);
            let hip = world.insert_body(
                RigidBodyBuilder::dynamic()
                    .translation(hip_pos)
                    .can_sleep(false),
            );
            let thigh = dir * 0.2 * scale;
            world.insert_collider(
                collider(ColliderBuilder::capsule_from_endpoints(
                    Vector::ZERO,
                    thigh,
                    RADIUS,
                )),
                Some(hip),
            );
            let ankle = world.insert_body(
                RigidBodyBuilder::dynamic()
                    .translation(hip_pos + thigh)
                    .can_sleep(false),
            );
            let shin = dir * 0.4 * scale;
            world.insert_collider(
                collider(ColliderBuilder::capsule_from_endpoints(
                    Vector::ZERO,
                    shin,
                    RADIUS,
                )),
                Some(ankle),
            );

            let hip_axis = Vector::Z;
            let ankle_axis = Vector::new(ankle_axis[0], ankle_axis[1], ankle_axis[2]).normalize();
            world.insert_multibody_joint(
                torso,
                hip,
                RevoluteJointBuilder::new(hip_axis)
                    .local_anchor1(aux)
                    .local_anchor2(Vector::ZERO)
                    .limits([-30.0 * DEG, 30.0 * DEG])
                    .contacts_enabled(false),
            );
            world.insert_multibody_joint(
                hip,
                ankle,
                RevoluteJointBuilder::new(ankle_axis)
                    .local_anchor1(thigh)
                    .local_anchor2(Vector::ZERO)
                    .limits([ankle_range[0] * DEG, ankle_range[1] * DEG])
                    .contacts_enabled(false),
            );
            let gear = match (disabled, crippled) {
                (false, _) => GEAR,
                (true, false) => DISABLED_GEAR_WORKING,
                (true, true) => DISABLED_GEAR_CRIPPLED,
            };
            axes[2 * leg] = hip_axis;
            axes[2 * leg + 1] = ankle_axis;
            gears[2 * leg] = gear;
            gears[2 * leg + 1] = gear;
            bodies.push(hip);
            bodies.push(ankle);
        }

        let mut dof = [0; 8];
        let mut link_ids = [0; 8];
        let root = world
            .multibody_joints
            .rigid_body_link(torso)
            .copied()
            .expect("torso is the root");
        for j in 0..8 {
            let l = world
                .multibody_joints
                .rigid_body_link(bodies[j + 1])
                .copied()
                .expect("jointed");
            let mb = world
                .multibody_joints
                .get_multibody(l.multibody)
                .expect("live");
            dof[j] = mb.link(l.id).expect("link").assembly_id();
            link_ids[j] = l.id;
        }
        let mb = world
            .multibody_joints
            .get_multibody_mut(root.multibody)
            .expect("live");
        mb.damping_mut().fill(0.0);
        mb.armature_mut().fill(0.0);
        // Per-dof damping scales are indexed in actuator order.
        for (actuator, &j) in ACTUATOR_TO_JOINT.iter().enumerate() {
            mb.damping_mut()[dof[j]] = DAMPING * params.damping_scale.get(actuator);
            mb.armature_mut()[dof[j]] = ARMATURE;
        }

        // Initial state: rest pose moved by dq, with the ankles inside their ranges.
        let hinges = (0..8).map(|j| {
            let rest = if j % 2 == 1 { ANKLE_INIT[j / 2] } else { 0.0 };
            (dof[j], rest + dq[7 + j], v[6 + j])
        });
        crate::free_root::set_initial_state(mb, &mut world.bodies, &dq[..7], &v[..6], hinges);

        let mut robot = Self {
            world,
            bodies,
            dof,
            link_ids,
            axes,
            gears,
            physics_steps: 5,
            torques: [0.0; 8],
            qpos: vec![0.0; 15],
            qvel: vec![0.0; 14],
        };
        robot.read_state();
        robot
    }

    /// Holds joint torques `gear × action` (action in the XML's actuator order).
    pub fn set_controls(&mut self, action: &[f32]) {
        for (a, &j) in action.iter().zip(ACTUATOR_TO_JOINT.iter()) {
            self.torques[j] = self.gears[j] * a;
        }
    }

    /// Advances one control step (5 × 0.01 s).
    pub fn step(&mut self) {
        for _ in 0..self.physics_steps {
            self.apply_torques();
            self.world.step();
        }
        self.read_state();
    }

    /// Torques are world-frame vectors in rapier, so re-aim them along each hinge's
    /// current axis before every physics step.
    fn apply_torques(&mut self) {
        for b in &self.bodies {
            self.world.bodies[*b].reset_torques(false);
        }
        for j in 0..8 {
            let child = self.bodies[j + 1];
            let parent = if j % 2 == 0 {
                self.bodies[0]
            } else {
                self.bodies[j]
            };
            let axis = *self.world.bodies[parent].rotation() * self.axes[j];
            let t = axis * self.torques[j];
            self.world.bodies[child].add_torque(t, false);
            self.world.bodies[parent].add_torque(-t, false);
        }
    }

    fn read_state(&mut self) {
        let torso = &self.world.bodies[self.bodies[0]];
        crate::free_root::read_root_state(torso, &mut self.qpos, &mut self.qvel);
        let l = self
            .world
            .multibody_joints
            .rigid_body_link(self.bodies[0])
            .copied()
            .expect("root");
        let mb = self
            .world
            .multibody_joints
            .get_multibody(l.multibody)
            .expect("live");
        let gv = mb.generalized_velocity();
        for j in 0..8 {
            // Axis 3 is the angular dof of a 3D revolute joint.
            self.qpos[7 + j] = mb.link(self.link_ids[j]).expect("link").joint().coords()[3];
            self.qvel[6 + j] = gv[self.dof[j]];
        }
    }

    /// Gear of each actuator, in actuator order.
    pub fn actuator_gears(&self) -> [f32; 8] {
        let mut g = [0.0; 8];
        for (a, &j) in ACTUATOR_TO_JOINT.iter().enumerate() {
            g[a] = self.gears[j];
        }
        g
    }

    /// Capsules and spheres in world coordinates (end points and radius) for drawing.
    pub fn capsules(&self) -> Vec<([f32; 3], [f32; 3], f32)> {
        let mut out = Vec::new();
        for &b in &self.bodies {
            let rb = &self.world.bodies[b];
            for &c in rb.colliders() {
                let col = &self.world.colliders[c];
                // Collider poses follow their body only at the next step: compose by hand
                // so that a freshly reset robot draws where it is.
                let p = &(*rb.position() * col.position_wrt_parent().copied().unwrap_or_default());
                if let Some(cap) = col.shape().as_capsule() {
                    let a = p.transform_point(cap.segment.a);
                    let e = p.transform_point(cap.segment.b);
                    out.push(([a.x, a.y, a.z], [e.x, e.y, e.z], cap.radius));
                } else if let Some(ball) = col.shape().as_ball() {
                    let c = p.translation;
                    out.push(([c.x, c.y, c.z], [c.x, c.y, c.z], ball.radius));
                }
            }
        }
        out
    }
}
