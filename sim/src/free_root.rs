//! The state of a 3D robot on a free-floating multibody root (the Ant, the
//! Humanoid) in MuJoCo's terms: the initial offsets written into rapier's
//! generalized coordinates, and the free joint's qpos and qvel read back.

use rapier3d::prelude::*;

/// Moves `mb`, built at its rest pose, by MuJoCo's free-joint offsets `root_dq`
/// (x, y, z, then (w, x, y, z) added to the identity quaternion and renormalized)
/// and sets its root velocity `root_v` (6 entries) and, per hinge, `(dof, offset,
/// rate)`; the links' poses follow.
pub(crate) fn set_initial_state(
    mb: &mut Multibody,
    bodies: &mut RigidBodySet,
    root_dq: &[f32],
    root_v: &[f32],
    hinges: impl Iterator<Item = (usize, f32, f32)>,
) {
    let n = mb.ndofs();
    let mut disp = vec![0.0; n];
    disp[..3].copy_from_slice(&root_dq[..3]);
    let q = Rotation::from_xyzw(root_dq[4], root_dq[5], root_dq[6], 1.0 + root_dq[3]).normalize();
    let scaled_axis = q.to_scaled_axis();
    disp[3] = scaled_axis.x;
    disp[4] = scaled_axis.y;
    disp[5] = scaled_axis.z;
    let mut vel = vec![0.0; n];
    vel[..6].copy_from_slice(&root_v[..6]);
    for (dof, offset, rate) in hinges {
        disp[dof] = offset;
        vel[dof] = rate;
    }
    // The multibody root starts at the identity: take the torso's pose first.
    mb.forward_kinematics(bodies, true);
    mb.apply_displacements(&disp);
    mb.generalized_velocity_mut().copy_from_slice(&vel);
    mb.forward_kinematics(bodies, false);
    mb.update_rigid_bodies(bodies, true);
}

/// Writes MuJoCo's free-joint state of `torso` (its frame origin): qpos `[x, y, z, qw,
/// qx, qy, qz]` and qvel `[v (world, at the origin), ω (body frame)]`.
pub(crate) fn read_root_state(torso: &RigidBody, qpos: &mut [f32], qvel: &mut [f32]) {
    let origin = torso.translation();
    let rot = *torso.rotation();
    let w = torso.angvel();
    let v = torso.linvel() + w.cross(origin - torso.center_of_mass());
    let w_body = rot.inverse() * w;
    qpos[..7].copy_from_slice(&[origin.x, origin.y, origin.z, rot.w, rot.x, rot.y, rot.z]);
    qvel[..6].copy_from_slice(&[v.x, v.y, v.z, w_body.x, w_body.y, w_body.z]);
}
