//! The Humanoid on rapier3d (Gymnasium's v4 `humanoid.xml`; every number and its
//! source in `sim/docs/humanoid-v4.md`).
//!
//! 13 MuJoCo bodies on a free root (the torso), 17 hinges. Where a MuJoCo body has
//! several hinges (abdomen z/y, each hip x/z/y, each shoulder 1/2), MuJoCo applies
//! them in sequence about one anchor, each axis in the frame the earlier ones rotated;
//! rapier's multibody joints cannot (two free angular axes are unimplemented, three
//! are a ball), so each extra hinge gets a massless intermediate link at the anchor.
//! A foot has no joint: it is welded to its shin, so it lives on the shin's rigid body.
//!
//! qpos/qvel are MuJoCo's: `[x, y, z, qw, qx, qy, qz, 17 hinge angles]` and
//! `[v (world, torso origin), ω (torso frame), 17 hinge rates]`, hinges in dof order.

use crate::dynamics::DynamicsParams;
use rapier3d::prelude::*;

mod inertia;
mod model;

use inertia::{BodyInertia, body_inertia, combined, moved, parallel_axis, scaled};
pub(crate) use model::CTRL_RANGE;
use model::{ACTUATOR_TO_DOF, KNEE_INIT, N_BODIES, N_HINGES, collides};
use model::{BODIES, DEG, FLOOR_FRICTION, FRAME_SKIP, Hinge, Shape, TIMESTEP, quat, v3, weld_root};

/// One hinge as built: the multibody dof, its link, the rapier bodies it joins,
/// its axis in the child's frame and its gear.
#[derive(Debug, Clone, Copy)]
struct Dof {
    index: usize,
    link: usize,
    child: RigidBodyHandle,
    parent: RigidBodyHandle,
    axis: Vector,
    gear: f32,
}

/// A MuJoCo body as placed on a rapier body: the rapier body, the MuJoCo frame in it,
/// its mass properties (in the MuJoCo frame) and its colliders.
#[derive(Debug, Clone)]
struct Part {
    body: RigidBodyHandle,
    frame: Pose,
    inertia: BodyInertia,
    colliders: Vec<ColliderHandle>,
}

/// A live rapier3d world holding one Humanoid.
pub(crate) struct HumanoidRobot {
    world: PhysicsWorld,
    /// The 13 MuJoCo bodies in id order.
    parts: Vec<Part>,
    /// The 17 hinges in dof order.
    dofs: Vec<Dof>,
    root: MultibodyLinkId,
    /// Actuator torques `gear × ctrl` in dof order (MuJoCo's qfrc_actuator).
    qfrc_actuator: [f32; N_HINGES],
    pub qpos: Vec<f32>,
    pub qvel: Vec<f32>,
}

