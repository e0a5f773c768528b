//! The knobs of reward learning ([`RewardConfig`]): the paper's values per algorithm
//! and task, the house's departures from them, and their checks.

use crate::algo::Algo;
use crate::error::LearnerError;
use darl_reward::{LearnerData, NormSpace, RewardForm, paper};
use darl_sim::Task;
use serde::{Deserialize, Serialize};

/// The knobs of reward learning; [`RewardConfig::paper`] fills them from the paper's
/// tables, [`RewardConfig::defaults`] with the house's departures from them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RewardConfig {
    /// Method.
    pub algo: Algo,
    /// MI weight η (DARL; 0 for the others).
    pub eta: f32,
    /// PPO rounds per iteration of Algorithm 2.
    pub g_steps: usize,
    /// Discriminator updates per iteration.
    pub d_steps: usize,
    /// Gradient steps per discriminator update: the learner batch (and as many expert
    /// rows) is split into this many minibatches (the paper does not say; 5 = PPO's).
    pub disc_minibatches: usize,
    /// Discriminator learning rate (RMSProp).
    pub disc_lr: f32,
    /// Transition-net steps per iteration.
    pub transition_steps: usize,
    /// Rows per transition-net step (half from `R`, half from `B^E`).
    pub transition_batch: usize,
    /// Snapshot interval H, in iterations.
    pub backup_interval: usize,
    /// Capacity of the memory buffer `R`, in transitions.
    pub memory_capacity: usize,
    /// Also snapshot the single-discriminator methods every H iterations (for the
    /// policy-dependency analysis; their reward stays the current discriminator's).
    #[serde(default)]
    pub keep_snapshots: bool,
    /// Space of Eq. 8–10 in the exported ensemble (paper-silent; see
    /// [`darl_reward::NormSpace`]). Learning never reads it.
    #[serde(default)]
    pub ensemble_space: NormSpace,
    /// Learner data behind `D_learner_i` in the exported ensemble (paper-silent).
    #[serde(default)]
    pub d_learner: LearnerData,
    /// Learner rows of each discriminator update when `g_steps > 1` (paper-silent).
    #[serde(default)]
    pub disc_data: DiscData,
    /// DAC's gradient penalty λ on the discriminator's input (0: none, the paper's
    /// description of its baselines; DAC's code: 10). GAIL family only.
    #[serde(default)]
    pub grad_penalty: f32,
}

/// Which learner rows a discriminator update of Algorithm 2 trains on (line "Update
/// ψ, φ by Eq. 7 with B^π and B^E", after `g_steps` batches). The paper does not say.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum DiscData {
    /// The last batch `B^π` (Algorithm 2 read literally; the other `g_steps − 1`
    /// batches reach only `R`).
    #[default]
    Last,
    /// All `g_steps` batches of the iteration (as the imitation library's GAIL trains
    /// its discriminator on everything the generator collected that round), in the
    /// same number of minibatch steps.
    Iteration,
}

impl std::str::FromStr for DiscData {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "last" => Ok(Self::Last),
            "iteration" => Ok(Self::Iteration),
            _ => Err(format!("unknown disc data {s:?} (one of: last, iteration)")),
        }
    }
}

impl std::fmt::Display for DiscData {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::Last => "last",
            Self::Iteration => "iteration",
        })
    }
}

impl RewardConfig {
    /// The paper's settings of `algo` on `task`.
    pub fn paper(algo: Algo, task: Task) -> Result<Self, LearnerError> {
        let name = task.name();
        let eta = match algo {
            Algo::Darl => paper::eta(name).ok_or_else(|| {
                LearnerError::Mismatch(format!("the paper gives no η for {name}"))
            })?,
            _ => 0.0,
        };
        Ok(Self {
            algo,
            eta,
            g_steps: paper::g_steps(algo.name(), name),
            d_steps: paper::d_steps(algo.name()),
            disc_minibatches: 5,
            disc_lr: paper::DISCRIMINATOR_LR,
            transition_steps: paper::TRANSITION_STEPS,
            transition_batch: paper::TRANSITION_BATCH,
            backup_interval: paper::backup_interval(name),
            memory_capacity: 5_000_000,
            keep_snapshots: false,
            ensemble_space: NormSpace::default(),
            d_learner: LearnerData::default(),
            disc_data: DiscData::default(),
            grad_penalty: 0.0,
        })
    }

