//! Task names and their constants (Gymnasium MuJoCo v4 semantics).

use crate::SimError;
use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// The four robots.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Robot {
    /// One-legged planar hopper (rapier2d).
    Hopper,
    /// Two-legged planar walker (rapier2d).
    Walker2d,
    /// Planar cheetah (rapier2d).
    HalfCheetah,
    /// Four-legged ant (rapier3d).
    Ant,
}

/// Variations of a robot's task.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Variant {
    /// The Gymnasium v4 task.
    Default,
    /// Reward minus `3 ‖a‖²` (the paper's energy-limited tasks).
    EnergyLimited,
    /// Ant with two crippled back legs (the DisableAnt transfer task).
    Disabled,
}

/// A task: a robot and a variant, named like `hopper`, `energylim-ant`, `disable-ant`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub struct Task {
    /// Which robot.
    pub robot: Robot,
    /// Which reward/model variant.
    pub variant: Variant,
}

/// Weight of the extra action penalty of the energy-limited tasks.
pub const ENERGY_PENALTY: f32 = 3.0;

/// Episodes are truncated after this many control steps.
pub const MAX_EPISODE_STEPS: u32 = 1000;

impl Task {
    /// Every task name `Task::from_str` accepts.
    pub const ALL_NAMES: [&'static str; 9] = [
        "hopper",
        "walker2d",
        "halfcheetah",
        "ant",
        "energylim-hopper",
        "energylim-walker2d",
        "energylim-halfcheetah",
        "energylim-ant",
        "disable-ant",
    ];

    /// The default-variant task of a robot.
    pub const fn new(robot: Robot) -> Self {
        Self {
            robot,
            variant: Variant::Default,
        }
    }

    /// Observation size: qpos without the x (and, for Ant, y) root coordinate, plus qvel.
    pub const fn obs_dim(&self) -> usize {
        match self.robot {
            Robot::Hopper => 11,
            Robot::Walker2d | Robot::HalfCheetah => 17,
            Robot::Ant => 27,
        }
    }

    /// Action size; actions live in `[-1, 1]^act_dim`.
    pub const fn act_dim(&self) -> usize {
        match self.robot {
            Robot::Hopper => 3,
            Robot::Walker2d | Robot::HalfCheetah => 6,
            Robot::Ant => 8,
        }
    }

    /// Seconds of simulated time per control step.
    pub const fn control_dt(&self) -> f32 {
        match self.robot {
            Robot::Hopper | Robot::Walker2d => 0.008,
            Robot::HalfCheetah | Robot::Ant => 0.05,
        }
    }

    /// Weight of the `‖a‖²` control cost of the v4 task.
    pub const fn ctrl_cost_weight(&self) -> f32 {
        match self.robot {
            Robot::Hopper | Robot::Walker2d => 1e-3,
            Robot::HalfCheetah => 0.1,
            Robot::Ant => 0.5,
        }
    }

    /// Reward for every step alive (0 for HalfCheetah, which has no healthy term).
    pub const fn healthy_reward(&self) -> f32 {
        match self.robot {
            Robot::HalfCheetah => 0.0,
            _ => 1.0,
        }
    }

    /// Weight of the additional action penalty (non-zero only for energy-limited tasks).
    pub const fn energy_penalty(&self) -> f32 {
        match self.variant {
            Variant::EnergyLimited => ENERGY_PENALTY,
            _ => 0.0,
        }
    }

    /// The transfer-task ξ of the paper's Appendix B.2: 1.5 for default tasks, 0.5 for energy-limited ones.
    pub const fn default_xi(&self) -> f32 {
        match self.variant {
            Variant::EnergyLimited => 0.5,
            _ => 1.5,
        }
    }

    /// Number of actuated hinge joints (the dofs a per-dof damping scale addresses).
    pub const fn n_joints(&self) -> usize {
        self.act_dim()
    }

    /// The canonical name.
    pub fn name(&self) -> &'static str {
        let base = match self.robot {
            Robot::Hopper => 0,
            Robot::Walker2d => 1,
            Robot::HalfCheetah => 2,
            Robot::Ant => 3,
        };
        match self.variant {
            Variant::Default => Self::ALL_NAMES[base],
            Variant::EnergyLimited => Self::ALL_NAMES[base + 4],
            Variant::Disabled => Self::ALL_NAMES[8],
        }
    }
}

impl FromStr for Task {
    type Err = SimError;

    fn from_str(s: &str) -> Result<Self, SimError> {
        let lower = s.trim().to_ascii_lowercase();
        let (variant, base) = if let Some(rest) = lower.strip_prefix("energylim-") {
            (Variant::EnergyLimited, rest)
        } else if let Some(rest) = lower.strip_prefix("disable-") {
            (Variant::Disabled, rest)
        } else {
            (Variant::Default, lower.as_str())
        };
        let robot = match base {
            "hopper" => Robot::Hopper,
            "walker2d" | "walker" => Robot::Walker2d,
            "halfcheetah" | "cheetah" => Robot::HalfCheetah,
            "ant" => Robot::Ant,
            _ => return Err(SimError::UnknownTask(s.to_string())),
        };
        if variant == Variant::Disabled && robot != Robot::Ant {
            return Err(SimError::UnknownTask(s.to_string()));
        }
        Ok(Self { robot, variant })
    }
}

impl TryFrom<String> for Task {
    type Error = SimError;
    fn try_from(s: String) -> Result<Self, SimError> {
        s.parse()
    }
}

impl From<Task> for String {
    fn from(t: Task) -> String {
        t.name().to_string()
    }
}

impl fmt::Display for Task {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_name_round_trips() {
        for name in Task::ALL_NAMES {
            let t: Task = name.parse().expect("known name");
            assert_eq!(t.name(), name);
        }
    }

    #[test]
    fn unknown_names_are_refused() {
        assert!("humanoid".parse::<Task>().is_err());
        assert!("disable-hopper".parse::<Task>().is_err());
    }

    #[test]
    fn dims_follow_gymnasium_v4() {
        let dims: Vec<_> = ["hopper", "walker2d", "halfcheetah", "ant"]
            .iter()
            .map(|n| {
                let t: Task = n.parse().expect("known");
                (t.obs_dim(), t.act_dim())
            })
            .collect();
        assert_eq!(dims, vec![(11, 3), (17, 6), (17, 6), (27, 8)]);
    }
}
