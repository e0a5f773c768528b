//! The constants that normalize a member in Eq. 8–9, and the two choices the paper
//! leaves open about them: the space Eq. 8–10 work in, and the learner data
//! `D_learner_i` is measured on.

use crate::RewardError;
use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// Which space Eq. 8–10 normalize a member's output in.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum NormSpace {
    /// The paper as written: `D_i = σ(logit_i)`, anchors are mean probabilities.
    #[default]
    Probability,
    /// The first author's later code: Eq. 9 on logits with mean-logit anchors, Eq. 8
    /// maps to `[L^min, L^max]` in logit space, then a sigmoid before Eq. 10's clip.
    Logit,
}

/// Which learner data `D_learner_i` (Eq. 9) is the mean output on.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LearnerData {
    /// The batch `B^π` of the member's own iteration (the policy that it was trained
    /// against).
    #[default]
    Batch,
    /// A uniform sample of the memory buffer `R` at snapshot time: every policy so
    /// far ("the average output for learner data", read over all of it).
    Buffer,
}

macro_rules! named_enum {
    ($t:ty, $what:literal, $($name:literal => $v:expr),+) => {
        impl FromStr for $t {
            type Err = String;
            fn from_str(s: &str) -> Result<Self, String> {
                match s {
                    $($name => Ok($v),)+
                    _ => Err(format!(
                        concat!("unknown ", $what, " {:?} (one of: {})"),
                        s,
                        [$($name),+].join(", ")
                    )),
                }
            }
        }
        impl fmt::Display for $t {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                $(if *self == $v { return f.write_str($name); })+
                Ok(())
            }
        }
    };
}
named_enum!(NormSpace, "normalization space", "probability" => NormSpace::Probability, "logit" => NormSpace::Logit);
named_enum!(LearnerData, "learner data", "batch" => LearnerData::Batch, "buffer" => LearnerData::Buffer);

/// A member's mean output over one data set, both as a probability (mean of `σ(l)`)
/// and as a logit (mean of `l`): the two are not functions of each other.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MeanOutput {
    /// Mean `σ(logit)`, in [0, 1].
    pub prob: f32,
    /// Mean logit.
    pub logit: f32,
}

impl MeanOutput {
    /// The means of `logits` (`[n]`, n ≥ 1), accumulated in f64.
    pub fn of_logits(logits: &[f32]) -> Result<Self, RewardError> {
        if logits.is_empty() {
            return Err(RewardError::Batch("mean output over zero rows".into()));
        }
        let n = logits.len() as f64;
        let p = logits
            .iter()
            .map(|&l| crate::sigmoid(l) as f64)
            .sum::<f64>();
        let l = logits.iter().map(|&l| l as f64).sum::<f64>();
        Ok(Self {
            prob: (p / n) as f32,
            logit: (l / n) as f32,
        })
    }

    /// Checks the probability is one and the logit finite.
    pub fn validate(&self, what: &str) -> Result<(), RewardError> {
        if !(0.0..=1.0).contains(&self.prob) || !self.logit.is_finite() {
            return Err(RewardError::Config(format!(
                "{what}: mean output {self:?} is not a probability with a finite logit"
            )));
        }
        Ok(())
    }

    /// The value in `space`.
    pub fn get(&self, space: NormSpace) -> f32 {
        match space {
            NormSpace::Probability => self.prob,
            NormSpace::Logit => self.logit,
        }
    }
}

/// The mean outputs measured when a member was snapshotted, beyond the
/// probabilities `D_expert_i` and `D_learner_i` (batch) every member carries.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Anchors {
    /// On the expert data.
    pub expert: MeanOutput,
    /// On the member's own learner batch.
    pub batch: MeanOutput,
    /// On a sample of the memory buffer `R`.
    pub buffer: MeanOutput,
}

impl Anchors {
    /// Checks every mean.
    pub fn validate(&self, what: &str) -> Result<(), RewardError> {
        self.expert.validate(&format!("{what} expert"))?;
        self.batch.validate(&format!("{what} batch"))?;
        self.buffer.validate(&format!("{what} buffer"))
    }

    /// `(learner, expert)` anchors of Eq. 9 in `space` on `learner` data.
    pub fn pick(&self, space: NormSpace, learner: LearnerData) -> (f32, f32) {
        let l = match learner {
            LearnerData::Batch => self.batch,
            LearnerData::Buffer => self.buffer,
        };
        (l.get(space), self.expert.get(space))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_bad_names_are_refused() {
        for s in [NormSpace::Probability, NormSpace::Logit] {
            assert_eq!(s.to_string().parse::<NormSpace>(), Ok(s));
        }
        for d in [LearnerData::Batch, LearnerData::Buffer] {
            assert_eq!(d.to_string().parse::<LearnerData>(), Ok(d));
        }
        let e = "prob".parse::<NormSpace>().expect_err("not a space");
        assert!(e.contains("probability, logit"), "{e}");
    }

    #[test]
    fn mean_output_keeps_both_means() {
        let m = MeanOutput::of_logits(&[0.0, 2.0, -4.0]).expect("rows");
        assert!((m.logit - (-2.0 / 3.0)).abs() < 1e-6);
        let p = (0.5 + crate::sigmoid(2.0) + crate::sigmoid(-4.0)) / 3.0;
        assert!((m.prob - p).abs() < 1e-6);
        // Not the sigmoid of the mean logit (Jensen).
        assert!((m.prob - crate::sigmoid(m.logit)).abs() > 0.01);
        assert!(MeanOutput::of_logits(&[]).is_err());
        assert!(
            MeanOutput {
                prob: 0.5,
                logit: f32::NAN
            }
            .validate("x")
            .is_err()
        );
    }
}