    /// The house defaults of `algo` on `task`: the paper's settings but for DARL's η,
    /// which keeps the paper's `η × transition loss` in our normalized state space
    /// where we have measured our loss ([`crate::eta`]).
    pub fn defaults(algo: Algo, task: Task) -> Result<Self, LearnerError> {
        let mut c = Self::paper(algo, task)?;
        if algo == Algo::Darl
            && let Some(eta) = crate::eta::default_eta(task.name())
        {
            c.eta = eta;
        }
        Ok(c)
    }

    /// The form of Eq. 8-11 in which DARL and GAIL-E export their snapshots.
    pub fn ensemble_form(&self) -> RewardForm {
        RewardForm::normalized(self.ensemble_space, self.d_learner)
    }

    /// A short name for how it departs from [`RewardConfig::paper`] on `task`
    /// (`""` for none, else e.g. `"-eta0.1464-g1-d1"`): run folders of different
    /// settings then never share a name.
    pub fn departures(&self, task: Task) -> Result<String, LearnerError> {
        let p = Self::paper(self.algo, task)?;
        let mut t = String::new();
        if self.eta != p.eta {
            t += &format!("-eta{}", self.eta);
        }
        if self.g_steps != p.g_steps {
            t += &format!("-g{}", self.g_steps);
        }
        if self.d_steps != p.d_steps {
            t += &format!("-d{}", self.d_steps);
        }
        if self.disc_data != p.disc_data {
            t += &format!("-disc{}", self.disc_data);
        }
        if self.ensemble_space != p.ensemble_space {
            t += &format!("-{}", self.ensemble_space);
        }
        if self.d_learner != p.d_learner {
            t += &format!("-dl{}", self.d_learner);
        }
        if self.grad_penalty != p.grad_penalty {
            t += &format!("-gp{}", self.grad_penalty);
        }
        if self.disc_minibatches != p.disc_minibatches {
            t += &format!("-dm{}", self.disc_minibatches);
        }
        if self.disc_lr != p.disc_lr {
            t += &format!("-lr{}", self.disc_lr);
        }
        Ok(t)
    }

    /// Checks the numbers (also done by [`RewardLearner::new`](crate::RewardLearner::new)).
    pub fn validate(&self) -> Result<(), LearnerError> {
        let bad = |w: &str| Err(LearnerError::Mismatch(format!("reward config: {w}")));
        if self.g_steps == 0 || self.d_steps == 0 || self.disc_minibatches == 0 {
            return bad("g_steps, d_steps and disc_minibatches must be positive");
        }
        if self.backup_interval == 0 || self.transition_batch < 2 {
            return bad("backup_interval must be positive and transition_batch at least 2");
        }
        if !(self.eta >= 0.0 && self.eta.is_finite()) {
            return bad("eta must be a finite number >= 0");
        }
        if !(self.disc_lr > 0.0 && self.disc_lr.is_finite()) {
            return bad("disc_lr must be a finite number > 0");
        }
        if self.eta > 0.0 && self.algo != Algo::Darl {
            return bad("only darl uses eta");
        }
        if !(self.grad_penalty >= 0.0 && self.grad_penalty.is_finite()) {
            return bad("grad_penalty must be a finite number >= 0");
        }
        if self.grad_penalty > 0.0
            && !matches!(
                self.algo,
                Algo::Gail | Algo::GailB | Algo::GailDac | Algo::GailE
            )
        {
            return bad(
                "grad_penalty is for the plain discriminators of gail, gail-b, gail-dac and gail-e",
            );
        }
        if self.disc_data == DiscData::Iteration
            && (self.algo.uses_replay() || matches!(self.algo, Algo::AirlSa | Algo::AirlSo))
        {
            return bad(
                "disc_data iteration is for the on-policy GAIL family and DARL (AIRL \
                        needs each row's log π, the replay methods sample R)",
            );
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use darl_sim::Robot;

    #[test]
    fn departures_name_every_setting_that_differs_from_the_paper() {
        let task = Task::new(Robot::Hopper);
        let mut rc = RewardConfig::paper(Algo::Darl, task).expect("config");
        assert_eq!(rc.departures(task).expect("ok"), "");
        (rc.eta, rc.g_steps, rc.disc_data) = (0.0, 1, DiscData::Iteration);
        rc.d_learner = LearnerData::Buffer;
        assert_eq!(
            rc.departures(task).expect("ok"),
            "-eta0-g1-disciteration-dlbuffer"
        );
    }
}
