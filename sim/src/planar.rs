//! Planar robots (Hopper, Walker2d, HalfCheetah) on rapier2d.
//!
//! MuJoCo's planar robots live in the x-z plane. We map world (x, z) to rapier's
//! (X, Y). The out-of-plane rapier axis is then -y, so a MuJoCo hinge about
//! (0, -1, 0) turns with rapier's angle and one about (0, 1, 0) against it:
//! every hinge carries that `sign`, and observations, limits and torques are
//! converted through it, so what leaves this module is in MuJoCo's convention.

use crate::capsule;
use crate::dynamics::DynamicsParams;
use rapier2d::prelude::*;

/// A capsule geom given by its end points in world coordinates at the model's rest pose.
#[derive(Debug, Clone)]
pub(crate) struct Geom {
    pub a: [f32; 2],
    pub b: [f32; 2],
    pub radius: f32,
    pub friction: f32,
}

/// A MuJoCo capsule given by centre, rotation about y (`axisangle="0 1 0 angle"`) and
/// half-length, the way the HalfCheetah model writes them.
pub(crate) fn geom_axisangle(
    centre: [f32; 2],
    angle: f32,
    half_len: f32,
    radius: f32,
    friction: f32,
) -> Geom {
    // Rotating MuJoCo's default capsule axis (z) about y by `angle` gives (sin, cos) in (x, z).
    let d = [angle.sin() * half_len, angle.cos() * half_len];
    Geom {
        a: [centre[0] - d[0], centre[1] - d[1]],
        b: [centre[0] + d[0], centre[1] + d[1]],
        radius,
        friction,
    }
}

/// A hinge joint between a link and its parent.
#[derive(Debug, Clone)]
pub(crate) struct Hinge {
    /// Joint position, world coordinates at rest.
    pub anchor: [f32; 2],
    /// +1 for a MuJoCo axis (0, -1, 0), -1 for (0, 1, 0).
    pub sign: f32,
    /// Range in MuJoCo's coordinate (radians).
    pub range: [f32; 2],
    pub damping: f32,
    pub armature: f32,
    /// Joint spring stiffness (rest angle 0).
    pub stiffness: f32,
    /// Actuator gear (torque = gear × action).
    pub gear: f32,
}

/// One rigid link.
#[derive(Debug, Clone)]
pub(crate) struct Link {
    pub parent: Option<usize>,
    /// `None` only for the root (the torso), which has MuJoCo's rootx/rootz/rooty dofs.
    pub hinge: Option<Hinge>,
    pub geoms: Vec<Geom>,
}

/// A planar robot description, in MuJoCo's numbers.
#[derive(Debug, Clone)]
pub(crate) struct PlanarModel {
    /// Links in MuJoCo body order; hinge `i` is actuator `i`.
    pub links: Vec<Link>,
    /// Torso frame origin (the rootx/rootz/rooty joint position) at rest.
    pub root: [f32; 2],
    /// +1 / -1: direction of the rooty axis (always (0, 1, 0) in these models, so -1).
    pub root_sign: f32,
    /// Geom density, kg/m³ (ignored when `total_mass` is set).
    pub density: f32,
    /// MuJoCo `settotalmass`: masses rescaled to this total.
    pub total_mass: Option<f32>,
    /// Floor friction (MuJoCo's default geom friction of the model).
    pub floor_friction: f32,
    /// Rapier steps per control step and their length.
    pub physics_steps: usize,
    pub physics_dt: f32,
    /// Rapier solver substeps per physics step.
    pub substeps: usize,
}

impl PlanarModel {
    /// Per-link (mass, local centre of mass list) with the model's density rules applied.
    fn geom_masses(&self) -> Vec<Vec<f32>> {
        let mut masses: Vec<Vec<f32>> = self
            .links
            .iter()
            .map(|l| {
                l.geoms
                    .iter()
                    .map(|g| self.density * capsule::volume(dist(g.a, g.b), g.radius))
                    .collect()
            })
            .collect();
        if let Some(total) = self.total_mass {
            let sum: f32 = masses.iter().flatten().sum();
            for m in masses.iter_mut().flatten() {
                *m *= total / sum;
            }
        }
        masses
    }

    /// Total mass in kg (before any mass scale).
    #[cfg(test)]
    pub fn total_mass(&self) -> f32 {
        self.geom_masses().iter().flatten().sum()
    }

    /// Mass of each link in kg (before any mass scale).
    #[cfg(test)]
    pub fn link_masses(&self) -> Vec<f32> {
        self.geom_masses().iter().map(|l| l.iter().sum()).collect()
    }

    pub fn n_hinges(&self) -> usize {
        self.links.len() - 1
    }
}

fn dist(a: [f32; 2], b: [f32; 2]) -> f32 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

const ROBOT_GROUP: Group = Group::GROUP_1;
const FLOOR_GROUP: Group = Group::GROUP_2;

