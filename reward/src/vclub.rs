//! The vCLUB upper bound on `I(z; s')` with the paper's shuffled-next-state estimate.

use crate::error::check_len;
use crate::{RewardError, TransitionCache, TransitionNet};
use rand::Rng;
use rand::seq::SliceRandom;

/// Estimator of the encoder loss `L_E` (Eq. 5) with reusable scratch:
///
/// `L_E = mean_i [log q(s'_i | z_i) − log q(s'_{π(i)} | z_i)]`
///
/// for a uniformly random permutation `π` of the batch: the paper replaces the
/// all-pairs second term of Eq. 4 (`O(B²)`) by one shuffled copy of the next states.
/// Both terms share `z_i`, so the log-variance and normalizing terms cancel and one
/// pass of `q` gives the value and its gradient with respect to `z` (q held fixed).
#[derive(Debug, Default, Clone)]
pub struct Vclub {
    perm: Vec<usize>,
    cache: TransitionCache,
}

impl Vclub {
    /// An estimator with empty scratch.
    pub fn new() -> Self {
        Self::default()
    }

    /// The estimate on `z` (`[B, z_dim]`) and `s_next` (`[B, s_dim]`) with a fresh
    /// random permutation; when `grad_z` is given it is **overwritten** with dL_E/dz.
    pub fn estimate(
        &mut self,
        q: &TransitionNet,
        z: &[f32],
        s_next: &[f32],
        batch: usize,
        rng: &mut impl Rng,
        grad_z: Option<&mut [f32]>,
    ) -> Result<f32, RewardError> {
        let mut perm = std::mem::take(&mut self.perm);
        perm.clear();
        perm.extend(0..batch);
        perm.shuffle(rng);
        let out = self.estimate_with_perm(q, z, s_next, batch, &perm, grad_z);
        self.perm = perm;
        out
    }

