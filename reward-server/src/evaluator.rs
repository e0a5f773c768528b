//! Batched evaluation of an ensemble on all cores. With several members, each thread
//! takes a contiguous range of members and runs each as one batched forward over all
//! rows of the batch (products of [rows, in] × [in, out], never one small product per
//! pair), and the members' logits are combined once (`Ensemble::rewards_from_logits`);
//! splitting members rather than rows keeps the products as tall as the batch, which
//! matters for small requests. A single member splits the rows instead.

use darl_reward::{Ensemble, EnsembleScratch, RewardError};

/// Rows below which one thread does the whole batch (a second thread would cost
/// more to start than it saves).
const MIN_ROWS_PER_THREAD: usize = 64;

/// An ensemble with per-thread scratch.
pub struct Evaluator {
    ensemble: Ensemble,
    threads: usize,
    scratch: Vec<EnsembleScratch>,
    /// `[chunk, members]` logits of the member-split path.
    logits: Vec<f32>,
}

impl Evaluator {
    /// Evaluates `ensemble` on up to `threads` threads.
    pub fn new(ensemble: Ensemble, threads: usize) -> Self {
        let threads = threads.max(1);
        Self {
            ensemble,
            threads,
            scratch: (0..threads).map(|_| EnsembleScratch::default()).collect(),
            logits: Vec::new(),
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
        if m >= self.threads && self.threads > 1 {
            return self.evaluate_by_members(obs, act, out, per_member);
        }
        let threads = self.threads.min(n / MIN_ROWS_PER_THREAD).max(1);
        // One thread, or inputs of the wrong length (which evaluate refuses with a message).
        if threads == 1 || obs.len() != n * od || act.len() != n * ad {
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

impl Evaluator {
    /// Each thread: the logits of its member range on every row, chunk by chunk (at
    /// most [`CHUNK_ROWS`] rows at a time bound the `[rows, members]` buffers).
    fn evaluate_by_members(
        &mut self,
        obs: &[f32],
        act: &[f32],
        out: &mut [f32],
        mut per_member: Option<&mut [f32]>,
    ) -> Result<(), RewardError> {
        let (od, ad, m) = (
            self.ensemble.obs_dim(),
            self.ensemble.act_dim(),
            self.ensemble.len(),
        );
        let n = out.len();
        if obs.len() != n * od || act.len() != n * ad {
            return Err(RewardError::Batch(format!(
                "{} obs and {} action floats for {n} pairs",
                obs.len(),
                act.len()
            )));
        }
        let per = m.div_ceil(self.threads);
        let ranges: Vec<std::ops::Range<usize>> =
            (0..m).step_by(per).map(|a| a..(a + per).min(m)).collect();
        let ens = &self.ensemble;
        for c0 in (0..n).step_by(CHUNK_ROWS) {
            let rows = CHUNK_ROWS.min(n - c0);
            let (ob, ac) = (
                &obs[c0 * od..(c0 + rows) * od],
                &act[c0 * ad..(c0 + rows) * ad],
            );
            let run = |r: std::ops::Range<usize>, sc: &mut EnsembleScratch| {
                let mut buf = vec![0.0; rows * r.len()];
                ens.member_logits(ob, ac, r, &mut buf, sc).map(|()| buf)
            };
            let parts: Vec<Result<Vec<f32>, RewardError>> = std::thread::scope(|s| {
                // The first range on this thread, the others on new ones.
                let (sc0, rest) = self.scratch.split_first_mut().expect("threads >= 1");
                let handles: Vec<_> = ranges[1..]
                    .iter()
                    .zip(rest.iter_mut())
                    .map(|(r, sc)| {
                        let r = r.clone();
                        s.spawn(move || run(r, sc))
                    })
                    .collect();
                // A panic here must fail the batch like one in a spawned thread does,
                // not the server.
                let first = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                    run(ranges[0].clone(), sc0)
                }))
                .unwrap_or_else(|_| {
                    Err(RewardError::Batch("an evaluation thread panicked".into()))
                });
                std::iter::once(first)
                    .chain(handles.into_iter().map(|h| {
                        h.join().unwrap_or_else(|_| {
                            Err(RewardError::Batch("an evaluation thread panicked".into()))
                        })
                    }))
                    .collect()
            });
            self.logits.resize(rows * m, 0.0);
            for (r, part) in ranges.iter().zip(parts) {
                let part = part?;
                let w = r.len();
                for (row, src) in part.chunks_exact(w).enumerate() {
                    self.logits[row * m + r.start..row * m + r.end].copy_from_slice(src);
                }
            }
            let pm = per_member
                .as_deref_mut()
                .map(|pm| &mut pm[c0 * m..(c0 + rows) * m]);
            ens.rewards_from_logits(&self.logits, &mut out[c0..c0 + rows], pm)?;
        }
        Ok(())
    }
}

/// Rows per member-split chunk.
const CHUNK_ROWS: usize = 4096;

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