impl HumanoidRobot {
    /// Builds the Humanoid. `dq` displaces MuJoCo qpos (24 entries; the quaternion
    /// part perturbs (w, x, y, z) before renormalizing) from the rest pose (knees at
    /// [`KNEE_INIT`]) and `v` sets qvel (23 entries).
    pub fn build(params: &DynamicsParams, dq: &[f32], v: &[f32]) -> Self {
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::new(0.0, 0.0, -9.81 * params.gravity_scale);
        world.integration_parameters.dt = TIMESTEP;
        world.integration_parameters.num_solver_iterations = 1;
        // No CCD: it never acts on our robots and costs time (crate docs).
        world.integration_parameters.max_ccd_substeps = 0;
        // One collision bit per MuJoCo body (1..=13), bit 0 for the floor.
        let bit = |b: usize| Group::from_bits_truncate(1 << b);
        let robot_bits = (1..=N_BODIES).fold(Group::empty(), |g, b| g | bit(b));
        world.insert(
            RigidBodyBuilder::fixed(),
            ColliderBuilder::halfspace(rapier3d::na::Unit::new_unchecked(Vector::Z))
                .friction(FLOOR_FRICTION * params.friction_scale)
                .friction_combine_rule(CoefficientCombineRule::Max)
                .collision_groups(InteractionGroups::new(
                    bit(0),
                    robot_bits,
                    InteractionTestMode::And,
                )),
        );

        // MuJoCo body frames at qpos0 (world), in id order.
        let mut frames: Vec<Pose> = Vec::with_capacity(N_BODIES);
        for def in &BODIES {
            let local = Pose::from_parts(v3(def.pos), quat(def.quat));
            let parent = match def.parent {
                0 => Pose::IDENTITY,
                p => frames[p - 1],
            };
            frames.push(parent * local);
        }

        let mut parts: Vec<Part> = Vec::with_capacity(N_BODIES);
        let mut dofs: Vec<Dof> = Vec::with_capacity(N_HINGES);
        let mut joint_defs: Vec<Hinge> = Vec::with_capacity(N_HINGES);
        for (i, def) in BODIES.iter().enumerate() {
            let id = i + 1;
            let inertia = scaled(body_inertia(def), params.mass_scale);
            let (body, frame) = if weld_root(id) == id {
                // This body and any welded to it (a foot), in this body's frame.
                let host = (id..=N_BODIES)
                    .filter(|&b| weld_root(b) == id)
                    .map(|b| {
                        let rel = frames[i].inverse() * frames[b - 1];
                        moved(scaled(body_inertia(&BODIES[b - 1]), params.mass_scale), rel)
                    })
                    .reduce(combined)
                    .expect("a body hosts itself");
                let handle = world.insert_body(
                    RigidBodyBuilder::dynamic()
                        .pose(frames[i])
                        .can_sleep(false)
                        .additional_mass_properties(MassProperties::with_inertia_matrix(
                            host.com,
                            host.mass,
                            host.inertia,
                        )),
                );
                (handle, Pose::IDENTITY)
            } else {
                let host = weld_root(id) - 1;
                (parts[host].body, frames[host].inverse() * frames[i])
            };
            let filter = (1..=N_BODIES)
                .filter(|&o| collides(id, o))
                .fold(bit(0), |g, o| g | bit(o));
            let colliders = def
                .geoms
                .iter()
                .map(|g| {
                    let shape = match g.shape {
                        Shape::Capsule { from, to } => ColliderBuilder::capsule_from_endpoints(
                            frame.transform_point(v3(from)),
                            frame.transform_point(v3(to)),
                            g.radius,
                        ),
                        Shape::Sphere { pos } => ColliderBuilder::ball(g.radius)
                            .translation(frame.transform_point(v3(pos))),
                    };
                    world.insert_collider(
                        shape
                            .density(0.0)
                            .friction(0.0)
                            .friction_combine_rule(CoefficientCombineRule::Max)
                            .collision_groups(InteractionGroups::new(
                                bit(id),
                                filter,
                                InteractionTestMode::And,
                            )),
                        Some(body),
                    )
                })
                .collect();
            parts.push(Part {
                body,
                frame,
                inertia,
                colliders,
            });

            // The hinges, through massless links at the anchor for all but the last.
            if def.hinges.is_empty() {
                continue;
            }
            let anchor = v3(def.anchor);
            let parent_body = parts[def.parent - 1].body;
            let at_anchor = frames[i] * Pose::from_translation(anchor);
            let n = def.hinges.len();
            let mut prev = parent_body;
            for (k, h) in def.hinges.iter().enumerate() {
                let axis = v3(h.axis).normalize();
                let f = Pose::from_rotation(Rotation::from_rotation_arc(Vector::X, axis));
                let (child, frame2) = if k + 1 == n {
                    (body, Pose::from_translation(anchor) * f)
                } else {
                    // Massless, as in MuJoCo: the armature keeps the mass matrix regular.
                    let link = world
                        .insert_body(RigidBodyBuilder::dynamic().pose(at_anchor).can_sleep(false));
                    (link, f)
                };
                let frame1 = if k == 0 {
                    world.bodies[parent_body].position().inverse() * at_anchor * f
                } else {
                    f
                };
                world.insert_multibody_joint(
                    prev,
                    child,
                    GenericJointBuilder::new(JointAxesMask::LOCKED_REVOLUTE_AXES)
                        .local_frame1(frame1)
                        .local_frame2(frame2)
                        .limits(JointAxis::AngX, [h.range[0] * DEG, h.range[1] * DEG])
                        .contacts_enabled(false),
                );
                dofs.push(Dof {
                    index: 0,
                    link: 0,
                    child,
                    parent: prev,
                    axis,
                    gear: h.gear,
                });
                joint_defs.push(*h);
                prev = child;
            }
        }

        let root = world
            .multibody_joints
            .rigid_body_link(parts[0].body)
            .copied()
            .expect("the torso is the multibody's root");
        for d in &mut dofs {
            let l = world
                .multibody_joints
                .rigid_body_link(d.child)
                .copied()
                .expect("every hinge's child is a link");
            let mb = world
                .multibody_joints
                .get_multibody(l.multibody)
                .expect("live");
            d.index = mb.link(l.id).expect("link").assembly_id();
            d.link = l.id;
        }
        let mb = world
            .multibody_joints
            .get_multibody_mut(root.multibody)
            .expect("live");
        // Zero on the free root (rapier's default is 0.1), the XML's on each hinge;
        // per-dof damping scales are indexed in actuator order.
        mb.damping_mut().fill(0.0);
        mb.armature_mut().fill(0.0);
        for (actuator, &j) in ACTUATOR_TO_DOF.iter().enumerate() {
            let h = &joint_defs[j];
            mb.damping_mut()[dofs[j].index] = h.damping * params.damping_scale.get(actuator);
            mb.armature_mut()[dofs[j].index] = h.armature;
            // The spring toward 0 (springref), on the revolute's angular axis.
            mb.link_mut(dofs[j].link)
                .expect("link")
                .joint
                .set_spring(3, h.stiffness, 0.0);
        }

        // Initial state: rest pose moved by dq (knees inside their range).
        let hinges = dofs.iter().enumerate().map(|(j, d)| {
            let rest = if j == 6 || j == 10 { KNEE_INIT } else { 0.0 };
            (d.index, rest + dq[7 + j], v[6 + j])
        });
        crate::free_root::set_initial_state(mb, &mut world.bodies, &dq[..7], &v[..6], hinges);
        let nd = mb.ndofs();
        // Rapier derives the links' velocities from the generalized ones only inside a
        // step: set them now, so that the first observation has the reset velocities.
        let gv = mb.generalized_velocity().clone_owned();
        let mut jac = rapier3d::math::Jacobian::zeros(nd);
        let links: Vec<(usize, RigidBodyHandle)> = mb
            .links()
            .map(|l| (l.link_id(), l.rigid_body_handle()))
            .collect();
        for (id, handle) in links {
            mb.forward_kinematics_single_link(&world.bodies, id, None, Some(&mut jac));
            let v6 = &jac * &gv;
            let rb = &mut world.bodies[handle];
            rb.set_linvel(Vector::new(v6[0], v6[1], v6[2]), false);
            rb.set_angvel(Vector::new(v6[3], v6[4], v6[5]), false);
        }

        let mut robot = Self {
            world,
            parts,
            dofs,
            root,
            qfrc_actuator: [0.0; N_HINGES],
            qpos: vec![0.0; 24],
            qvel: vec![0.0; 23],
        };
        robot.read_state();
        robot
    }

