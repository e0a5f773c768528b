//! Batched evaluation of an ensemble on all cores: the rows of a batch are split
//! into one contiguous block per thread, and each thread runs every member as one
//! batched forward over its block (`Ensemble::evaluate` tiles rows and goes member
//! by member: products of [tile, in] × [in, out], never one small product per pair).

use darl_reward::{Ensemble, EnsembleScratch, RewardError};

/// Rows below which one thread does the whole batch (a second thread would cost
/// more to start than it saves).
const MIN_ROWS_PER_THREAD: usize = 64;

/// An ensemble with per-thread scratch.
pub struct Evaluator {
    ensemble: Ensemble,
    threads: usize,
    scratch: Vec<EnsembleScratch>,
}

impl Evaluator {
    /// Evaluates `ensemble` on up to `threads` threads.
    pub fn new(ensemble: Ensemble, threads: usize) -> Self {
        let threads = threads.max(1);
        Self {
            ensemble,
            threads,
            scratch: (0..threads).map(|_| EnsembleScratch::default()).collect(),
        }
    }

    /// The ensemble.
    pub fn ensemble(&self) -> &Ensemble {
        &self.ensemble
    }

    /// FLOPs of one pair through every member (multiply-adds count 2).
    pub fn flops_per_pair(&self) -> usize {
        self.ensemble
            .members()
            .iter()
            .map(|m| {
                let d = m.discriminator();
                d.head().flops_per_row()
                    + d.state_encoder().map_or(0, |e| e.flops_per_row())
                    + d.action_encoder().map_or(0, |e| e.flops_per_row())
            })
            .sum()
    }

    /// Rewards of `n` pairs (`obs [n, od]`, `act [n, ad]`) into `out [n]`, and each
    /// member's output into `per_member [n, members]` when given.
    pub fn evaluate(
        &mut self,
        obs: &[f32],
        act: &[f32],
        out: &mut [f32],
        per_member: Option<&mut [f32]>,
    ) -> Result<(), RewardError> {
        let n = out.len();
        let (od, ad, m) = (
            self.ensemble.obs_dim(),
            self.ensemble.act_dim(),
            self.ensemble.len(),
        );
        let threads = self.threads.min(n / MIN_ROWS_PER_THREAD).max(1);
        if threads == 1 {
            return self
                .ensemble
                .evaluate(obs, act, out, per_member, &mut self.scratch[0]);
        }
        if obs.len() != n * od || act.len() != n * ad {
            return self
                .ensemble
                .evaluate(obs, act, out, per_member, &mut self.scratch[0]);
        }
        let block = n.div_ceil(threads);
        let ens = &self.ensemble;
        let mut outs: Vec<&mut [f32]> = out.chunks_mut(block).collect();
        let mut pms: Vec<Option<&mut [f32]>> = match per_member {
            Some(pm) => pm.chunks_mut(block * m).map(Some).collect(),
            None => (0..outs.len()).map(|_| None).collect(),
        };
        std::thread::scope(|s| {
            let handles: Vec<_> = outs
                .iter_mut()
                .zip(pms.iter_mut())
                .zip(self.scratch.iter_mut())
                .enumerate()
                .map(|(t, ((o, pm), sc))| {
                    let r0 = t * block;
                    let rows = o.len();
                    let (ob, ac) = (
                        &obs[r0 * od..(r0 + rows) * od],
                        &act[r0 * ad..(r0 + rows) * ad],
                    );
                    s.spawn(move || ens.evaluate(ob, ac, o, pm.as_deref_mut(), sc))
                })
                .collect();
            handles.into_iter().try_for_each(|h| {
                h.join().unwrap_or_else(|_| {
                    Err(RewardError::Batch("an evaluation thread panicked".into()))
                })
            })
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn threads_give_the_same_rewards_as_one() {
        let e = Ensemble::synth("hopper", 11, 3, 5, 1).expect("synth");
        let n = 1000;
        let obs: Vec<f32> = (0..n * 11).map(|i| (i as f32 * 0.37).sin()).collect();
        let act: Vec<f32> = (0..n * 3).map(|i| (i as f32 * 0.11).cos()).collect();
        let (mut a, mut b) = (vec![0.0; n], vec![0.0; n]);
        let (mut pa, mut pb) = (vec![0.0; n * 5], vec![0.0; n * 5]);
        Evaluator::new(e.clone(), 1)
            .evaluate(&obs, &act, &mut a, Some(&mut pa))
            .expect("one thread");
        Evaluator::new(e, 2)
            .evaluate(&obs, &act, &mut b, Some(&mut pb))
            .expect("two threads");
        assert_eq!(a, b);
        assert_eq!(pa, pb);
        assert!(a.iter().all(|r| r.is_finite()));
    }
}
