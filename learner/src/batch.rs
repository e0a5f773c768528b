//! Rows `(s, a, s', done, log π)` in the discriminator's space, owned: this round's
//! `B^π`, one discriminator update's `B^π ∪ B^E`, one of its minibatches.

use crate::reward_model::Rows;
use darl_nn::RunningNorm;

/// Owned rows; [`Batch::rows`] lends them to the model as [`Rows`].
#[derive(Debug, Default, Clone)]
pub(crate) struct Batch {
    /// `[n, d_obs_dim]` normalized states.
    pub obs: Vec<f32>,
    /// `[n, act_dim]` clipped actions.
    pub act: Vec<f32>,
    /// `[n, d_obs_dim]` normalized next states.
    pub next: Vec<f32>,
    /// `[n]` true terminations (AIRL only).
    pub done: Vec<bool>,
    /// `[n]` `log π(a|s)` of the current policy (AIRL only).
    pub log_pi: Vec<f32>,
}

impl Batch {
    /// Rows held.
    pub fn len(&self) -> usize {
        self.done.len()
    }

    /// Empties it, keeping the allocations.
    pub fn clear(&mut self) {
        self.obs.clear();
        self.act.clear();
        self.next.clear();
        self.done.clear();
        self.log_pi.clear();
    }

    /// All rows, lent.
    pub fn rows(&self) -> Rows<'_> {
        Rows {
            obs: &self.obs,
            act: &self.act,
            next: &self.next,
            done: &self.done,
            log_pi: &self.log_pi,
        }
    }

    /// The first `n` rows, lent.
    pub fn head(&self, n: usize, d_obs_dim: usize, act_dim: usize) -> Rows<'_> {
        Rows {
            obs: &self.obs[..n * d_obs_dim],
            act: &self.act[..n * act_dim],
            next: &self.next[..n * d_obs_dim],
            done: &self.done[..n],
            log_pi: &self.log_pi[..n],
        }
    }

    /// Appends raw rows: states normalized by `norm` (with `flag`, each gets a trailing
    /// absorbing indicator 0, GAIL-DAC), actions clipped to [-1, 1].
    #[allow(clippy::too_many_arguments)]
    pub fn push_normalized(
        &mut self,
        norm: &RunningNorm,
        obs: &[f32],
        act: &[f32],
        next: &[f32],
        done: &[bool],
        log_pi: &[f32],
        flag: bool,
    ) {
        let od = norm.dim();
        let mut row = vec![0.0; od];
        for (dst, src) in [(&mut self.obs, obs), (&mut self.next, next)] {
            for x in src.chunks_exact(od) {
                norm.normalize(x, &mut row);
                dst.extend_from_slice(&row);
                if flag {
                    dst.push(0.0);
                }
            }
        }
        self.act.extend(act.iter().map(|x| x.clamp(-1.0, 1.0)));
        self.done.extend_from_slice(done);
        self.log_pi.extend_from_slice(log_pi);
    }

    /// Appends row `i` of `src`.
    pub fn push_row(&mut self, src: Rows<'_>, i: usize, d_obs_dim: usize, act_dim: usize) {
        let (od, ad) = (d_obs_dim, act_dim);
        self.obs.extend_from_slice(&src.obs[i * od..(i + 1) * od]);
        self.act.extend_from_slice(&src.act[i * ad..(i + 1) * ad]);
        self.next.extend_from_slice(&src.next[i * od..(i + 1) * od]);
        self.done.push(src.done[i]);
        self.log_pi.push(src.log_pi[i]);
    }

    /// Appends every row of `src`.
    pub fn extend(&mut self, src: &Batch) {
        self.obs.extend_from_slice(&src.obs);
        self.act.extend_from_slice(&src.act);
        self.next.extend_from_slice(&src.next);
        self.done.extend_from_slice(&src.done);
        self.log_pi.extend_from_slice(&src.log_pi);
    }

    /// Gives rows whose states and actions were filled directly (from the memory
    /// buffer `R`, which keeps neither) no termination and `log π` 0: only the GAIL
    /// variants read `R`, and they use neither.
    pub fn pad_flags(&mut self, act_dim: usize) {
        let n = self.act.len() / act_dim;
        self.done.resize(n, false);
        self.log_pi.resize(n, 0.0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_are_normalized_clipped_flagged_and_copied_whole() {
        let mut norm = RunningNorm::new(2);
        norm.update(&[0.0, 10.0, 2.0, 30.0]);
        let mut b = Batch::default();
        let (obs, next) = ([1.0, 20.0], [2.0, 30.0]);
        b.push_normalized(&norm, &obs, &[3.0, -0.5], &next, &[true], &[-1.5], true);
        assert_eq!(b.len(), 1);
        // Each state normalized, the flag after it.
        let (mut s, mut s2) = (vec![0.0; 2], vec![0.0; 2]);
        norm.normalize(&obs, &mut s);
        norm.normalize(&next, &mut s2);
        assert_eq!(b.obs, [s[0], s[1], 0.0]);
        assert_eq!(b.next, [s2[0], s2[1], 0.0]);
        assert_ne!(b.obs[..2], obs[..], "normalized");
        assert_eq!(b.act, [1.0, -0.5]);
        let mut c = Batch::default();
        c.push_row(b.rows(), 0, 3, 2);
        c.extend(&b);
        assert_eq!(
            (c.len(), c.done.clone(), c.log_pi.clone()),
            (2, vec![true; 2], vec![-1.5; 2])
        );
        assert_eq!(c.head(1, 3, 2).obs, &b.obs[..]);
        c.obs.extend_from_slice(&[0.0; 3]);
        c.act.extend_from_slice(&[0.0; 2]);
        c.pad_flags(2);
        assert_eq!((c.len(), c.done[2], c.log_pi[2]), (3, false, 0.0));
    }
}
