//! Diagonal Gaussian policy with a state-independent log-std.

use crate::{Activation, Mlp, MlpCache, NnError};
use rand::Rng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

const HALF_LOG_2PI: f32 = 0.918_938_5;

/// `π(a|s) = N(μ(s), diag(σ²))` with `μ` an MLP (tanh output) and `log σ` a free vector.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GaussianPolicy {
    /// The mean network: `[obs_dim] → hidden (ReLU) → [act_dim] (Tanh)`.
    pub net: Mlp,
    /// `[act_dim]` log standard deviations.
    pub log_std: Vec<f32>,
}

impl GaussianPolicy {
    /// The paper's policy shape: hidden layers with ReLU and a Tanh output; `log σ = init_log_std`.
    pub fn new(
        obs_dim: usize,
        act_dim: usize,
        hidden: &[usize],
        init_log_std: f32,
        rng: &mut impl Rng,
    ) -> Result<Self, NnError> {
        let acts = Activation::relu_then(hidden.len(), Activation::Tanh);
        // A small last layer starts the mean near 0 for every state.
        let net = Mlp::new(obs_dim, hidden, act_dim, &acts, 0.01, rng)?;
        Ok(Self {
            net,
            log_std: vec![init_log_std; act_dim],
        })
    }

    /// Checks a (possibly deserialized) policy for `obs_dim` → `act_dim`: its mean
    /// network ([`Mlp::check`]) and one finite log-std per action.
    pub fn check(&self, obs_dim: usize, act_dim: usize) -> Result<(), NnError> {
        self.net.check(obs_dim, act_dim)?;
        if self.log_std.len() != act_dim || self.log_std.iter().any(|v| !v.is_finite()) {
            return Err(NnError::Shape(format!(
                "{} log-stds (all finite: {}) for {act_dim} actions",
                self.log_std.len(),
                self.log_std.iter().all(|v| v.is_finite())
            )));
        }
        Ok(())
    }

    /// Action width.
    pub fn act_dim(&self) -> usize {
        self.log_std.len()
    }

    /// Observation width.
    pub fn obs_dim(&self) -> usize {
        self.net.input_dim()
    }

    /// Means `[batch, act_dim]` for normalized observations `[batch, obs_dim]`.
    pub fn mean<'c>(&self, obs: &[f32], batch: usize, cache: &'c mut MlpCache) -> &'c [f32] {
        self.net.forward(obs, batch, cache)
    }

    /// Samples actions (`[batch, act_dim]`) and writes their log-probabilities (`[batch]`).
    pub fn sample(
        &self,
        obs: &[f32],
        batch: usize,
        cache: &mut MlpCache,
        rng: &mut impl Rng,
        actions: &mut [f32],
        logp: &mut [f32],
    ) {
        let d = self.act_dim();
        let mean = self.net.forward(obs, batch, cache);
        for b in 0..batch {
            let mut lp = 0.0;
            for j in 0..d {
                let eps: f32 = rng.sample(StandardNormal);
                actions[b * d + j] = mean[b * d + j] + self.log_std[j].exp() * eps;
                lp += -0.5 * eps * eps - self.log_std[j] - HALF_LOG_2PI;
            }
            logp[b] = lp;
        }
    }

    /// `log π(a|s)` of one row given its mean.
    pub fn log_prob(&self, mean: &[f32], action: &[f32]) -> f32 {
        mean.iter()
            .zip(action)
            .zip(&self.log_std)
            .map(|((m, a), ls)| {
                let z = (a - m) / ls.exp();
                -0.5 * z * z - ls - HALF_LOG_2PI
            })
            .sum()
    }

    /// Gradients of `log π(a|s)` of one row: adds `w · ∂/∂μ` to `d_mean` and `w · ∂/∂log σ`
    /// to `d_log_std`.
    pub fn log_prob_grad(
        &self,
        mean: &[f32],
        action: &[f32],
        w: f32,
        d_mean: &mut [f32],
        d_log_std: &mut [f32],
    ) {
        for j in 0..self.act_dim() {
            let inv_var = (-2.0 * self.log_std[j]).exp();
            let diff = action[j] - mean[j];
            d_mean[j] += w * diff * inv_var;
            d_log_std[j] += w * (diff * diff * inv_var - 1.0);
        }
    }

    /// Entropy of the (state-independent) distribution.
    pub fn entropy(&self) -> f32 {
        self.log_std.iter().map(|ls| ls + 0.5 + HALF_LOG_2PI).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grad_check::assert_gradient;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn log_prob_and_entropy_match_the_normal_density() {
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        let mut p = GaussianPolicy::new(3, 2, &[4], 0.0, &mut rng).expect("valid");
        let tau = std::f64::consts::TAU;
        // At the mean with σ = 1 in 2 dims: log N = -ln 2π.
        assert!((p.log_prob(&[0.3, -0.2], &[0.3, -0.2]) as f64 + tau.ln()).abs() < 1e-6);
        // One σ = e^0.5 off in dim 0: -½ - 0.5 - ½ln 2π there, -½ln 2π in dim 1.
        p.log_std = vec![0.5, 0.0];
        let s = 0.5f64.exp();
        let lp = p.log_prob(&[0.0, 0.0], &[s as f32, 0.0]) as f64;
        assert!((lp - (-0.5 - 0.5 - tau.ln())).abs() < 1e-5, "{lp}");
        // H = Σ log σ + d·(½ + ½ ln 2π).
        let h = p.entropy() as f64;
        assert!(
            (h - (0.5 + 2.0 * (0.5 + 0.5 * tau.ln()))).abs() < 1e-5,
            "{h}"
        );
    }

    #[test]
    fn log_prob_gradient_matches_finite_differences() {
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        let mut p = GaussianPolicy::new(3, 2, &[4], -0.3, &mut rng).expect("valid");
        p.log_std = vec![-0.3, 0.2];
        let (mean, action) = ([0.1f32, -0.4], [0.5f32, 0.3]);
        let (mut dm, mut ds) = (vec![0.0; 2], vec![0.0; 2]);
        p.log_prob_grad(&mean, &action, 1.0, &mut dm, &mut ds);
        assert_gradient("mean", &mut mean.clone(), &dm, 1e-3, 1e-2, |m| {
            p.log_prob(m, &action) as f64
        });
        let mut log_std = p.log_std.clone();
        assert_gradient("log_std", &mut log_std, &ds, 1e-3, 1e-2, |ls| {
            p.log_std.copy_from_slice(ls);
            p.log_prob(&mean, &action) as f64
        });
    }

    #[test]
    fn sampled_log_probs_match_the_density() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let p = GaussianPolicy::new(3, 2, &[8], -0.5, &mut rng).expect("valid");
        let obs = [0.2, -0.1, 0.4, 1.0, 0.0, -1.0];
        let mut cache = MlpCache::default();
        let (mut a, mut lp) = (vec![0.0; 4], vec![0.0; 2]);
        p.sample(&obs, 2, &mut cache, &mut rng, &mut a, &mut lp);
        let mean = p.mean(&obs, 2, &mut cache).to_vec();
        for b in 0..2 {
            let direct = p.log_prob(&mean[b * 2..b * 2 + 2], &a[b * 2..b * 2 + 2]);
            assert!((direct - lp[b]).abs() < 1e-4);
        }
    }
}
