//! Whole-episode returns under two rewards at once: the true reward `r` and the
//! reward PPO trains on (`r̂`, learned or served). The reward consistency of the
//! paper's Eq. 12 compares `J^r̂` and `J^r` of the same episodes, so both sums run
//! over exactly the same steps. Episodes span rounds, so the running sums are kept
//! per env between rounds (and in checkpoints).

use crate::rollout::Rollout;
use serde::{Deserialize, Serialize};

/// Sums over the episodes that ended in one round.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct RoundReturns {
    /// Episodes that ended.
    pub episodes: u64,
    /// Sum of their lengths.
    pub length_sum: u64,
    /// Sum of their returns under the true reward `r`.
    pub true_return_sum: f64,
    /// Sum of their returns under the reward PPO trained on (`r` itself when no
    /// learned reward is used).
    pub learned_return_sum: f64,
}

/// Running per-env sums of the episodes in progress.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct EpisodeReturns {
    true_acc: Vec<f64>,
    learned_acc: Vec<f64>,
    len: Vec<u64>,
}

impl EpisodeReturns {
    /// No episode in progress in any of `n_envs` envs.
    pub fn new(n_envs: usize) -> Self {
        Self {
            true_acc: vec![0.0; n_envs],
            learned_acc: vec![0.0; n_envs],
            len: vec![0; n_envs],
        }
    }

    /// Checks a (possibly deserialized) state for `n_envs` envs: one sum of each
    /// kind per env (a checkpoint's, before a run goes on from it).
    pub fn check(&self, n_envs: usize) -> Result<(), crate::LearnerError> {
        let lens = [self.true_acc.len(), self.learned_acc.len(), self.len.len()];
        if lens != [n_envs; 3] {
            return Err(crate::LearnerError::Mismatch(format!(
                "episode returns of {lens:?} envs, the run has {n_envs}"
            )));
        }
        Ok(())
    }

    /// Adds one round: `true_rewards` and `learned` are `[T·N]`, time-major like
    /// `ro` (whose `done` flags end episodes). Returns the sums of the episodes that
    /// ended in it.
    pub fn observe(&mut self, ro: &Rollout, true_rewards: &[f32], learned: &[f32]) -> RoundReturns {
        let n = ro.n_envs;
        debug_assert_eq!(true_rewards.len(), ro.len());
        debug_assert_eq!(learned.len(), ro.len());
        if self.len.len() != n {
            *self = Self::new(n);
        }
        let mut out = RoundReturns::default();
        for (k, (&r, &l)) in true_rewards.iter().zip(learned).enumerate() {
            let i = k % n;
            self.true_acc[i] += r as f64;
            self.learned_acc[i] += l as f64;
            self.len[i] += 1;
            if ro.done[k] {
                out.episodes += 1;
                out.length_sum += self.len[i];
                out.true_return_sum += self.true_acc[i];
                out.learned_return_sum += self.learned_acc[i];
                (self.true_acc[i], self.learned_acc[i], self.len[i]) = (0.0, 0.0, 0);
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rollout(steps: usize, n: usize, done_at: &[(usize, usize)]) -> Rollout {
        let mut ro = Rollout::default();
        ro.resize(steps, n, 1, 1);
        for &(t, i) in done_at {
            ro.done[t * n + i] = true;
        }
        ro
    }

    #[test]
    fn episodes_span_rounds_and_both_rewards_cover_the_same_steps() {
        let mut er = EpisodeReturns::new(2);
        // Round 1: env 0 ends at t = 1 (2 steps), env 1 runs on.
        let ro = rollout(3, 2, &[(1, 0)]);
        let r: Vec<f32> = (0..6).map(|k| k as f32).collect(); // k = t*2 + i
        let l = vec![1.0f32; 6];
        let a = er.observe(&ro, &r, &l);
        assert_eq!(a.episodes, 1);
        assert_eq!(a.length_sum, 2);
        assert_eq!(a.true_return_sum, 0.0 + 2.0);
        assert_eq!(a.learned_return_sum, 2.0);
        // Round 2: env 1 ends at t = 0: its episode is 4 steps (3 from round 1).
        let ro = rollout(3, 2, &[(0, 1)]);
        let r = vec![10.0f32; 6];
        let l = vec![0.5f32; 6];
        let b = er.observe(&ro, &r, &l);
        assert_eq!(b.episodes, 1);
        assert_eq!(b.length_sum, 4);
        assert_eq!(b.true_return_sum, 1.0 + 3.0 + 5.0 + 10.0);
        assert_eq!(b.learned_return_sum, 3.0 + 0.5);
    }
}
