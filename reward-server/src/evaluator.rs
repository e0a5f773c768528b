//! Batched evaluation of an ensemble on all cores. With several members, the threads
//! claim members one at a time from a shared counter and run each as one batched
//! forward over all rows of the batch (products of [rows, in] × [in, out], never one
//! small product per pair); the members' logits are combined once
//! (`Ensemble::rewards_from_logits`). Splitting members rather than rows keeps the
//! products as tall as the batch, which matters for small requests; claiming them
//! rather than splitting the list in halves lets a thread whose core is busy with
//! something else (the machine is shared) do fewer, so a query waits for the pair of
//! cores, not for the slower one. A single member splits the rows instead, on the
//! ensemble's own tile boundaries ([`TILE_ROWS`]), so that every product is the one
//! the ensemble alone would compute: the rewards are its own to the bit on any CPU.

use darl_reward::{Ensemble, EnsembleScratch, MemberInputs, RewardError, TILE_ROWS};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

/// An ensemble with per-thread scratch.
pub struct Evaluator {
    ensemble: Ensemble,
    threads: usize,
    scratch: Vec<EnsembleScratch>,
    /// The member-split path's chunk of inputs, shared by the threads.
    inputs: MemberInputs,
    /// `[members, chunk]` logits, member by member (each thread writes whole members).
    columns: Vec<f32>,
    /// `[chunk, members]` logits, as `rewards_from_logits` reads them.
    logits: Vec<f32>,
}

impl Evaluator {
    /// Evaluates `ensemble` on up to `threads` threads.
    pub fn new(ensemble: Ensemble, threads: usize) -> Self {
        let threads = threads.max(1);
        ensemble.freeze();
        Self {
            ensemble,
            threads,
            scratch: (0..threads).map(|_| EnsembleScratch::default()).collect(),
            inputs: MemberInputs::default(),
            columns: Vec::new(),
            logits: Vec::new(),
        }
    }

    /// The ensemble.
    pub fn ensemble(&self) -> &Ensemble {
        &self.ensemble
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
        // Whole tiles per thread: a batch of one tile or less is one thread's.
        let tiles = n.div_ceil(TILE_ROWS);
        let threads = self.threads.min(tiles).max(1);
        // One thread, or inputs of the wrong length (which evaluate refuses with a message).
        if threads == 1 || obs.len() != n * od || act.len() != n * ad {
            return self
                .ensemble
                .evaluate(obs, act, out, per_member, &mut self.scratch[0]);
        }
        let block = tiles.div_ceil(threads) * TILE_ROWS;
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
    /// Chunk by chunk (at most [`CHUNK_ROWS`] rows bound the `[members, rows]`
    /// buffers): the inputs prepared once, then every thread claims members until none
    /// is left, writing each member's logits into its own column.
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
        for c0 in (0..n).step_by(CHUNK_ROWS) {
            let rows = CHUNK_ROWS.min(n - c0);
            self.ensemble.prepare(
                &obs[c0 * od..(c0 + rows) * od],
                &act[c0 * ad..(c0 + rows) * ad],
                &mut self.inputs,
            )?;
            self.columns.resize(m * rows, 0.0);
            let (ens, inputs) = (&self.ensemble, &self.inputs);
            let columns: Vec<Mutex<&mut [f32]>> = self
                .columns
                .chunks_exact_mut(rows)
                .map(Mutex::new)
                .collect();
            let claims = AtomicUsize::new(0);
            let work = |sc: &mut EnsembleScratch| -> Result<(), RewardError> {
                let claim = || claims.fetch_add(1, Ordering::Relaxed);
                // Claimed one ahead, so that its weights can be prefetched.
                let mut j = claim();
                while j < m {
                    let then = claim();
                    // Never contended (one claim per member); poisoned only if a thread
                    // panicked, which fails the batch anyway.
                    let mut column = columns[j].lock().unwrap_or_else(|e| e.into_inner());
                    ens.member_logit_column(
                        j,
                        inputs,
                        &mut column,
                        sc,
                        (then < m).then_some(then),
                    )?;
                    j = then;
                }
                Ok(())
            };
            let panicked = || RewardError::Batch("an evaluation thread panicked".into());
            std::thread::scope(|s| -> Result<(), RewardError> {
                // One worker on this thread, the others on new ones.
                let (sc0, rest) = self.scratch.split_first_mut().expect("threads >= 1");
                let work = &work;
                let handles: Vec<_> = rest
                    .iter_mut()
                    .map(|sc| s.spawn(move || work(sc)))
                    .collect();
                // A panic here must fail the batch like one in a spawned thread does,
                // not the server.
                let first = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| work(sc0)))
                    .unwrap_or_else(|_| Err(panicked()));
                handles
                    .into_iter()
                    .map(|h| h.join().unwrap_or_else(|_| Err(panicked())))
                    .fold(first, Result::and)
            })?;
            self.logits.resize(rows * m, 0.0);
            for (j, column) in self.columns.chunks_exact(rows).enumerate() {
                for (r, &l) in column.iter().enumerate() {
                    self.logits[r * m + j] = l;
                }
            }
            let pm = per_member
                .as_deref_mut()
                .map(|pm| &mut pm[c0 * m..(c0 + rows) * m]);
            self.ensemble
                .rewards_from_logits(&self.logits, &mut out[c0..c0 + rows], pm)?;
        }
        Ok(())
    }
}

