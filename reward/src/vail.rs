//! VAIL's discriminator (Peng et al., 2019): a variational information bottleneck
//! between `(s, a)` and the discriminator's input.

use crate::discriminator::{TILE_ROWS, check_mlp};
use crate::error::check_len;
use crate::loss::{gail_bce, training_reward};
use crate::params::ParamVector;
use crate::{
    Discriminator, DiscriminatorBatch, DiscriminatorOptimizer, Member, RewardError, paper,
};
use darl_nn::{Activation, Mlp, MlpCache};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

/// Shape and bottleneck settings of a [`VailDiscriminator`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VailConfig {
    /// Hidden widths of `E^μ` and of `E^σ` (ReLU after each, linear output).
    pub hidden: Vec<usize>,
    /// Embedding width `Dim(z)`.
    pub embed: usize,
    /// Information constraint `I_c` (nats), the target of the mean KL.
    pub i_c: f32,
    /// Dual step size `α_β` of the adaptive `β`.
    pub alpha_beta: f32,
    /// `β` before the first update.
    pub beta_init: f32,
}

impl VailConfig {
    /// The paper's VAIL (table "Particular hyper-parameters for VAIL"): `E^μ`, `E^σ`
    /// [256, 128] → 128, `D(z)` linear → 1, adaptive `β` with `I_c` = 0.5 from `β` = 0;
    /// `α_β` = 1e-5 from Peng et al. ([`paper::VAIL_ALPHA_BETA`]).
    pub fn paper() -> Self {
        Self {
            hidden: paper::VAIL_HIDDEN.to_vec(),
            embed: paper::VAIL_EMBED_DIM,
            i_c: paper::VAIL_I_C,
            alpha_beta: paper::VAIL_ALPHA_BETA,
            beta_init: 0.0,
        }
    }
}

/// Checks `β`, `I_c` and `α_β`.
fn check_dual(beta: f32, i_c: f32, alpha_beta: f32) -> Result<(), RewardError> {
    for (what, v) in [("β", beta), ("I_c", i_c), ("α_β", alpha_beta)] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(RewardError::Config(format!(
                "VAIL {what} = {v} must be ≥ 0"
            )));
        }
    }
    Ok(())
}

/// VAIL's discriminator: `z ~ N(μ(s, a), σ(s, a)²)`, `logit = w · z + b`, `D = σ(logit)`.
///
/// - `E^μ`: `[B, obs_dim + act_dim] → [B, embed]` (input `[s | a]`), ReLU hidden
///   layers, linear output.
/// - `E^σ`: same shape; its linear output is **`log σ`**, clamped to
///   [[`VailDiscriminator::LOG_STD_MIN`], [`VailDiscriminator::LOG_STD_MAX`]] before
///   `σ = exp(log σ)`: `σ` is positive by construction, the KL's `−log σ` term is
///   exact, and neither `σ` nor `σ²` can underflow to 0 or overflow (outside the
///   clamp the gradient to `E^σ` is 0, as for any hard clamp).
/// - Training samples `z = μ + σ ⊙ ε` (reparameterization, `ε ~ N(0, I)` from the
///   caller's rng), so the loss reaches both encoders.
/// - Loss: GAIL BCE ([`gail_bce`], expert label 1) + `β (mean_B KL(N(μ, σ²) ‖ N(0, I))
///   − I_c)`, with `KL = ½ Σ_j (μ_j² + σ_j² − 1 − 2 log σ_j)` per row.
/// - After each update `β ← max(0, β + α_β (mean KL − I_c))` (dual ascent), with the
///   mean KL of that update's batch measured before its step.
/// - Inference (policy reward, export) is deterministic: `z = μ(s, a)`.
///
/// Flat parameter and gradient layout: `[D | E^μ | E^σ]`, each in [`Mlp`]'s layer
/// order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VailDiscriminator {
    obs_dim: usize,
    act_dim: usize,
    mu: Mlp,
    log_std: Mlp,
    head: Mlp,
    beta: f32,
    i_c: f32,
    alpha_beta: f32,
}

