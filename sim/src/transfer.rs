//! Transfer tasks: 20 envs whose dynamics are drawn around the original robot.
//!
//! Each perturbed parameter of each env is `1.5^u × original` with `u ~ U(-ξ, ξ)`,
//! drawn independently from a generator seeded by the task's seed (the paper's Appendix B.2).

use crate::{DampingScale, DynamicsParams, SimError, Task};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// Number of envs in a transfer task, as in the paper.
pub const TRANSFER_ENVS: usize = 20;

/// Base of the log-uniform perturbation.
pub const PERTURB_BASE: f32 = 1.5;

/// Which parameters a transfer task perturbs.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Perturb {
    /// Perturb gravity.
    pub gravity: bool,
    /// Perturb joint damping.
    pub dof_damping: bool,
    /// Perturb body masses.
    pub body_mass: bool,
    /// Perturb friction.
    pub friction: bool,
}

impl Perturb {
    /// No perturbation (every env is the original robot).
    pub const NONE: Self = Self {
        gravity: false,
        dof_damping: false,
        body_mass: false,
        friction: false,
    };
}

impl FromStr for Perturb {
    type Err = SimError;

    /// Parses `none`, or names joined by `+`: `gravity`, `dof_damping`, `body_mass`, `friction`.
    fn from_str(s: &str) -> Result<Self, SimError> {
        let mut p = Self::NONE;
        if s.trim() == "none" {
            return Ok(p);
        }
        for part in s.split('+') {
            match part.trim() {
                "gravity" => p.gravity = true,
                "dof_damping" | "damping" => p.dof_damping = true,
                "body_mass" | "mass" => p.body_mass = true,
                "friction" => p.friction = true,
                other => {
                    return Err(SimError::InvalidParam(format!(
                        "unknown perturbation '{other}' (use none, or gravity, dof_damping, body_mass, friction joined by '+')"
                    )));
                }
            }
        }
        Ok(p)
    }
}

impl fmt::Display for Perturb {
    /// The name [`FromStr`] reads back: `none`, or the perturbed parameters joined by `+`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let names = [
            (self.gravity, "gravity"),
            (self.dof_damping, "dof_damping"),
            (self.body_mass, "body_mass"),
            (self.friction, "friction"),
        ]
        .into_iter()
        .filter_map(|(on, name)| on.then_some(name))
        .collect::<Vec<_>>();
        if names.is_empty() {
            f.write_str("none")
        } else {
            f.write_str(&names.join("+"))
        }
    }
}

/// A transfer task: the robot, ξ, what is perturbed and the seed that fixes the 20 envs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TransferTask {
    /// The task every env runs.
    pub task: Task,
    /// Half-width of the exponent range.
    pub xi: f32,
    /// Which parameters are perturbed.
    pub perturb: Perturb,
    /// Seed of the parameter draw.
    pub seed: u64,
    /// Draw damping per hinge (true, as in the first author's public code) or one scalar.
    pub per_dof_damping: bool,
}

impl TransferTask {
    /// A transfer task with the task's default ξ and per-dof damping.
    pub fn new(task: Task, perturb: Perturb, seed: u64) -> Self {
        Self {
            task,
            xi: task.default_xi(),
            perturb,
            seed,
            per_dof_damping: true,
        }
    }

    /// Draws the parameters of the [`TRANSFER_ENVS`] envs; the same seed gives the same draw.
    pub fn sample(&self) -> Result<Vec<DynamicsParams>, SimError> {
        if !(self.xi.is_finite() && self.xi >= 0.0) {
            return Err(SimError::InvalidParam(format!(
                "xi must be finite and >= 0, got {}",
                self.xi
            )));
        }
        // One random stream per parameter kind: the gravity draw of "gravity" and of
        // "gravity+dof_damping" with the same seed is the same, so tasks compare cleanly.
        let stream = |k: u64| {
            let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
            rng.set_stream(k);
            rng
        };
        let (mut g_rng, mut d_rng, mut m_rng, mut f_rng) =
            (stream(1), stream(2), stream(3), stream(4));
        let xi = self.xi;
        let factor = move |rng: &mut ChaCha8Rng| {
            let u: f32 = if xi > 0.0 {
                rng.random_range(-xi..=xi)
            } else {
                0.0
            };
            PERTURB_BASE.powf(u)
        };
        let n = self.task.n_joints();
        let mut out = Vec::with_capacity(TRANSFER_ENVS);
        for _ in 0..TRANSFER_ENVS {
            let mut p = DynamicsParams::default();
            if self.perturb.gravity {
                p.gravity_scale = factor(&mut g_rng);
            }
            if self.perturb.dof_damping {
                p.damping_scale = if self.per_dof_damping {
                    DampingScale::PerDof((0..n).map(|_| factor(&mut d_rng)).collect())
                } else {
                    DampingScale::Scalar(factor(&mut d_rng))
                };
            }
            if self.perturb.body_mass {
                p.mass_scale = factor(&mut m_rng);
            }
            if self.perturb.friction {
                p.friction_scale = factor(&mut f_rng);
            }
            out.push(p);
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_perturbation_prints_a_name_that_parses_back() {
        for bits in 0..16u8 {
            let p = Perturb {
                gravity: bits & 1 != 0,
                dof_damping: bits & 2 != 0,
                body_mass: bits & 4 != 0,
                friction: bits & 8 != 0,
            };
            assert_eq!(p.to_string().parse::<Perturb>().expect("parses"), p);
        }
        assert_eq!(Perturb::NONE.to_string(), "none");
        let both: Perturb = "gravity+dof_damping".parse().expect("parses");
        assert_eq!(both.to_string(), "gravity+dof_damping");
    }
}