    /// Holds the actuator torques `gear × CTRL_RANGE × action` (action in the XML's
    /// actuator order, already clipped to [-1, 1]).
    pub fn set_controls(&mut self, action: &[f32]) {
        for (a, &j) in action.iter().zip(ACTUATOR_TO_DOF.iter()) {
            self.qfrc_actuator[j] = self.dofs[j].gear * CTRL_RANGE * a;
        }
    }

    /// Advances one control step (5 × 0.003 s).
    pub fn step(&mut self) {
        for _ in 0..FRAME_SKIP {
            self.apply_torques();
            self.world.step();
        }
        self.read_state();
    }

    /// The actuator torques as equal and opposite world torques on each hinge's two
    /// bodies about its current axis (the joint springs are rapier's implicit ones).
    fn apply_torques(&mut self) {
        for (_, rb) in self.world.bodies.iter_mut() {
            rb.reset_torques(false);
        }
        for (j, d) in self.dofs.iter().enumerate() {
            let axis = *self.world.bodies[d.child].rotation() * d.axis;
            let t = axis * self.qfrc_actuator[j];
            self.world.bodies[d.child].add_torque(t, false);
            self.world.bodies[d.parent].add_torque(-t, false);
        }
    }

    fn read_state(&mut self) {
        let torso = &self.world.bodies[self.parts[0].body];
        crate::free_root::read_root_state(torso, &mut self.qpos, &mut self.qvel);
        let mb = self
            .world
            .multibody_joints
            .get_multibody(self.root.multibody)
            .expect("live");
        let gv = mb.generalized_velocity();
        for (j, d) in self.dofs.iter().enumerate() {
            self.qpos[7 + j] = mb.link(d.link).expect("link").joint().coords()[3];
            self.qvel[6 + j] = gv[d.index];
        }
    }