/// Reusable scratch of a [`VailDiscriminator`]'s passes.
#[derive(Debug, Default, Clone)]
pub struct VailCache {
    mu: MlpCache,
    log_std: MlpCache,
    head: MlpCache,
    /// `[B, obs_dim + act_dim]`.
    x: Vec<f32>,
    /// `[B, embed]` each: `μ`, raw `log σ` (before the clamp), `σ`, `ε`, `z`.
    mean: Vec<f32>,
    raw_log_std: Vec<f32>,
    std: Vec<f32>,
    eps: Vec<f32>,
    z: Vec<f32>,
    /// `[B]`.
    logits: Vec<f32>,
    d_logits: Vec<f32>,
    /// `[B, embed]`: dL/dz, dL/dμ, dL/d(raw log σ).
    d_z: Vec<f32>,
    d_mu: Vec<f32>,
    d_log_std: Vec<f32>,
    grads: Vec<f32>,
}

impl VailCache {
    /// Logits `[B]` of the last pass (sampled `z` after
    /// [`VailDiscriminator::gradients`], `z = μ` after the deterministic helpers'
    /// last tile).
    pub fn logits(&self) -> &[f32] {
        &self.logits
    }

    /// Gradient (flat layout `[D | E^μ | E^σ]`) of the last
    /// [`VailDiscriminator::gradients`].
    pub fn grads(&self) -> &[f32] {
        &self.grads
    }

    /// The `z` (`[B, embed]`) of the last [`VailDiscriminator::gradients`].
    pub fn z(&self) -> &[f32] {
        &self.z
    }
}

/// What one VAIL update measured, before its step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VailStats {
    /// `bce + β (kl − I_c)`, the loss the step descends.
    pub loss: f32,
    /// The GAIL loss (Eq. 2, each class averaged over its own rows) on sampled `z`.
    pub bce: f32,
    /// Mean KL over the batch's rows (nats).
    pub kl: f32,
    /// `β` of this loss.
    pub beta: f32,
    /// `max(0, β + α_β (kl − I_c))`: `β` after the update.
    pub beta_next: f32,
    /// Fraction of expert rows with `D > 0.5` (sampled `z`).
    pub acc_expert: f32,
    /// Fraction of learner rows with `D < 0.5` (sampled `z`).
    pub acc_learner: f32,
    /// Mean `D` on the expert rows (sampled `z`).
    pub d_expert: f32,
    /// Mean `D` on the learner rows (sampled `z`).
    pub d_learner: f32,
}

impl VailDiscriminator {
    /// Lower clamp of `log σ` (σ ≥ 4.5e-5).
    pub const LOG_STD_MIN: f32 = -10.0;
    /// Upper clamp of `log σ` (σ ≤ 20).
    pub const LOG_STD_MAX: f32 = 3.0;

    /// A freshly initialized VAIL discriminator for `obs_dim`-wide states and
    /// `act_dim`-wide actions (PyTorch-default uniform initialization).
    pub fn new(
        obs_dim: usize,
        act_dim: usize,
        config: &VailConfig,
        rng: &mut impl Rng,
    ) -> Result<Self, RewardError> {
        if obs_dim == 0 || act_dim == 0 || config.embed == 0 {
            return Err(RewardError::Config(format!(
                "obs_dim {obs_dim}, act_dim {act_dim} and embed {} must be positive",
                config.embed
            )));
        }
        check_dual(config.beta_init, config.i_c, config.alpha_beta)?;
        let acts = Activation::relu_then(config.hidden.len(), Activation::Linear);
        let input = obs_dim + act_dim;
        let mu = Mlp::new(input, &config.hidden, config.embed, &acts, 1.0, rng)?;
        let log_std = Mlp::new(input, &config.hidden, config.embed, &acts, 1.0, rng)?;
        let head = Mlp::new(config.embed, &[], 1, &[Activation::Linear], 1.0, rng)?;
        let d = Self {
            obs_dim,
            act_dim,
            mu,
            log_std,
            head,
            beta: config.beta_init,
            i_c: config.i_c,
            alpha_beta: config.alpha_beta,
        };
        d.validate()?;
        Ok(d)
    }