/// Rows per member-split chunk: whole tiles (see the module's doc).
const CHUNK_ROWS: usize = 4 * TILE_ROWS;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn any_number_of_threads_gives_the_ensembles_own_rewards() {
        // 1,000 rows (one tile; split in 8 blocks of 125 rows, they came out 1 ulp off
        // on an AVX2 CPU with the gemm crate's kernels, before darl_nn's own) and 3,000 (three tiles, the last one partial). With 7
        // members, 2 and 3 threads split the members and 8 the rows; with 1 member,
        // every count the rows.
        let inputs = |n: usize| -> (Vec<f32>, Vec<f32>) {
            (
                (0..n * 11).map(|i| (i as f32 * 0.37).sin()).collect(),
                (0..n * 3).map(|i| (i as f32 * 0.11).cos()).collect(),
            )
        };
        // Not assert_eq on the vectors: a failure would print thousands of numbers.
        let first = |a: &[f32], b: &[f32]| a.iter().zip(b).position(|(x, y)| x != y);
        for (n, members) in [(1000, 7), (1000, 1), (3000, 7), (3000, 1)] {
            let (obs, act) = inputs(n);
            let e = Ensemble::synth("hopper", 11, 3, members, 1).expect("synth");
            let (mut want, mut want_pm) = (vec![0.0; n], vec![0.0; n * members]);
            e.evaluate(
                &obs,
                &act,
                &mut want,
                Some(&mut want_pm),
                &mut EnsembleScratch::default(),
            )
            .expect("ensemble");
            assert!(want.iter().all(|r| r.is_finite()));
            for threads in [1, 2, 3, 8] {
                let (mut got, mut got_pm) = (vec![0.0; n], vec![0.0; n * members]);
                Evaluator::new(e.clone(), threads)
                    .evaluate(&obs, &act, &mut got, Some(&mut got_pm))
                    .expect("evaluator");
                let case = format!("{n} rows, {members} members, {threads} threads");
                assert_eq!(first(&got, &want), None, "{case}");
                assert_eq!(first(&got_pm, &want_pm), None, "{case}");
            }
        }
        let (obs, act) = inputs(1000);
        let e = Ensemble::synth("hopper", 11, 3, 7, 1).expect("synth");
        let mut short = vec![0.0; 1000];
        assert!(
            Evaluator::new(e, 2)
                .evaluate(&obs[1..], &act, &mut short, None)
                .is_err()
        );
    }
}