    /// World pose of MuJoCo body `b` (0-based) and its CoM.
    fn body_pose(&self, b: usize) -> (Pose, Vector) {
        let p = &self.parts[b];
        let pose = *self.world.bodies[p.body].position() * p.frame;
        (pose, pose.transform_point(p.inertia.com))
    }

    /// The whole robot's centre of mass (MuJoCo's `subtree_com` of the torso).
    pub fn center_of_mass(&self) -> Vector {
        let (mut sum, mut mass) = (Vector::ZERO, 0.0);
        for (b, p) in self.parts.iter().enumerate() {
            sum += self.body_pose(b).1 * p.inertia.mass;
            mass += p.inertia.mass;
        }
        sum / mass
    }

    /// Writes the 331 entries after `qpos[2:]` and `qvel`: cinert (14 × 10), cvel (14 × 6),
    /// qfrc_actuator (23), cfrc_ext (14 × 6), each per-body block starting with the
    /// world's zero row (sim/docs/humanoid-v4.md §5-6).
    pub fn write_extra_obs(&self, out: &mut [f32]) {
        out.fill(0.0);
        let c = self.center_of_mass();
        let (cinert, rest) = out.split_at_mut(140);
        let (cvel, rest) = rest.split_at_mut(84);
        let (qfrc, cfrc) = rest.split_at_mut(23);
        for (b, p) in self.parts.iter().enumerate() {
            let (pose, xipos) = self.body_pose(b);
            let r = Matrix::from_quat(pose.rotation);
            let m = p.inertia.mass;
            let d = xipos - c;
            let i = r * p.inertia.inertia * r.transpose() + parallel_axis(m, d);
            let row = &mut cinert[10 * (b + 1)..10 * (b + 2)];
            row.copy_from_slice(&[
                i.x_axis.x,
                i.y_axis.y,
                i.z_axis.z,
                i.y_axis.x,
                i.z_axis.x,
                i.z_axis.y,
                m * d.x,
                m * d.y,
                m * d.z,
                m,
            ]);
            let rb = &self.world.bodies[p.body];
            let (w, vc) = (rb.angvel(), rb.velocity_at_point(c));
            cvel[6 * (b + 1)..6 * (b + 2)].copy_from_slice(&[w.x, w.y, w.z, vc.x, vc.y, vc.z]);
        }
        qfrc[6..].copy_from_slice(&self.qfrc_actuator);
        self.write_contact_forces(c, cfrc);
    }

    /// cfrc_ext: per body, the sum over its contacts of `[(p - c) × f; f]`, `f` the
    /// contact force on the body (normal and friction impulses of the last substep ÷ dt)
    /// at the contact point `p`.
    fn write_contact_forces(&self, c: Vector, out: &mut [f32]) {
        let dt = self.world.integration_parameters.dt;
        let owner = |h: ColliderHandle| {
            self.parts
                .iter()
                .position(|p| p.colliders.contains(&h))
                .map(|b| b + 1)
        };
        for pair in self.world.narrow_phase.contact_pairs() {
            let (b1, b2) = (owner(pair.collider1), owner(pair.collider2));
            if b1.is_none() && b2.is_none() {
                continue;
            }
            // The solver's manifolds (contact clusters where rapier merged some) and
            // their solver contacts carry this step's impulses.
            for m in pair.solver_manifolds() {
                let n = m.data.normal;
                for sc in &m.data.solver_contacts {
                    let Some(pt) = m.points.get(sc.contact_indices()[0] as usize) else {
                        continue;
                    };
                    // The impulse rapier applies to collider 1 along -n (pushing it away
                    // from collider 2) and its friction; collider 2 gets the opposite.
                    let f1 = (-n * pt.data.impulse + pt.data.warmstart_tangent_world) / dt;
                    let (p1, p2) = m.data.solver_contact_world_points(sc, &self.world.bodies);
                    let p = (p1 + p2) * 0.5;
                    for (b, f) in [(b1, f1), (b2, -f1)] {
                        if let Some(b) = b {
                            let t = (p - c).cross(f);
                            let row = &mut out[6 * b..6 * b + 6];
                            for (o, x) in row.iter_mut().zip([t.x, t.y, t.z, f.x, f.y, f.z]) {
                                *o += x;
                            }
                        }
                    }
                }
            }
        }
    }