    /// Checks widths, parameters and the dual variables (used after deserializing).
    pub fn validate(&self) -> Result<(), RewardError> {
        if self.obs_dim == 0 || self.act_dim == 0 {
            return Err(RewardError::Config("zero obs or act width".into()));
        }
        let (input, embed) = (self.obs_dim + self.act_dim, self.mu.output_dim());
        check_mlp("VAIL E^μ", &self.mu, input, embed)?;
        check_mlp("VAIL E^σ", &self.log_std, input, embed)?;
        check_mlp("VAIL D(z)", &self.head, embed, 1)?;
        check_dual(self.beta, self.i_c, self.alpha_beta)
    }

    /// State width.
    pub fn obs_dim(&self) -> usize {
        self.obs_dim
    }

    /// Action width.
    pub fn act_dim(&self) -> usize {
        self.act_dim
    }

    /// Embedding width `Dim(z)`.
    pub fn embed_dim(&self) -> usize {
        self.mu.output_dim()
    }

    /// `E^μ` (`[B, obs_dim + act_dim] → [B, embed]`).
    pub fn mean_encoder(&self) -> &Mlp {
        &self.mu
    }

    /// `E^σ` (`[B, obs_dim + act_dim] → [B, embed]`, outputs `log σ` before the clamp).
    pub fn log_std_encoder(&self) -> &Mlp {
        &self.log_std
    }

    /// `D(z)` (`[B, embed] → [B, 1]` logit).
    pub fn head(&self) -> &Mlp {
        &self.head
    }

    /// The current KL weight `β`.
    pub fn beta(&self) -> f32 {
        self.beta
    }

    /// Sets `β` (e.g. when resuming); refuses negative or non-finite values.
    pub fn set_beta(&mut self, beta: f32) -> Result<(), RewardError> {
        check_dual(beta, self.i_c, self.alpha_beta)?;
        self.beta = beta;
        Ok(())
    }

    /// The information constraint `I_c`.
    pub fn i_c(&self) -> f32 {
        self.i_c
    }

    /// The dual step size `α_β`.
    pub fn alpha_beta(&self) -> f32 {
        self.alpha_beta
    }

    /// Parameter count of all nets.
    pub fn n_params(&self) -> usize {
        self.param_parts().iter().map(|p| p.len()).sum()
    }

    /// RMSProp over `D`, `E^μ` and `E^σ` with learning rate `lr` (the paper's
    /// discriminator optimizer, [`crate::paper::DISCRIMINATOR_LR`]).
    pub fn optimizer(&self, lr: f32) -> DiscriminatorOptimizer {
        let sizes: Vec<usize> = self.param_parts().iter().map(|p| p.len()).collect();
        DiscriminatorOptimizer::for_parts(&sizes, lr)
    }

    /// Fills `cache.x` (`[rows, obs_dim + act_dim]`) with `[s | a]`.
    fn fill_input(
        &self,
        obs: &[f32],
        act: &[f32],
        rows: usize,
        cache: &mut VailCache,
    ) -> Result<(), RewardError> {
        check_len("VAIL obs", obs.len(), rows * self.obs_dim)?;
        check_len("VAIL act", act.len(), rows * self.act_dim)?;
        cache.x.clear();
        for (o, a) in obs
            .chunks_exact(self.obs_dim)
            .zip(act.chunks_exact(self.act_dim))
        {
            cache.x.extend_from_slice(o);
            cache.x.extend_from_slice(a);
        }
        Ok(())
    }