/// A live rapier2d world holding one planar robot.
pub(crate) struct PlanarRobot {
    world: PhysicsWorld,
    bodies: Vec<RigidBodyHandle>,
    /// Multibody dof index (assembly id) of each hinge.
    dof: Vec<usize>,
    signs: Vec<f32>,
    /// Parent body of each hinge's child link.
    parents: Vec<RigidBodyHandle>,
    root_sign: f32,
    gears: Vec<f32>,
    /// qpos = [x, z, pitch, hinges...], qvel likewise; MuJoCo convention.
    pub qpos: Vec<f32>,
    pub qvel: Vec<f32>,
}

impl PlanarRobot {
    /// Builds the robot at rest with the given dynamics, then moves it by `dq` (MuJoCo
    /// generalized coordinates, length 3 + hinges) and gives it velocity `v`.
    pub fn build(model: &PlanarModel, params: &DynamicsParams, dq: &[f32], v: &[f32]) -> Self {
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::new(0.0, -9.81 * params.gravity_scale);
        world.integration_parameters.dt = model.physics_dt;
        world.integration_parameters.num_solver_iterations = model.substeps;
        // No CCD: it never acts on our robots and costs time (crate docs).
        world.integration_parameters.max_ccd_substeps = 0;
        // No incremental BVH optimization: it never changes this robot's trajectories
        // and costs time (crate docs; the Humanoid keeps it).
        world.broad_phase =
            BroadPhaseBvh::with_optimization_strategy(BvhOptimizationStrategy::None);

        world.insert(
            RigidBodyBuilder::fixed(),
            ColliderBuilder::halfspace(rapier2d::na::Unit::new_unchecked(Vector::Y))
                .friction(model.floor_friction * params.friction_scale)
                .friction_combine_rule(CoefficientCombineRule::Max)
                .collision_groups(InteractionGroups::new(
                    FLOOR_GROUP,
                    ROBOT_GROUP,
                    InteractionTestMode::And,
                )),
        );

        let masses = model.geom_masses();
        let mut bodies = Vec::with_capacity(model.links.len());
        for (li, link) in model.links.iter().enumerate() {
            let origin = match &link.hinge {
                Some(h) => h.anchor,
                None => model.root,
            };
            let body = world.insert_body(
                RigidBodyBuilder::dynamic()
                    .translation(Vector::new(origin[0], origin[1]))
                    .can_sleep(false),
            );
            for (gi, g) in link.geoms.iter().enumerate() {
                let a = Vector::new(g.a[0] - origin[0], g.a[1] - origin[1]);
                let b = Vector::new(g.b[0] - origin[0], g.b[1] - origin[1]);
                let m = masses[li][gi] * params.mass_scale;
                // rapier2d would take mass from the 2D area: set the 3D capsule's instead.
                let inertia = capsule::inertia_perpendicular(m, dist(g.a, g.b), g.radius);
                let mprops = MassProperties::new((a + b) * 0.5, m, inertia);
                world.insert_collider(
                    ColliderBuilder::capsule_from_endpoints(a, b, g.radius)
                        .mass_properties(mprops)
                        .friction(g.friction * params.friction_scale)
                        .friction_combine_rule(CoefficientCombineRule::Max)
                        .collision_groups(InteractionGroups::new(
                            ROBOT_GROUP,
                            FLOOR_GROUP,
                            InteractionTestMode::And,
                        )),
                    Some(body),
                );
            }
            bodies.push(body);
        }

        let mut signs = Vec::new();
        let mut gears = Vec::new();
        let mut parents = Vec::new();
        for (li, link) in model.links.iter().enumerate() {
            let (Some(h), Some(p)) = (&link.hinge, link.parent) else {
                continue;
            };
            let p_origin = match &model.links[p].hinge {
                Some(ph) => ph.anchor,
                None => model.root,
            };
            let (lo, hi) = if h.sign > 0.0 {
                (h.range[0], h.range[1])
            } else {
                (-h.range[1], -h.range[0])
            };
            let joint = RevoluteJointBuilder::new()
                .local_anchor1(Vector::new(
                    h.anchor[0] - p_origin[0],
                    h.anchor[1] - p_origin[1],
                ))
                .local_anchor2(Vector::ZERO)
                .limits([lo, hi])
                .contacts_enabled(false);
            world.insert_multibody_joint(bodies[p], bodies[li], joint);
            parents.push(bodies[p]);
            signs.push(h.sign);
            gears.push(h.gear);
        }

        let mut dof = Vec::with_capacity(signs.len());
        let mut link_ids = Vec::with_capacity(signs.len());
        let root_link = world
            .multibody_joints
            .rigid_body_link(bodies[0])
            .copied()
            .expect("the torso is the multibody root");
        for &b in &bodies[1..] {
            let l = world
                .multibody_joints
                .rigid_body_link(b)
                .copied()
                .expect("every link is jointed");
            let mb = world
                .multibody_joints
                .get_multibody(l.multibody)
                .expect("live multibody");
            dof.push(mb.link(l.id).expect("link id").assembly_id());
            link_ids.push(l.id);
        }
        let mb = world
            .multibody_joints
            .get_multibody_mut(root_link.multibody)
            .expect("live multibody");
        // rapier puts 0.1 damping on every angular dof by default, the free root included.
        mb.damping_mut().fill(0.0);
        mb.armature_mut().fill(0.0);
        for (i, link) in model.links[1..].iter().enumerate() {
            let h = link.hinge.as_ref().expect("non-root links have hinges");
            mb.damping_mut()[dof[i]] = h.damping * params.damping_scale.get(i);
            mb.armature_mut()[dof[i]] = h.armature;
            if h.stiffness != 0.0 {
                // Axis 2 is the angular dof of a 2D joint.
                mb.link_mut(link_ids[i])
                    .expect("link")
                    .joint
                    .set_spring(2, h.stiffness, 0.0);
            }
        }
        let mut robot = Self {
            world,
            bodies,
            dof,
            signs,
            parents,
            root_sign: model.root_sign,
            gears,
            qpos: vec![0.0; 3 + model.n_hinges()],
            qvel: vec![0.0; 3 + model.n_hinges()],
        };
        robot.set_initial_state(root_link, dq, v);
        robot.read_state();
        robot
    }