    /// Gear of each actuator times the control range, in actuator order (torque =
    /// this × darl's action).
    pub fn actuator_gears(&self) -> Vec<f32> {
        ACTUATOR_TO_DOF
            .iter()
            .map(|&j| self.dofs[j].gear * CTRL_RANGE)
            .collect()
    }

    /// Capsules and spheres in world coordinates (end points and radius) for drawing.
    pub fn capsules(&self) -> Vec<([f32; 3], [f32; 3], f32)> {
        let mut out = Vec::new();
        for (b, def) in BODIES.iter().enumerate() {
            let (pose, _) = self.body_pose(b);
            for g in def.geoms {
                let (a, e) = match g.shape {
                    Shape::Capsule { from, to } => {
                        (pose.transform_point(v3(from)), pose.transform_point(v3(to)))
                    }
                    Shape::Sphere { pos } => {
                        let p = pose.transform_point(v3(pos));
                        (p, p)
                    }
                };
                out.push(([a.x, a.y, a.z], [e.x, e.y, e.z], g.radius));
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn masses_and_inertias_match_mujocos_compiler() {
        // sim/docs/humanoid-v4.md §2b (MuJoCo's formulas; the masses also agree with an
        // independent listing).
        let want: [(usize, f32, [f32; 3], [f32; 6]); 4] = [
            (
                0,
                8.9075,
                [-0.00254, 0.0, 0.03466],
                [0.17315, 0.15401, 0.04121, 0.0, -0.00350, 0.0],
            ),
            (
                3,
                4.7518,
                [0.0, 0.005, -0.17],
                [0.07495, 0.07489, 0.00829, 0.0, 0.0, 0.00196],
            ),
            (
                9,
                1.6611,
                [0.08, -0.08, -0.08],
                [0.01103, 0.01103, 0.01103, 0.00487, 0.00487, -0.00487],
            ),
            (
                10,
                1.2295,
                [0.10962, 0.10962, 0.10962],
                [0.00932, 0.00932, 0.00932, -0.00435, -0.00435, -0.00435],
            ),
        ];
        for (b, m, com, i) in want {
            let got = body_inertia(&BODIES[b]);
            assert!((got.mass - m).abs() < 1e-4, "body {b}: mass {}", got.mass);
            assert!(
                (got.com - v3(com)).abs().max_element() < 1e-5,
                "body {b} com {:?}",
                got.com
            );
            let gi = got.inertia;
            let entries = [
                gi.x_axis.x,
                gi.y_axis.y,
                gi.z_axis.z,
                gi.y_axis.x,
                gi.z_axis.x,
                gi.z_axis.y,
            ];
            for k in 0..6 {
                assert!(
                    (entries[k] - i[k]).abs() < 2e-5,
                    "body {b} inertia {entries:?}"
                );
            }
        }
        let total: f32 = BODIES.iter().map(|d| body_inertia(d).mass).sum();
        assert!((total - 42.1160).abs() < 1e-3, "{total}");
    }

    fn rest(knees_at_zero: bool) -> HumanoidRobot {
        let mut dq = [0.0; 24];
        if knees_at_zero {
            dq[7 + 6] = -KNEE_INIT;
            dq[7 + 10] = -KNEE_INIT;
        }
        HumanoidRobot::build(&DynamicsParams::default(), &dq, &[0.0; 23])
    }

    fn extra(r: &HumanoidRobot) -> Vec<f32> {
        let mut out = vec![0.0; 331];
        r.write_extra_obs(&mut out);
        out
    }

    #[test]
    fn cinert_at_qpos0_matches_the_hand_computed_table() {
        // sim/docs/humanoid-v4.md, "Reference values for a unit test" (MuJoCo's
        // formulas by hand; the knees at MuJoCo's 0, outside their range, on purpose).
        let want: [(usize, [f32; 10]); 4] = [
            (
                1,
                [
                    2.3029, 2.2865, 0.0439, 0.0, 0.0727, 0.0, -0.1558, 0.0, 4.3556, 8.9075,
                ],
            ),
            (
                4,
                [
                    0.2729, 0.2324, 0.0536, -0.0102, -0.0189, -0.0796, -0.1075, -0.4514, -0.8585,
                    4.7518,
                ],
            ),
            (
                6,
                [
                    1.0488, 1.0351, 0.0189, -0.0029, -0.0242, -0.1215, -0.0317, -0.1590, -1.3495,
                    1.7671,
                ],
            ),
            (
                11,
                [
                    0.3227, 0.3444, 0.1731, 0.0768, -0.1543, 0.1269, 0.3377, -0.2956, 0.5458,
                    1.2295,
                ],
            ),
        ];
        let r = rest(true);
        let c = r.center_of_mass();
        assert!(
            (c - Vector::new(0.01496, 0.0, 0.94568)).length() < 1e-4,
            "{c:?}"
        );
        let obs = extra(&r);
        assert!(
            obs[..10].iter().all(|&v| v == 0.0),
            "the world's row is zero"
        );
        for (b, row) in want {
            let got = &obs[10 * b..10 * b + 10];
            for (g, w) in got.iter().zip(row) {
                assert!((g - w).abs() < 2e-4, "body {b}: {got:?} vs {row:?}");
            }
        }
        // At rest: no velocity, no actuator force, no contact.
        assert!(obs[140..].iter().all(|&v| v.abs() < 1e-6));
    }

    #[test]
    fn hinges_compose_in_mujocos_order_about_their_anchor() {
        // Right hip x, z, y then the knee: thigh = pelvis · R(x, a) R(z, b) R(y, c)
        // about the hip (the thigh origin); the shin turns about its anchor (0, 0, 0.02).
        let (a, b, c, k) = (0.05, -0.2, -0.4, -0.6);
        let mut dq = [0.0; 24];
        dq[7 + 3] = a;
        dq[7 + 4] = b;
        dq[7 + 5] = c;
        dq[7 + 6] = k - KNEE_INIT;
        let r = HumanoidRobot::build(&DynamicsParams::default(), &dq, &[0.0; 23]);
        for (j, want) in [(3, a), (4, b), (5, c), (6, k)] {
            assert!(
                (r.qpos[7 + j] - want).abs() < 1e-5,
                "hinge {j}: {}",
                r.qpos[7 + j]
            );
        }
        let at =
            |x: f32, y: f32, z: f32, ang: f32| Rotation::from_axis_angle(Vector::new(x, y, z), ang);
        let pelvis = r.body_pose(2).0;
        let thigh = r.body_pose(3).0;
        let want =
            pelvis.rotation * at(1.0, 0.0, 0.0, a) * at(0.0, 0.0, 1.0, b) * at(0.0, 1.0, 0.0, c);
        assert!(
            thigh.rotation.dot(want).abs() > 1.0 - 1e-5,
            "{:?} vs {want:?}",
            thigh.rotation
        );
        let hip = pelvis.transform_point(v3(BODIES[3].pos));
        assert!((thigh.translation - hip).length() < 1e-5);
        let shin = r.body_pose(4).0;
        let knee_anchor = thigh.transform_point(v3(BODIES[4].pos) + Vector::new(0.0, 0.0, 0.02));
        let want = thigh.rotation * at(0.0, -1.0, 0.0, k);
        assert!(
            shin.rotation.dot(want).abs() > 1.0 - 1e-5,
            "{:?} vs {want:?}",
            shin.rotation
        );
        assert!((shin.transform_point(Vector::new(0.0, 0.0, 0.02)) - knee_anchor).length() < 1e-5);
        // The foot rides on the shin.
        let foot = r.body_pose(5).0;
        assert!(
            (foot.translation - shin.transform_point(Vector::new(0.0, 0.0, -0.45))).length() < 1e-5
        );
    }

    #[test]
    fn a_translating_robot_has_the_same_cvel_everywhere() {
        let v = [0.3, -0.2, 0.1];
        let mut qvel = [0.0; 23];
        qvel[..3].copy_from_slice(&v);
        let r = HumanoidRobot::build(&DynamicsParams::default(), &[0.0; 24], &qvel);
        for (got, want) in r.qvel[..3].iter().zip(v) {
            assert!((got - want).abs() < 1e-5, "{:?}", &r.qvel[..6]);
        }
        let obs = extra(&r);
        for b in 1..=N_BODIES {
            let row = &obs[140 + 6 * b..146 + 6 * b];
            for k in 0..3 {
                assert!(
                    row[k].abs() < 1e-5 && (row[3 + k] - v[k]).abs() < 1e-5,
                    "body {b}: {row:?}"
                );
            }
        }
    }

    /// The robot's linear momentum from rapier's generalized velocities, through each
    /// link's Jacobian at the current pose.
    fn momentum(r: &HumanoidRobot) -> Vector {
        let mb = r
            .world
            .multibody_joints
            .get_multibody(r.root.multibody)
            .expect("live");
        let gv = mb.generalized_velocity().clone_owned();
        let mut jac = rapier3d::math::Jacobian::zeros(mb.ndofs());
        let mut p = Vector::ZERO;
        for l in mb.links() {
            mb.forward_kinematics_single_link(&r.world.bodies, l.link_id(), None, Some(&mut jac));
            let v6 = &jac * &gv;
            p += Vector::new(v6[0], v6[1], v6[2]) * r.world.bodies[l.rigid_body_handle()].mass();
        }
        p
    }

    /// Sum of the cfrc_ext rows: (torque about c, force).
    fn contact_wrench(r: &HumanoidRobot) -> (Vector, Vector) {
        let obs = extra(r);
        let (mut t, mut f) = (Vector::ZERO, Vector::ZERO);
        for b in 1..=N_BODIES {
            let row = &obs[247 + 6 * b..253 + 6 * b];
            t += Vector::new(row[0], row[1], row[2]);
            f += Vector::new(row[3], row[4], row[5]);
        }
        (t, f)
    }

    #[test]
    fn contact_forces_are_the_momentum_change_minus_gravity() {
        // Newton, substep by substep, once the robot has fallen and lies on the floor
        // (zero action): Σ cfrc_ext force = Δp / dt - M g, and at rest that is M g up.
        let mut r = rest(false);
        r.set_controls(&[0.0; N_HINGES]);
        for _ in 0..400 {
            r.step();
        }
        let weight = 42.116 * 9.81;
        assert!(r.qpos[2] < 0.5, "fell: torso z {}", r.qpos[2]);
        // Rapier's resting contacts jitter (one solver iteration per substep), so
        // Newton holds substep by substep, rest only on average.
        let (mut mean_f, mut mean_t) = (Vector::ZERO, Vector::ZERO);
        let n = 50;
        for _ in 0..n {
            let p0 = momentum(&r);
            r.apply_torques();
            r.world.step();
            let dp = (momentum(&r) - p0) / TIMESTEP;
            let (t, f) = contact_wrench(&r);
            let want = dp + Vector::new(0.0, 0.0, weight);
            assert!(
                (f - want).length() < 0.01 * weight,
                "contacts {f:?}, Δp/dt - M g {want:?}"
            );
            mean_f += f / n as f32;
            mean_t += t / n as f32;
        }
        assert!(
            (mean_f.z - weight).abs() < 0.05 * weight,
            "at rest: {mean_f:?}"
        );
        assert!(
            mean_f.x.abs().max(mean_f.y.abs()) < 0.05 * weight,
            "at rest: {mean_f:?}"
        );
        // Gravity acts at c: at rest the contacts' torque about c averages out too.
        assert!(mean_t.length() < 5.0, "torque about c {mean_t:?}");
    }

    #[test]
    fn actuator_forces_are_in_dof_order() {
        let mut r = rest(false);
        let mut a = [0.0; N_HINGES];
        a[0] = 1.0; // abdomen_y
        a[1] = -0.5; // abdomen_z
        a[5] = 0.25; // right_hip_y (gear 300)
        r.set_controls(&a);
        let obs = extra(&r);
        let q = &obs[224..247];
        assert!(q[..6].iter().all(|&v| v == 0.0));
        assert_eq!((q[6], q[7], q[8]), (-0.5 * 40.0, 40.0, 0.0));
        assert_eq!(q[6 + 5], 0.25 * 120.0);
    }

    #[test]
    fn collision_filter_excludes_mujocos_pairs() {
        // §1: same weld group or parent-child weld groups.
        let excluded = [
            (5, 6),
            (8, 9),
            (1, 2),
            (2, 3),
            (3, 4),
            (3, 7),
            (4, 5),
            (4, 6),
            (7, 8),
            (7, 9),
            (1, 10),
            (1, 12),
            (10, 11),
            (12, 13),
        ];
        for a in 1..=N_BODIES {
            for b in 1..=N_BODIES {
                let want = a != b && !excluded.contains(&(a, b)) && !excluded.contains(&(b, a));
                assert_eq!(collides(a, b), want, "{a}-{b}");
            }
        }
    }
}