    /// The loss on `batch` (`next_obs` unused) with the noise `eps` (`[B, embed]`,
    /// finite) and the current `β`, and its gradient with respect to every parameter
    /// (kept in [`VailCache::grads`]), without stepping or changing `β`.
    pub fn gradients(
        &self,
        batch: &DiscriminatorBatch<'_>,
        eps: &[f32],
        cache: &mut VailCache,
    ) -> Result<VailStats, RewardError> {
        let b = batch.len();
        if b == 0 {
            return Err(RewardError::Batch("VAIL update on zero rows".into()));
        }
        let e = self.embed_dim();
        self.fill_input(batch.obs, batch.act, b, cache)?;
        check_len("VAIL eps", eps.len(), b * e)?;
        if eps.iter().any(|v| !v.is_finite()) {
            return Err(RewardError::Batch("VAIL noise ε is not finite".into()));
        }
        // Encoders, reparameterized sample, KL.
        let mean = self.mu.forward(&cache.x, b, &mut cache.mu);
        let raw = self.log_std.forward(&cache.x, b, &mut cache.log_std);
        cache.mean.clear();
        cache.mean.extend_from_slice(mean);
        cache.raw_log_std.clear();
        cache.raw_log_std.extend_from_slice(raw);
        cache.eps.clear();
        cache.eps.extend_from_slice(eps);
        cache.std.clear();
        cache.z.clear();
        let mut kl_sum = 0.0f64;
        for ((&m, &r), &n) in cache.mean.iter().zip(&cache.raw_log_std).zip(eps) {
            let ls = r.clamp(Self::LOG_STD_MIN, Self::LOG_STD_MAX);
            let s = ls.exp();
            cache.std.push(s);
            cache.z.push(m + s * n);
            kl_sum += 0.5 * (m as f64 * m as f64 + s as f64 * s as f64 - 1.0 - 2.0 * ls as f64);
        }
        let kl = (kl_sum / b as f64) as f32;
        let logits = self.head.forward(&cache.z, b, &mut cache.head);
        cache.logits.clear();
        cache.logits.extend_from_slice(logits);
        cache.d_logits.resize(b, 0.0);
        let bce = gail_bce(&cache.logits, batch.is_expert, &mut cache.d_logits)?;
        // Backward: D, then through z = μ + σ ε and the KL into both encoders.
        cache.grads.clear();
        cache.grads.resize(self.n_params(), 0.0);
        let (g_head, rest) = cache.grads.split_at_mut(self.head.n_params());
        let (g_mu, g_ls) = rest.split_at_mut(self.mu.n_params());
        cache.d_z.resize(b * e, 0.0);
        self.head.backward(
            &cache.z,
            &mut cache.head,
            &cache.d_logits,
            g_head,
            Some(&mut cache.d_z),
        );
        let k = self.beta / b as f32;
        cache.d_mu.clear();
        cache.d_mu.extend(
            cache
                .d_z
                .iter()
                .zip(&cache.mean)
                .map(|(&dz, &m)| dz + k * m),
        );
        cache.d_log_std.clear();
        cache.d_log_std.extend(
            cache
                .d_z
                .iter()
                .zip(&cache.raw_log_std)
                .zip(&cache.std)
                .zip(&cache.eps)
                .map(|(((&dz, &r), &s), &n)| {
                    if (Self::LOG_STD_MIN..=Self::LOG_STD_MAX).contains(&r) {
                        // dz/d log σ = σ ε ; dKL/d log σ = σ² − 1.
                        dz * s * n + k * (s * s - 1.0)
                    } else {
                        0.0
                    }
                }),
        );
        self.mu
            .backward(&cache.x, &mut cache.mu, &cache.d_mu, g_mu, None);
        self.log_std
            .backward(&cache.x, &mut cache.log_std, &cache.d_log_std, g_ls, None);
        Ok(VailStats {
            loss: bce.loss + self.beta * (kl - self.i_c),
            bce: bce.loss,
            kl,
            beta: self.beta,
            beta_next: (self.beta + self.alpha_beta * (kl - self.i_c)).max(0.0),
            acc_expert: bce.acc_expert,
            acc_learner: bce.acc_learner,
            d_expert: bce.d_expert,
            d_learner: bce.d_learner,
        })
    }

