//! Per-env dynamics parameters: multipliers on the robot's original physics.

use crate::SimError;
use serde::{Deserialize, Serialize};

/// Joint-damping multiplier: one for every hinge, or one per hinge.
///
/// The root dofs of every robot have zero damping in the MuJoCo models, so a
/// per-dof scale addresses only the actuated hinges, in actuator order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum DampingScale {
    /// The same multiplier on every hinge.
    Scalar(f32),
    /// One multiplier per hinge (length = `Task::n_joints`).
    PerDof(Vec<f32>),
}

impl DampingScale {
    /// Multiplier of hinge `i`.
    pub fn get(&self, i: usize) -> f32 {
        match self {
            Self::Scalar(s) => *s,
            Self::PerDof(v) => v.get(i).copied().unwrap_or(1.0),
        }
    }
}

/// Multipliers applied to a robot's original dynamics (1.0 everywhere = the original robot).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DynamicsParams {
    /// Multiplier on gravity (9.81 m/s²).
    pub gravity_scale: f32,
    /// Multiplier on the joint damping of every hinge (scalar or per dof).
    pub damping_scale: DampingScale,
    /// Multiplier on every body's mass and inertia.
    pub mass_scale: f32,
    /// Multiplier on every geom's friction coefficient (floor included).
    pub friction_scale: f32,
}

impl Default for DynamicsParams {
    fn default() -> Self {
        Self {
            gravity_scale: 1.0,
            damping_scale: DampingScale::Scalar(1.0),
            mass_scale: 1.0,
            friction_scale: 1.0,
        }
    }
}

/// Number of floats in [`DynamicsParams::write_flat`] for a robot with `n_joints` hinges.
pub const fn flat_len(n_joints: usize) -> usize {
    3 + n_joints
}

impl DynamicsParams {
    /// Checks every multiplier is finite and positive and a per-dof vector has `n_joints` entries.
    pub fn validate(&self, n_joints: usize) -> Result<(), SimError> {
        let check = |name: &str, v: f32| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(SimError::InvalidParam(format!(
                    "{name} must be finite and > 0, got {v}"
                )))
            }
        };
        check("gravity_scale", self.gravity_scale)?;
        check("mass_scale", self.mass_scale)?;
        check("friction_scale", self.friction_scale)?;
        match &self.damping_scale {
            DampingScale::Scalar(s) => check("damping_scale", *s)?,
            DampingScale::PerDof(v) => {
                if v.len() != n_joints {
                    return Err(SimError::InvalidParam(format!(
                        "per-dof damping_scale has {} entries, the robot has {n_joints} hinges",
                        v.len()
                    )));
                }
                for (i, s) in v.iter().enumerate() {
                    check(&format!("damping_scale[{i}]"), *s)?;
                }
            }
        }
        Ok(())
    }

    /// Writes the parameters as `[gravity, mass, friction, damping_0..damping_{n-1}]`,
    /// the fixed layout in which they travel with trajectories.
    pub fn write_flat(&self, n_joints: usize, out: &mut [f32]) {
        out[0] = self.gravity_scale;
        out[1] = self.mass_scale;
        out[2] = self.friction_scale;
        for (i, o) in out[3..3 + n_joints].iter_mut().enumerate() {
            *o = self.damping_scale.get(i);
        }
    }
}
