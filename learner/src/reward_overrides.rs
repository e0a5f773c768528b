//! Departures from the default reward-learning settings, as one set of options shared
//! by the learner's command line and the launcher's topology (ablations such as
//! η = 0, another g_steps/d_steps schedule, the paper-silent ensemble choices).

use crate::error::LearnerError;
use crate::reward_config::{DiscData, RewardConfig};
use darl_reward::{LearnerData, NormSpace};
use serde::{Deserialize, Serialize};

/// What differs from [`RewardConfig::defaults`]; every field left out keeps its value.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, clap::Args)]
#[serde(deny_unknown_fields)]
pub struct RewardOverrides {
    /// DARL's MI-loss weight η instead of the default (the paper's, kept at the
    /// paper's η × transition loss in our state space where measured: HalfCheetah
    /// 0.1464 for the paper's 0.02, Ant 0.00506 for 0.1; 0: the ablation without it).
    #[arg(long)]
    #[serde(default)]
    pub eta: Option<f32>,
    /// PPO rounds per iteration of Algorithm 2 instead of the paper's.
    #[arg(long)]
    #[serde(default)]
    pub g_steps: Option<usize>,
    /// Discriminator updates per iteration instead of the paper's.
    #[arg(long)]
    #[serde(default)]
    pub d_steps: Option<usize>,
    /// Space of Eq. 8-10 in the exported ensemble: probability (the paper) or logit.
    #[arg(long)]
    #[serde(default)]
    pub ensemble_space: Option<NormSpace>,
    /// Learner data behind D_learner_i: batch (the member's own) or buffer (memory R).
    #[arg(long)]
    #[serde(default)]
    pub d_learner: Option<LearnerData>,
    /// Learner rows of each discriminator update: last (the last batch) or iteration
    /// (all g_steps batches of the iteration).
    #[arg(long)]
    #[serde(default)]
    pub disc_data: Option<DiscData>,
    /// DAC's gradient penalty λ on the discriminator's input (GAIL family; DAC's
    /// code uses 10; default none, as the paper describes its baselines).
    #[arg(long)]
    #[serde(default)]
    pub grad_penalty: Option<f32>,
    /// Gradient steps per discriminator update instead of 5 (the paper gives no batch
    /// size: 1 reads its "d_steps" as gradient steps on the whole batch).
    #[arg(long)]
    #[serde(default)]
    pub disc_minibatches: Option<usize>,
    /// Discriminator learning rate instead of the paper's 5e-4.
    #[arg(long)]
    #[serde(default)]
    pub disc_lr: Option<f32>,
}

impl RewardOverrides {
    /// Whether nothing departs from the paper.
    pub fn is_empty(&self) -> bool {
        *self == Self::default()
    }

    /// Applies them to `rc` and checks the result.
    pub fn apply(&self, rc: &mut RewardConfig) -> Result<(), LearnerError> {
        if let Some(e) = self.eta {
            rc.eta = e;
        }
        if let Some(g) = self.g_steps {
            rc.g_steps = g;
        }
        if let Some(d) = self.d_steps {
            rc.d_steps = d;
        }
        if let Some(s) = self.ensemble_space {
            rc.ensemble_space = s;
        }
        if let Some(d) = self.d_learner {
            rc.d_learner = d;
        }
        if let Some(d) = self.disc_data {
            rc.disc_data = d;
        }
        if let Some(g) = self.grad_penalty {
            rc.grad_penalty = g;
        }
        if let Some(m) = self.disc_minibatches {
            rc.disc_minibatches = m;
        }
        if let Some(lr) = self.disc_lr {
            rc.disc_lr = lr;
        }
        rc.validate()
    }

    /// The learner's command-line flags for them.
    pub fn argv(&self) -> darl_protocol::Argv {
        let mut v = darl_protocol::Argv::default();
        v.opt("eta", self.eta)
            .opt("g-steps", self.g_steps)
            .opt("d-steps", self.d_steps)
            .opt("ensemble-space", self.ensemble_space)
            .opt("d-learner", self.d_learner)
            .opt("disc-data", self.disc_data)
            .opt("grad-penalty", self.grad_penalty)
            .opt("disc-minibatches", self.disc_minibatches)
            .opt("disc-lr", self.disc_lr);
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Algo;
    use clap::Parser;
    use darl_sim::{Robot, Task};

    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        o: RewardOverrides,
    }

    #[test]
    fn argv_parses_back_to_the_same_overrides_and_applies() {
        let o = RewardOverrides {
            eta: Some(0.0),
            g_steps: Some(1),
            d_steps: Some(2),
            ensemble_space: Some(NormSpace::Logit),
            d_learner: Some(LearnerData::Buffer),
            disc_data: Some(DiscData::Iteration),
            grad_penalty: None,
            disc_minibatches: Some(1),
            disc_lr: Some(5e-5),
        };
        assert_eq!(
            Cli::try_parse_from(o.argv().with_program("x"))
                .expect("parses")
                .o,
            o
        );
        let mut rc = RewardConfig::paper(Algo::Darl, Task::new(Robot::Hopper)).expect("paper");
        o.apply(&mut rc).expect("valid");
        assert_eq!(
            (
                rc.eta,
                rc.g_steps,
                rc.d_steps,
                rc.ensemble_space,
                rc.d_learner,
                rc.disc_data,
                rc.disc_minibatches,
                rc.disc_lr
            ),
            (
                0.0,
                1,
                2,
                NormSpace::Logit,
                LearnerData::Buffer,
                DiscData::Iteration,
                1,
                5e-5
            )
        );
        assert_eq!(
            rc.departures(Task::new(Robot::Hopper)).expect("departures"),
            "-eta0-g1-d2-disciteration-logit-dlbuffer-dm1-lr0.00005"
        );
        assert!(
            RewardOverrides::default().is_empty() && RewardOverrides::default().argv().is_empty()
        );
        let bad = RewardOverrides {
            g_steps: Some(0),
            ..Default::default()
        };
        assert!(bad.apply(&mut rc).is_err());
        // The gradient penalty parses back too, and only the GAIL family takes it.
        let gp = RewardOverrides {
            grad_penalty: Some(10.0),
            ..Default::default()
        };
        assert_eq!(
            Cli::try_parse_from(gp.argv().with_program("x"))
                .expect("parses")
                .o,
            gp
        );
        let task = Task::new(Robot::Hopper);
        let mut dac = RewardConfig::paper(Algo::GailDac, task).expect("paper");
        gp.apply(&mut dac).expect("gail-dac takes it");
        assert_eq!(dac.grad_penalty, 10.0);
        assert_eq!(dac.departures(task).expect("departures"), "-gp10");
        let mut darl = RewardConfig::paper(Algo::Darl, task).expect("paper");
        assert!(
            gp.apply(&mut darl).is_err(),
            "DARL's discriminator has encoders"
        );
    }
}