    /// One update: draws `ε ~ N(0, I)` from `rng`, [`VailDiscriminator::gradients`],
    /// one step of `opt` (from [`VailDiscriminator::optimizer`]), then the dual step
    /// of `β`. Returns the stats measured before the step.
    pub fn update(
        &mut self,
        opt: &mut DiscriminatorOptimizer,
        batch: &DiscriminatorBatch<'_>,
        rng: &mut impl Rng,
        cache: &mut VailCache,
    ) -> Result<VailStats, RewardError> {
        let n = batch.len() * self.embed_dim();
        let mut eps = std::mem::take(&mut cache.eps);
        eps.clear();
        eps.extend((0..n).map(|_| rng.sample::<f32, _>(StandardNormal)));
        let stats = self.gradients(batch, &eps, cache);
        cache.eps = eps;
        let stats = stats?;
        let grads = std::mem::take(&mut cache.grads);
        let stepped = opt.step_parts(self.param_parts_mut(), &grads);
        cache.grads = grads;
        stepped?;
        self.beta = stats.beta_next;
        Ok(stats)
    }

    /// Deterministic logits `D(μ(s, a))` (`σ` ignored) of `rows` rows (`obs`
    /// `[rows, obs_dim]`, `act` `[rows, act_dim]`) into `out` (`[rows]`), tile by tile.
    pub fn deterministic_logits(
        &self,
        obs: &[f32],
        act: &[f32],
        rows: usize,
        out: &mut [f32],
        cache: &mut VailCache,
    ) -> Result<(), RewardError> {
        let (od, ad) = (self.obs_dim, self.act_dim);
        check_len("VAIL obs", obs.len(), rows * od)?;
        check_len("VAIL act", act.len(), rows * ad)?;
        check_len("VAIL logits", out.len(), rows)?;
        for (t, o) in out.chunks_mut(TILE_ROWS).enumerate() {
            let (r0, n) = (t * TILE_ROWS, o.len());
            self.fill_input(
                &obs[r0 * od..(r0 + n) * od],
                &act[r0 * ad..(r0 + n) * ad],
                n,
                cache,
            )?;
            let mean = self.mu.forward(&cache.x, n, &mut cache.mu);
            let logits = self.head.forward(mean, n, &mut cache.head);
            o.copy_from_slice(logits);
            cache.logits.clear();
            cache.logits.extend_from_slice(logits);
        }
        Ok(())
    }

    /// The policy's training reward `−log(1 − D(μ(s, a)))` (deterministic mean, no
    /// sampling) of `rows` rows into `out` (`[rows]`).
    pub fn policy_rewards(
        &self,
        obs: &[f32],
        act: &[f32],
        rows: usize,
        out: &mut [f32],
        cache: &mut VailCache,
    ) -> Result<(), RewardError> {
        self.deterministic_logits(obs, act, rows, out, cache)?;
        out.iter_mut().for_each(|v| *v = training_reward(*v));
        Ok(())
    }

    /// `D ∘ E^μ` as one plain [`Discriminator`] reading `[s | a]`: its head is the
    /// stacked network `[obs_dim + act_dim → hidden… → embed (linear) → 1]` (`E^μ`'s
    /// layers, then `D`'s), so its logit is [`VailDiscriminator::deterministic_logits`].
    pub fn export_discriminator(&self) -> Result<Discriminator, RewardError> {
        let sizes = self.mu.sizes();
        let mut acts = self.mu.activations().to_vec();
        acts.extend_from_slice(self.head.activations());
        // The rng only fills parameters that are overwritten below.
        let mut net = Mlp::new(
            sizes[0],
            &sizes[1..],
            1,
            &acts,
            1.0,
            &mut ChaCha8Rng::seed_from_u64(0),
        )?;
        // Both nets store their layers in order (W_l, b_l), so the stacked network's
        // flat parameters are E^μ's followed by D's.
        let flat = [self.mu.params(), self.head.params()].concat();
        check_len("VAIL stacked parameters", flat.len(), net.n_params())?;
        net.params_mut().copy_from_slice(&flat);
        Discriminator::from_nets(self.obs_dim, self.act_dim, net, None)
    }

