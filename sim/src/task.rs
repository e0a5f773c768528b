//! Task names and their constants (Gymnasium MuJoCo v4 semantics).

use crate::SimError;
use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// The five robots.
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
    /// Humanoid (rapier3d), 17 actuators.
    Humanoid,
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
    pub const ALL_NAMES: [&'static str; 10] = [
        "hopper",
        "walker2d",
        "halfcheetah",
        "ant",
        "humanoid",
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

    /// Observation size: qpos without the x (and, for Ant and Humanoid, y) root
    /// coordinate, plus qvel; Humanoid adds cinert, cvel, qfrc_actuator and cfrc_ext.
    pub const fn obs_dim(&self) -> usize {
        match self.robot {
            Robot::Hopper => 11,
            Robot::Walker2d | Robot::HalfCheetah => 17,
            Robot::Ant => 27,
            Robot::Humanoid => 376,
        }
    }

    /// Action size; actions live in `[-1, 1]^act_dim` (see [`Task::ctrl_range`]).
    pub const fn act_dim(&self) -> usize {
        match self.robot {
            Robot::Hopper => 3,
            Robot::Walker2d | Robot::HalfCheetah => 6,
            Robot::Ant => 8,
            Robot::Humanoid => 17,
        }
    }

    /// The model's control per unit of action: MuJoCo's `ctrl = ctrl_range × action`.
    /// 1 except Humanoid, whose motors' ctrlrange is ±0.4: its actions are rescaled
    /// to [-1, 1] like every other robot's (Gymnasium's `RescaleAction`).
    pub const fn ctrl_range(&self) -> f32 {
        match self.robot {
            Robot::Humanoid => crate::humanoid::CTRL_RANGE,
            _ => 1.0,
        }
    }

    /// Seconds of simulated time per control step.
    pub const fn control_dt(&self) -> f32 {
        match self.robot {
            Robot::Hopper | Robot::Walker2d => 0.008,
            Robot::HalfCheetah | Robot::Ant => 0.05,
            Robot::Humanoid => 0.015,
        }
    }

    /// Weight of the forward velocity in the reward (Humanoid: 1.25, on its centre of mass).
    pub const fn forward_reward_weight(&self) -> f32 {
        match self.robot {
            Robot::Humanoid => 1.25,
            _ => 1.0,
        }
    }

    /// Weight of the `‖ctrl‖²` control cost of the v4 task.
    pub const fn ctrl_cost_weight(&self) -> f32 {
        match self.robot {
            Robot::Hopper | Robot::Walker2d => 1e-3,
            Robot::HalfCheetah | Robot::Humanoid => 0.1,
            Robot::Ant => 0.5,
        }
    }

    /// Reward for every step alive (0 for HalfCheetah, which has no healthy term).
    pub const fn healthy_reward(&self) -> f32 {
        match self.robot {
            Robot::HalfCheetah => 0.0,
            Robot::Humanoid => 5.0,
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
        match (self.variant, self.robot) {
            (Variant::Default, Robot::Hopper) => "hopper",
            (Variant::Default, Robot::Walker2d) => "walker2d",
            (Variant::Default, Robot::HalfCheetah) => "halfcheetah",
            (Variant::Default, Robot::Ant) => "ant",
            (Variant::Default, Robot::Humanoid) => "humanoid",
            (Variant::EnergyLimited, Robot::Hopper) => "energylim-hopper",
            (Variant::EnergyLimited, Robot::Walker2d) => "energylim-walker2d",
            (Variant::EnergyLimited, Robot::HalfCheetah) => "energylim-halfcheetah",
            (Variant::EnergyLimited, Robot::Ant) => "energylim-ant",
            // Not constructible (from_str refuses them); named for completeness.
            (Variant::EnergyLimited, Robot::Humanoid) => "energylim-humanoid",
            (Variant::Disabled, _) => "disable-ant",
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
            "humanoid" => Robot::Humanoid,
            _ => return Err(SimError::UnknownTask(s.to_string())),
        };
        let exists = match variant {
            Variant::Default => true,
            Variant::EnergyLimited => robot != Robot::Humanoid,
            Variant::Disabled => robot == Robot::Ant,
        };
        if !exists {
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
        assert!("humanoid2".parse::<Task>().is_err());
        assert!("disable-hopper".parse::<Task>().is_err());
        assert!("energylim-humanoid".parse::<Task>().is_err());
    }

    #[test]
    fn dims_follow_gymnasium_v4() {
        let dims: Vec<_> = ["hopper", "walker2d", "halfcheetah", "ant", "humanoid"]
            .iter()
            .map(|n| {
                let t: Task = n.parse().expect("known");
                (t.obs_dim(), t.act_dim())
            })
            .collect();
        assert_eq!(dims, vec![(11, 3), (17, 6), (17, 6), (27, 8), (376, 17)]);
    }
}