    fn set_initial_state(&mut self, root: MultibodyLinkId, dq: &[f32], v: &[f32]) {
        let mb = self
            .world
            .multibody_joints
            .get_multibody_mut(root.multibody)
            .expect("live multibody");
        let n = mb.ndofs();
        let mut disp = vec![0.0; n];
        let mut vel = vec![0.0; n];
        // Root dofs: x, z, then the angle (MuJoCo pitch = root_sign × rapier angle).
        disp[0] = dq[0];
        disp[1] = dq[1];
        disp[2] = self.root_sign * dq[2];
        vel[0] = v[0];
        vel[1] = v[1];
        vel[2] = self.root_sign * v[2];
        for (i, (&d, &s)) in self.dof.iter().zip(&self.signs).enumerate() {
            disp[d] = s * dq[3 + i];
            vel[d] = s * v[3 + i];
        }
        // The multibody root starts at the identity: take the torso's pose first.
        mb.forward_kinematics(&self.world.bodies, true);
        mb.apply_displacements(&disp);
        mb.generalized_velocity_mut().copy_from_slice(&vel);
        mb.forward_kinematics(&self.world.bodies, false);
        mb.update_rigid_bodies(&mut self.world.bodies, true);
    }

    /// Holds torques `gear × action` on every hinge for the next control step.
    pub fn set_controls(&mut self, action: &[f32]) {
        for b in &self.bodies {
            self.world.bodies[*b].reset_torques(false);
        }
        // A torque on the child and its opposite on the parent is a pure joint torque.
        for (i, &a) in action.iter().enumerate() {
            let tau = self.signs[i] * self.gears[i] * a;
            let child = self.bodies[i + 1];
            self.world.bodies[child].add_torque(tau, false);
            self.world.bodies[self.parents[i]].add_torque(-tau, false);
        }
    }

    /// Advances one control step.
    pub fn step(&mut self, physics_steps: usize) {
        for _ in 0..physics_steps {
            self.world.step();
        }
        self.read_state();
    }

    /// Refreshes `qpos` / `qvel` from the rapier state.
    fn read_state(&mut self) {
        let torso = &self.world.bodies[self.bodies[0]];
        let origin = torso.translation();
        let com = torso.center_of_mass();
        let w = torso.angvel();
        // MuJoCo's slide joints move the torso frame origin; rapier's linvel is at the COM.
        let r = origin - com;
        let v_origin = torso.linvel() + Vector::new(-w * r.y, w * r.x);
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
        self.qpos[0] = origin.x;
        self.qpos[1] = origin.y;
        self.qpos[2] = self.root_sign * mb.root().joint().coords()[2];
        self.qvel[0] = v_origin.x;
        self.qvel[1] = v_origin.y;
        self.qvel[2] = self.root_sign * w;
        for (i, &b) in self.bodies[1..].iter().enumerate() {
            let lk = self
                .world
                .multibody_joints
                .rigid_body_link(b)
                .copied()
                .expect("jointed");
            let link = mb.link(lk.id).expect("link");
            self.qpos[3 + i] = self.signs[i] * link.joint().coords()[2];
            self.qvel[3 + i] = self.signs[i] * gv[self.dof[i]];
        }
    }

    /// Capsules in world coordinates (x, z, radius) for drawing.
    pub fn capsules(&self) -> Vec<([f32; 2], [f32; 2], f32)> {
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
                    let bb = p.transform_point(cap.segment.b);
                    out.push(([a.x, a.y], [bb.x, bb.y], cap.radius));
                }
            }
        }
        out
    }
}
