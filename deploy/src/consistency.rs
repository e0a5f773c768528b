//! Reward consistency, the paper's Eq. 12: the fraction of consecutive policy pairs
//! whose improvement under the learned reward `r̂` has the sign of their improvement
//! under the true reward `r`,
//!
//! `RC(r̂) = Σ_{t=1}^{B-1} 1{Δ(J^r̂, t) · Δ(J^r, t) > 0} / (B - 1)`,
//!
//! where `J(π_t)` is estimated from at least `min_steps` env steps (10,000 in the
//! paper). A PPO round of the transfer task is 10,000 steps, but the episodes that
//! *end* in a round do not add up to 10,000 steps (HalfCheetah's 1,000-step episodes
//! of 20 envs all end every other 500-step round), so `J` is estimated over
//! [`Window`]s: consecutive rounds merged until their finished episodes hold at least
//! `min_steps` steps. Each window is one `π_t`.

use darl_learner::RoundReturns;
use serde::{Deserialize, Serialize};

/// One estimate of `J^r` and `J^r̂` from whole episodes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Window {
    /// Env steps of training when the window closed.
    pub env_steps: u64,
    /// Episodes in it.
    pub episodes: u64,
    /// Steps of those episodes.
    pub steps: u64,
    /// Mean true return `J^r`.
    pub true_return: f64,
    /// Mean return under the reward PPO trained on, `J^r̂`.
    pub learned_return: f64,
}

/// Merges rounds `(env_steps at the end of the round, its returns)` into windows of at
/// least `min_steps` finished-episode steps; a last window that falls short is dropped.
pub fn windows(rounds: &[(u64, RoundReturns)], min_steps: u64) -> Vec<Window> {
    let mut out = Vec::new();
    let mut acc = RoundReturns::default();
    for &(env_steps, r) in rounds {
        acc.episodes += r.episodes;
        acc.length_sum += r.length_sum;
        acc.true_return_sum += r.true_return_sum;
        acc.learned_return_sum += r.learned_return_sum;
        if acc.episodes > 0 && acc.length_sum >= min_steps.max(1) {
            let n = acc.episodes as f64;
            out.push(Window {
                env_steps,
                episodes: acc.episodes,
                steps: acc.length_sum,
                true_return: acc.true_return_sum / n,
                learned_return: acc.learned_return_sum / n,
            });
            acc = RoundReturns::default();
        }
    }
    out
}

/// Eq. 12 over consecutive windows; None with fewer than two.
pub fn reward_consistency(w: &[Window]) -> Option<f64> {
    if w.len() < 2 {
        return None;
    }
    let agree = w
        .windows(2)
        .filter(|p| {
            (p[1].learned_return - p[0].learned_return) * (p[1].true_return - p[0].true_return)
                > 0.0
        })
        .count();
    Some(agree as f64 / (w.len() - 1) as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn round(episodes: u64, len: u64, r: f64, l: f64) -> RoundReturns {
        RoundReturns {
            episodes,
            length_sum: episodes * len,
            true_return_sum: episodes as f64 * r,
            learned_return_sum: episodes as f64 * l,
        }
    }

    #[test]
    fn rounds_merge_until_a_window_holds_enough_steps() {
        // HalfCheetah-like: 20 episodes of 1,000 steps end every other round.
        let rounds: Vec<(u64, RoundReturns)> = (1..=6u64)
            .map(|t| {
                let r = if t % 2 == 0 {
                    round(20, 1000, t as f64, -(t as f64))
                } else {
                    RoundReturns::default()
                };
                (t * 10_000, r)
            })
            .collect();
        let w = windows(&rounds, 10_000);
        assert_eq!(w.len(), 3);
        assert_eq!(w[0].env_steps, 20_000);
        assert_eq!((w[0].episodes, w[0].steps), (20, 20_000));
        assert_eq!((w[2].true_return, w[2].learned_return), (6.0, -6.0));
        // Hopper-like short rounds: 3 rounds of 4 episodes x 1,000 steps make one window;
        // the weighted mean counts episodes, not rounds; the short tail is dropped.
        let rounds = [
            (1, round(4, 1000, 1.0, 0.0)),
            (2, round(4, 1000, 2.0, 0.0)),
            (3, round(4, 1000, 6.0, 3.0)),
            (4, round(1, 1000, 9.0, 9.0)),
        ];
        let w = windows(&rounds, 10_000);
        assert_eq!(w.len(), 1);
        assert_eq!(w[0].true_return, 3.0);
        assert_eq!(w[0].learned_return, 1.0);
    }

    fn win(r: f64, l: f64) -> Window {
        Window {
            env_steps: 0,
            episodes: 1,
            steps: 1,
            true_return: r,
            learned_return: l,
        }
    }

    #[test]
    fn consistency_counts_agreeing_improvement_directions() {
        // Δr: +1, +1, -1, +1; Δr̂: +2, -1, -3, 0 (a tie is not agreement).
        let w = [
            win(0.0, 0.0),
            win(1.0, 2.0),
            win(2.0, 1.0),
            win(1.0, -2.0),
            win(2.0, -2.0),
        ];
        assert_eq!(reward_consistency(&w), Some(0.5));
        // The true reward agrees with itself unless it stalls.
        let same: Vec<Window> = [0.0, 3.0, 1.0, 4.0].iter().map(|&r| win(r, r)).collect();
        assert_eq!(reward_consistency(&same), Some(1.0));
        // A reward that reverses the true one.
        let rev: Vec<Window> = [0.0, 3.0, 1.0].iter().map(|&r| win(r, -r)).collect();
        assert_eq!(reward_consistency(&rev), Some(0.0));
        assert_eq!(reward_consistency(&w[..1]), None);
    }
}