    /// The estimate with a given permutation `perm` (`[B]`, `s'_{perm[i]}` is paired
    /// with `z_i`).
    pub fn estimate_with_perm(
        &mut self,
        q: &TransitionNet,
        z: &[f32],
        s_next: &[f32],
        batch: usize,
        perm: &[usize],
        grad_z: Option<&mut [f32]>,
    ) -> Result<f32, RewardError> {
        let d = q.s_dim();
        check_len("vCLUB s'", s_next.len(), batch * d)?;
        check_len("vCLUB permutation", perm.len(), batch)?;
        if batch == 0 {
            return Err(RewardError::Batch("vCLUB of zero rows".into()));
        }
        if let Some(&bad) = perm.iter().find(|&&p| p >= batch) {
            return Err(RewardError::Shape(format!(
                "vCLUB permutation index {bad} out of {batch} rows"
            )));
        }
        q.forward(z, batch, &mut self.cache)?;
        let c = &mut self.cache;
        let n = batch * d;
        c.d_mean.resize(n, 0.0);
        c.d_lv.resize(n, 0.0);
        let inv_b = 1.0 / batch as f32;
        let mut total = 0.0f64;
        for (i, &p) in perm.iter().enumerate() {
            let mut row = 0.0f32;
            for j in 0..d {
                let k = i * d + j;
                let (m, inv_var) = (c.mean()[k], (-c.log_var()[k]).exp());
                let pos = s_next[k] - m;
                let neg = s_next[p * d + j] - m;
                // log q(s'_i|z_i) − log q(s'_π(i)|z_i) = −½ e^{−v} ((s'_i − μ)² − (s'_π(i) − μ)²).
                let gap = pos * pos - neg * neg;
                row += -0.5 * inv_var * gap;
                c.d_mean[k] = inv_var * (pos - neg) * inv_b;
                c.d_lv[k] = 0.5 * inv_var * gap * inv_b;
            }
            total += row as f64;
        }
        if let Some(gz) = grad_z {
            check_len("vCLUB grad_z", gz.len(), batch * q.z_dim())?;
            q.backward_to_z(z, &mut self.cache, gz);
        }
        Ok((total / batch as f64) as f32)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::TransitionConfig;
    use darl_nn::grad_check::assert_gradient;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use rand_distr::StandardNormal;

    fn normal(n: usize, rng: &mut ChaCha8Rng) -> Vec<f32> {
        (0..n).map(|_| rng.sample(StandardNormal)).collect()
    }

    #[test]
    fn gradient_wrt_z_matches_finite_differences() {
        let mut rng = ChaCha8Rng::seed_from_u64(21);
        let cfg = TransitionConfig {
            hidden: vec![8, 6],
            lr: 1e-3,
        };
        let q = TransitionNet::new(3, 2, &cfg, &mut rng).expect("valid");
        let b = 6;
        let (mut z, s) = (normal(b * 3, &mut rng), normal(b * 2, &mut rng));
        let perm = [3, 0, 5, 1, 2, 4];
        let mut v = Vclub::new();
        let mut gz = vec![0.0; z.len()];
        let base = v
            .estimate_with_perm(&q, &z, &s, b, &perm, Some(&mut gz))
            .expect("shapes");
        // The value equals the two log-likelihood means of Eq. 5.
        let shuffled: Vec<f32> = perm
            .iter()
            .flat_map(|&p| s[p * 2..p * 2 + 2].to_vec())
            .collect();
        let mut c = TransitionCache::default();
        let (mut pos, mut neg) = (vec![0.0; b], vec![0.0; b]);
        q.log_likelihood(&z, &s, b, &mut pos, &mut c)
            .expect("shapes");
        q.log_likelihood(&z, &shuffled, b, &mut neg, &mut c)
            .expect("shapes");
        let want = pos.iter().zip(&neg).map(|(p, n)| p - n).sum::<f32>() / b as f32;
        assert!((base - want).abs() < 1e-5, "{base} vs {want}");
        assert_gradient("z", &mut z, &gz, 1e-3, 3e-3, |z| {
            v.estimate_with_perm(&q, z, &s, b, &perm, None).expect("ok") as f64
        });
        assert!(
            v.estimate_with_perm(&q, &z, &s, b, &[0, 1, 2, 3, 4, 6], None)
                .is_err()
        );
    }

    /// Trains a fresh q on (z, s') pairs, then returns the vCLUB estimate on held-out pairs.
    fn fitted_vclub(pairs: impl Fn(&mut ChaCha8Rng, usize) -> (Vec<f32>, Vec<f32>)) -> f32 {
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        let cfg = TransitionConfig {
            hidden: vec![32, 32],
            lr: 3e-3,
        };
        let mut q = TransitionNet::new(3, 2, &cfg, &mut rng).expect("valid");
        let mut c = TransitionCache::default();
        for _ in 0..300 {
            let (z, s) = pairs(&mut rng, 128);
            q.train_step(&z, &s, 128, &mut c).expect("shapes");
        }
        let (z, s) = pairs(&mut rng, 4096);
        Vclub::new()
            .estimate(&q, &z, &s, 4096, &mut rng, None)
            .expect("shapes")
    }

    #[test]
    fn near_zero_when_independent_and_positive_when_z_encodes_s_next() {
        let independent = fitted_vclub(|rng, b| (normal(b * 3, rng), normal(b * 2, rng)));
        let encoded = fitted_vclub(|rng, b| {
            let z = normal(b * 3, rng);
            let s = z
                .chunks(3)
                .flat_map(|r| [r[0] + 0.5 * r[2], r[1] - r[0]])
                .collect();
            (z, s)
        });
        eprintln!("vCLUB after fitting q: independent {independent:.4}, encoded {encoded:.3}");
        assert!(independent.abs() < 0.1, "independent: {independent}");
        // Perfect prediction with the tanh floor e^{-1} on the variance gives about
        // e · Var(s'_j) per dimension (≈ 3.4 + 5.4 here); demand a clear margin.
        assert!(encoded > 3.0, "encoded: {encoded}");
    }
}