    /// A frozen ensemble member of [`VailDiscriminator::export_discriminator`], for an
    /// [`crate::Ensemble`] with [`crate::RewardForm::MeanProbability`] (VAIL's
    /// `−log(1 − D)`). `d_expert` / `d_learner` are its mean outputs on expert and
    /// learner data (e.g. from [`Discriminator::mean_probability`] of the export).
    pub fn export_member(
        &self,
        d_expert: f32,
        d_learner: f32,
        iteration: u32,
    ) -> Result<Member, RewardError> {
        Member::new(self.export_discriminator()?, d_expert, d_learner, iteration)
    }
}

impl crate::params::ParamVector for VailDiscriminator {
    /// The parameter vectors in flat-layout order: `D`, `E^μ`, `E^σ`.
    fn param_parts(&self) -> Vec<&[f32]> {
        vec![self.head.params(), self.mu.params(), self.log_std.params()]
    }
    /// The parameter vectors, mutable, in flat-layout order.
    fn param_parts_mut(&mut self) -> Vec<&mut [f32]> {
        vec![
            self.head.params_mut(),
            self.mu.params_mut(),
            self.log_std.params_mut(),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{DiscriminatorCache, Ensemble, RewardForm};
    use darl_nn::RunningNorm;
    use darl_nn::grad_check::assert_gradient;

    fn small(embed: usize) -> VailConfig {
        VailConfig {
            hidden: vec![6, 5],
            embed,
            i_c: 0.5,
            alpha_beta: 1e-5,
            beta_init: 0.0,
        }
    }

    fn normal(n: usize, rng: &mut ChaCha8Rng) -> Vec<f32> {
        (0..n).map(|_| rng.sample(StandardNormal)).collect()
    }

    #[test]
    fn gradients_through_both_encoders_d_and_the_kl_match_finite_differences() {
        let mut rng = ChaCha8Rng::seed_from_u64(13);
        let (od, ad, b, e) = (3, 2, 8, 4);
        let mut d = VailDiscriminator::new(od, ad, &small(e), &mut rng).expect("valid");
        d.set_beta(0.7).expect("valid");
        let (obs, act, eps) = (
            normal(b * od, &mut rng),
            normal(b * ad, &mut rng),
            normal(b * e, &mut rng),
        );
        let is_expert = [true, false, false, true, true, false, true, false];
        let batch = DiscriminatorBatch {
            obs: &obs,
            act: &act,
            next_obs: None,
            is_expert: &is_expert,
        };
        let mut c = VailCache::default();
        let s = d.gradients(&batch, &eps, &mut c).expect("valid");
        assert!((s.loss - (s.bce + 0.7 * (s.kl - 0.5))).abs() < 1e-5);
        assert!(s.kl > 0.0);
        let grads = c.grads().to_vec();
        let mut flat = d.params_flat();
        assert_gradient("param", &mut flat, &grads, 1e-3, 3e-3, |p| {
            d.set_params_flat(p).expect("len");
            d.gradients(&batch, &eps, &mut VailCache::default())
                .expect("valid")
                .loss as f64
        });
        d.set_params_flat(&flat).expect("len");
        // Head, mean encoder, the rest (in params_flat order) each got gradient.
        let (head, mean) = (d.head().n_params(), d.mean_encoder().n_params());
        let nonzero = [0..head, head..head + mean, head + mean..grads.len()]
            .map(|r| grads[r].iter().filter(|&&g| g != 0.0).count());
        assert!(
            nonzero.iter().all(|&n| n >= 5),
            "D, E^μ and E^σ all get gradient: {nonzero:?}"
        );
        // The KL term reaches the encoders (not D).
        d.set_beta(0.0).expect("valid");
        d.gradients(&batch, &eps, &mut c).expect("valid");
        let diff: Vec<f32> = grads
            .iter()
            .zip(c.grads())
            .map(|(a, b)| (a - b).abs())
            .collect();
        assert!(diff[..head].iter().all(|&x| x < 1e-6), "D is KL-free");
        for (lo, hi) in [(head, head + mean), (head + mean, diff.len())] {
            assert!(
                diff[lo..hi].iter().sum::<f32>() > 1e-3,
                "KL moves [{lo}, {hi})"
            );
        }
        assert!(d.gradients(&batch, &eps[1..], &mut c).is_err(), "short ε");
    }

    /// Two Gaussian blobs in `s` (expert +1, learner −1), random actions.
    fn blobs(rng: &mut ChaCha8Rng, half: usize, od: usize, ad: usize) -> (Vec<f32>, Vec<f32>) {
        let mut obs = normal(2 * half * od, rng);
        for (i, row) in obs.chunks_exact_mut(od).enumerate() {
            row[0] += if i < half { 1.0 } else { -1.0 };
        }
        (obs, normal(2 * half * ad, rng))
    }

    #[test]
    fn adaptive_beta_follows_the_kl_constraint_and_stays_non_negative() {
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        let (od, ad, half) = (3, 2, 32);
        let is_expert: Vec<bool> = (0..2 * half).map(|i| i < half).collect();
        let run = |i_c: f32, beta0: f32, steps: usize, rng: &mut ChaCha8Rng| {
            let cfg = VailConfig {
                i_c,
                alpha_beta: 0.05,
                beta_init: beta0,
                ..small(4)
            };
            let mut d = VailDiscriminator::new(od, ad, &cfg, rng).expect("valid");
            let mut opt = d.optimizer(1e-3);
            let mut c = VailCache::default();
            let mut trace = vec![];
            for _ in 0..steps {
                let (obs, act) = blobs(rng, half, od, ad);
                let batch = DiscriminatorBatch {
                    obs: &obs,
                    act: &act,
                    next_obs: None,
                    is_expert: &is_expert,
                };
                let s = d.update(&mut opt, &batch, rng, &mut c).expect("valid");
                let want = (s.beta + 0.05 * (s.kl - i_c)).max(0.0);
                assert!((s.beta_next - want).abs() < 1e-7 && d.beta() == s.beta_next);
                trace.push(s);
            }
            trace
        };
        // I_c = 0 < KL: β rises every update from 0.
        let up = run(0.0, 0.0, 20, &mut rng);
        assert_eq!(up[0].beta, 0.0);
        assert!(
            up.windows(2)
                .all(|w| w[1].beta > w[0].beta && w[0].kl > 0.0)
        );
        // I_c far above the KL: β falls from 0.3 and is held at exactly 0.
        let down = run(1e3, 0.3, 20, &mut rng);
        assert!(down.iter().all(|s| s.beta >= 0.0 && s.beta_next >= 0.0));
        assert!(down[1].beta < down[0].beta);
        assert_eq!(down[19].beta, 0.0);
        let mut d = VailDiscriminator::new(od, ad, &small(4), &mut rng).expect("valid");
        assert!(d.set_beta(-0.1).is_err() && d.set_beta(f32::NAN).is_err());
        let bad = VailConfig {
            i_c: -1.0,
            ..small(4)
        };
        assert!(VailDiscriminator::new(od, ad, &bad, &mut rng).is_err());
    }

    #[test]
    fn exported_member_reproduces_the_deterministic_logits() {
        let mut rng = ChaCha8Rng::seed_from_u64(6);
        let (od, ad, n) = (4, 2, 300);
        let paper = VailDiscriminator::new(11, 3, &VailConfig::paper(), &mut rng).expect("ok");
        let exported = paper.export_discriminator().expect("valid");
        assert_eq!(exported.head().sizes(), &[14, 256, 128, 128, 1]);
        use Activation::{Linear, Relu};
        assert_eq!(exported.head().activations(), &[Relu, Relu, Linear, Linear]);
        assert_eq!(
            (paper.embed_dim(), paper.beta(), paper.i_c()),
            (128, 0.0, 0.5)
        );

        let d = VailDiscriminator::new(od, ad, &small(5), &mut rng).expect("ok");
        let obs = normal(n * od, &mut rng);
        let act: Vec<f32> = (0..n * ad).map(|_| rng.random_range(-1.0..1.0)).collect();
        let mut c = VailCache::default();
        let mut want = vec![0.0; n];
        d.deterministic_logits(&obs, &act, n, &mut want, &mut c)
            .expect("ok");
        // The sampled path at ε = 0 is the deterministic one.
        let is_expert: Vec<bool> = (0..n).map(|i| i % 2 == 0).collect();
        let batch = DiscriminatorBatch {
            obs: &obs,
            act: &act,
            next_obs: None,
            is_expert: &is_expert,
        };
        d.gradients(&batch, &vec![0.0; n * 5], &mut c).expect("ok");
        for (a, b) in c.logits().iter().zip(&want) {
            assert!((a - b).abs() < 1e-5, "{a} vs {b}");
        }
        let member_disc = d.export_discriminator().expect("valid");
        let mut dc = DiscriminatorCache::default();
        member_disc.forward(&obs, &act, n, &mut dc).expect("ok");
        for (i, (a, b)) in dc.logits().iter().zip(&want).enumerate() {
            assert!((a - b).abs() < 1e-5, "row {i}: {a} vs {b}");
        }
        // Through the ensemble (identity normalizer): VAIL's −log(1 − D(μ)).
        let d_e = member_disc
            .mean_probability(&obs, &act, n, &mut dc)
            .expect("ok");
        let m = d.export_member(d_e, 0.5, 0).expect("valid");
        let norm = RunningNorm::from_stats(vec![0.0; od], vec![1.0; od], 1.0);
        let e = Ensemble::new("toy", "vail", norm, vec![m], RewardForm::MeanProbability)
            .expect("valid");
        let (mut got, mut rewards) = (vec![0.0; n], vec![0.0; n]);
        e.rewards(&obs, &act, &mut got).expect("ok");
        d.policy_rewards(&obs, &act, n, &mut rewards, &mut c)
            .expect("ok");
        for (i, (a, b)) in got.iter().zip(&rewards).enumerate() {
            assert!((a - b).abs() < 1e-4 * (1.0 + b), "row {i}: {a} vs {b}");
        }
    }

    #[test]
    fn vail_separates_the_classes_while_beta_holds_the_kl_near_i_c() {
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let (od, ad, half) = (4, 2, 64);
        let cfg = VailConfig {
            hidden: vec![32, 32],
            embed: 8,
            i_c: 0.5,
            // Faster than Peng et al.'s 1e-5 so that the constraint binds within a
            // test's few hundred updates.
            alpha_beta: 0.01,
            beta_init: 0.0,
        };
        let mut d = VailDiscriminator::new(od, ad, &cfg, &mut rng).expect("valid");
        let mut opt = d.optimizer(1e-3);
        let mut c = VailCache::default();
        let is_expert: Vec<bool> = (0..2 * half).map(|i| i < half).collect();
        let mut trace = vec![];
        for _ in 0..STEPS {
            let (obs, act) = blobs(&mut rng, half, od, ad);
            let batch = DiscriminatorBatch {
                obs: &obs,
                act: &act,
                next_obs: None,
                is_expert: &is_expert,
            };
            trace.push(d.update(&mut opt, &batch, &mut rng, &mut c).expect("valid"));
        }
        const STEPS: usize = 800;
        let tail = &trace[STEPS - 200..];
        let mean = |f: fn(&VailStats) -> f32| tail.iter().map(f).sum::<f32>() / tail.len() as f32;
        let (kl, acc_e, acc_l, beta) = (
            mean(|s| s.kl),
            mean(|s| s.acc_expert),
            mean(|s| s.acc_learner),
            mean(|s| s.beta),
        );
        let peak_kl = trace.iter().map(|s| s.kl).fold(0.0, f32::max);
        eprintln!(
            "VAIL: last-200 mean KL {kl:.3} (peak {peak_kl:.3}), β {beta:.3}, \
             acc {acc_e:.2}/{acc_l:.2}"
        );
        assert!(beta > 0.0, "the constraint became active");
        assert!((kl - cfg.i_c).abs() < 0.1, "KL {kl} held near I_c");
        assert!(acc_e > 0.65 && acc_l > 0.65, "acc {acc_e} / {acc_l}");
    }
}
