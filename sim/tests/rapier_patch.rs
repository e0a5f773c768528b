//! The vendored rapier patch (vendor/README.md) skips the opening forward kinematics of
//! a step when nothing changed the multibody. These tests change a multibody between
//! steps in the ways a user can and check that the step sees the change exactly as if
//! the user had run the forward kinematics themselves.

use rapier3d::prelude::*;

/// A free-floating torso with a two-hinge leg, in the air under gravity, plus a floor.
fn world() -> (PhysicsWorld, RigidBodyHandle, MultibodyJointHandle) {
    let mut w = PhysicsWorld::new();
    w.gravity = Vector::new(0.0, 0.0, -9.81);
    w.integration_parameters.dt = 0.01;
    w.insert(
        RigidBodyBuilder::fixed(),
        ColliderBuilder::halfspace(rapier3d::na::Unit::new_unchecked(Vector::Z)),
    );
    let (torso, _) = w.insert(
        RigidBodyBuilder::dynamic().translation(Vector::new(0.0, 0.0, 1.0)),
        ColliderBuilder::ball(0.2),
    );
    // The leg's two segments: capsules along x, each hinged about y to the previous part.
    let segment = |w: &mut PhysicsWorld, x: f32| {
        w.insert(
            RigidBodyBuilder::dynamic().translation(Vector::new(x, 0.0, 1.0)),
            ColliderBuilder::capsule_x(0.15, 0.05),
        )
        .0
    };
    let hinge = |limits: [f32; 2]| {
        RevoluteJointBuilder::new(Vector::Y)
            .local_anchor1(Vector::new(0.15, 0.0, 0.0))
            .local_anchor2(Vector::new(-0.15, 0.0, 0.0))
            .limits(limits)
            .contacts_enabled(false)
    };
    let thigh = segment(&mut w, 0.3);
    let shin = segment(&mut w, 0.6);
    w.insert_multibody_joint(torso, thigh, hinge([-0.5, 0.5]));
    let knee = w
        .insert_multibody_joint(thigh, shin, hinge([-1.0, 0.2]))
        .expect("a valid chain");
    (w, torso, knee)
}

/// Every body's pose and velocity, bit for bit.
fn state(w: &PhysicsWorld) -> Vec<u32> {
    w.bodies
        .iter()
        .flat_map(|(_, rb)| {
            let p = rb.position();
            [
                p.translation.x,
                p.translation.y,
                p.translation.z,
                p.rotation.x,
                p.rotation.y,
                p.rotation.z,
                p.rotation.w,
                rb.linvel().x,
                rb.linvel().z,
                rb.angvel().y,
            ]
        })
        .map(f32::to_bits)
        .collect()
}

fn steps(w: &mut PhysicsWorld, n: usize) {
    for _ in 0..n {
        w.step();
    }
}

#[test]
fn coordinates_changed_between_steps_act_as_with_explicit_forward_kinematics() {
    // Same history; then the knee is bent through `get_mut`. One world lets the step do
    // the forward kinematics, the other runs it by hand first; the steps must agree.
    let bend = |w: &mut PhysicsWorld, knee: MultibodyJointHandle, by_hand: bool| {
        let (mb, _) = w.multibody_joints.get_mut(knee).expect("knee");
        let mut disp = vec![0.0; mb.ndofs()];
        disp[mb.ndofs() - 1] = -0.4;
        mb.apply_displacements(&disp);
        if by_hand {
            mb.forward_kinematics(&w.bodies, false);
            mb.update_rigid_bodies(&mut w.bodies, true);
        }
    };
    let (mut a, _, knee_a) = world();
    let (mut b, _, knee_b) = world();
    steps(&mut a, 20);
    steps(&mut b, 20);
    let before = state(&a);
    assert_eq!(before, state(&b));
    bend(&mut a, knee_a, false);
    bend(&mut b, knee_b, true);
    steps(&mut a, 10);
    steps(&mut b, 10);
    assert_eq!(state(&a), state(&b));
    // And the bend took effect: a world never bent is elsewhere by then.
    let (mut c, _, _) = world();
    steps(&mut c, 30);
    assert_ne!(state(&a), state(&c));
}

#[test]
fn a_root_moved_between_steps_moves_the_whole_multibody() {
    let (mut w, torso, _) = world();
    steps(&mut w, 5);
    let x0 = w.bodies[torso].translation().x;
    let mut pose = *w.bodies[torso].position();
    pose.translation.x += 2.0;
    w.bodies[torso].set_position(pose, true);
    steps(&mut w, 1);
    let moved = w.bodies[torso].translation().x - x0;
    assert!((moved - 2.0).abs() < 0.05, "torso moved {moved} m");
    // The links follow the root (the leg stays attached).
    for (_, rb) in w.bodies.iter() {
        if rb.is_dynamic() {
            let d = rb.translation().x - w.bodies[torso].translation().x;
            assert!((-0.1..0.8).contains(&d), "a link {d} m from the torso");
        }
    }
}
