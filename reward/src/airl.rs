//! AIRL's discriminator (Fu et al., 2018): the paper's AIRL-SA and AIRL-SO baselines.

use crate::discriminator::{TILE_ROWS, check_mlp};
use crate::error::check_len;
use crate::loss::{GailBce, gail_bce};
use crate::params::ParamVector;
use crate::{Discriminator, DiscriminatorOptimizer, Member, RewardError, paper};
use darl_nn::{Activation, Mlp, MlpCache};
use rand::Rng;
use serde::{Deserialize, Serialize};

/// Shape and discount of an [`AirlDiscriminator`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AirlConfig {
    /// AIRL-SO (`g(s)`) rather than AIRL-SA (`g(s, a)`).
    pub state_only: bool,
    /// Discount `γ` of the shaping term `γ h(s') − h(s)`, in [0, 1]: the policy's
    /// discount (AIRL's optimum `h = V*` holds for the MDP the policy solves).
    pub gamma: f32,
    /// Hidden widths of `g` (ReLU after each, linear scalar output).
    pub g_hidden: Vec<usize>,
    /// Hidden widths of `h` (ReLU after each, linear scalar output).
    pub h_hidden: Vec<usize>,
}

impl AirlConfig {
    /// The paper's shape (table "Particular hyper-parameters for AIRL-SA and
    /// AIRL-SO"): `g` and `h` [128, 256, 128] → 1, ReLU ×3 then linear.
    pub fn paper(state_only: bool, gamma: f32) -> Self {
        Self {
            state_only,
            gamma,
            g_hidden: paper::AIRL_HIDDEN.to_vec(),
            h_hidden: paper::AIRL_HIDDEN.to_vec(),
        }
    }
}

/// One batch of transitions for AIRL, rows in any order.
#[derive(Debug, Clone, Copy)]
pub struct AirlBatch<'a> {
    /// `[B, obs_dim]` normalized states `s`.
    pub obs: &'a [f32],
    /// `[B, act_dim]` actions `a` (ignored by `g` under AIRL-SO).
    pub act: &'a [f32],
    /// `[B, obs_dim]` normalized next states `s'`.
    pub next_obs: &'a [f32],
    /// `[B]`: `s'` is terminal (a true termination, **not** a time-limit truncation):
    /// its potential `h(s')` is dropped, as the value of a terminal state is 0.
    pub done: &'a [bool],
    /// `[B]`: `log π(a | s)` under the *current* policy, for expert and learner rows
    /// alike (finite).
    pub log_pi: &'a [f32],
}

impl AirlBatch<'_> {
    /// Number of rows.
    pub fn len(&self) -> usize {
        self.done.len()
    }

    /// Whether the batch has no rows.
    pub fn is_empty(&self) -> bool {
        self.done.is_empty()
    }

    /// The rows `r0 .. r0 + n`.
    fn rows(&self, r0: usize, n: usize, od: usize, ad: usize) -> Self {
        Self {
            obs: &self.obs[r0 * od..(r0 + n) * od],
            act: &self.act[r0 * ad..(r0 + n) * ad],
            next_obs: &self.next_obs[r0 * od..(r0 + n) * od],
            done: &self.done[r0..r0 + n],
            log_pi: &self.log_pi[r0..r0 + n],
        }
    }
}

/// AIRL's discriminator `D = exp(f) / (exp(f) + π(a|s))`, kept as its logit
///
/// `logit = f(s, a, s') − log π(a|s)`, `f = g + γ (1 − done) h(s') − h(s)`,
///
/// with `g = g(s)` (AIRL-SO) or `g(s, a)` (AIRL-SA, input `[s | a]`) and the potential
/// `h(s)`, both scalar MLPs. It is trained with the GAIL loss ([`gail_bce`], expert
/// label 1); the policy is trained on `log D − log(1 − D)` = the logit (see
/// [`AirlDiscriminator::policy_rewards`]); the transfer reward is `g` alone
/// ([`AirlDiscriminator::export_member`] with [`crate::RewardForm::MeanLogit`]).
///
/// Inputs are expected in the same space as the exported ensemble's members see them:
/// observations normalized by the ensemble's normalizer, actions clipped to [-1, 1].
///
/// Flat parameter and gradient layout: `[g | h]`, each in [`Mlp`]'s layer order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AirlDiscriminator {
    obs_dim: usize,
    act_dim: usize,
    state_only: bool,
    gamma: f32,
    g: Mlp,
    h: Mlp,
}

/// Reusable scratch of an [`AirlDiscriminator`]'s passes.
#[derive(Debug, Default, Clone)]
pub struct AirlCache {
    g: MlpCache,
    h: MlpCache,
    /// `[B, g_in]`: `s` or `[s | a]`.
    g_in: Vec<f32>,
    /// `[2B, obs_dim]`: the `B` states, then the `B` next states (one pass of `h`).
    h_in: Vec<f32>,
    /// `[B]`: `γ (1 − done)`.
    bootstrap: Vec<f32>,
    /// `[B]`.
    logits: Vec<f32>,
    /// `[B]` dL/dlogit of the last [`AirlDiscriminator::gradients`].
    d_logits: Vec<f32>,
    /// `[2B]` dL/dh of both passes.
    d_h: Vec<f32>,
    /// Flat gradient of the last [`AirlDiscriminator::gradients`].
    grads: Vec<f32>,
    batch: usize,
    /// Whether the caches hold a full forward pass (backward needs it).
    ran: bool,
}

impl AirlCache {
    /// Logits `[B]` of the last [`AirlDiscriminator::forward`].
    pub fn logits(&self) -> &[f32] {
        &self.logits
    }

    /// Gradient (flat layout `[g | h]`) of the last [`AirlDiscriminator::gradients`].
    pub fn grads(&self) -> &[f32] {
        &self.grads
    }

    /// Rows of the last pass.
    pub fn batch(&self) -> usize {
        self.batch
    }
}

fn scalar_net(input: usize, hidden: &[usize], rng: &mut impl Rng) -> Result<Mlp, RewardError> {
    Ok(Mlp::new(
        input,
        hidden,
        1,
        &Activation::relu_then(hidden.len(), Activation::Linear),
        1.0,
        rng,
    )?)
}

impl AirlDiscriminator {
    /// The paper's AIRL-SO (`state_only`) or AIRL-SA discriminator for `obs_dim`-wide
    /// states and `act_dim`-wide actions with discount `gamma` (see [`AirlConfig::paper`]).
    pub fn new(
        obs_dim: usize,
        act_dim: usize,
        state_only: bool,
        gamma: f32,
        rng: &mut impl Rng,
    ) -> Result<Self, RewardError> {
        Self::from_config(obs_dim, act_dim, &AirlConfig::paper(state_only, gamma), rng)
    }

    /// A freshly initialized discriminator of any shape (PyTorch-default uniform init).
    pub fn from_config(
        obs_dim: usize,
        act_dim: usize,
        config: &AirlConfig,
        rng: &mut impl Rng,
    ) -> Result<Self, RewardError> {
        if obs_dim == 0 || act_dim == 0 {
            return Err(RewardError::Config(format!(
                "obs_dim {obs_dim} and act_dim {act_dim} must be positive"
            )));
        }
        let g_in = obs_dim + if config.state_only { 0 } else { act_dim };
        let g = scalar_net(g_in, &config.g_hidden, rng)?;
        let h = scalar_net(obs_dim, &config.h_hidden, rng)?;
        let d = Self {
            obs_dim,
            act_dim,
            state_only: config.state_only,
            gamma: config.gamma,
            g,
            h,
        };
        d.validate()?;
        Ok(d)
    }

    /// Checks widths, discount and parameters (used after deserializing).
    pub fn validate(&self) -> Result<(), RewardError> {
        if self.obs_dim == 0 || self.act_dim == 0 {
            return Err(RewardError::Config("zero obs or act width".into()));
        }
        if !(0.0..=1.0).contains(&self.gamma) {
            return Err(RewardError::Config(format!(
                "AIRL discount γ = {} is not in [0, 1]",
                self.gamma
            )));
        }
        check_mlp("AIRL g", &self.g, self.g_input_dim(), 1)?;
        check_mlp("AIRL h", &self.h, self.obs_dim, 1)
    }

    /// State width.
    pub fn obs_dim(&self) -> usize {
        self.obs_dim
    }

    /// Action width.
    pub fn act_dim(&self) -> usize {
        self.act_dim
    }

    /// Whether `g` reads the state only (AIRL-SO).
    pub fn is_state_only(&self) -> bool {
        self.state_only
    }

    /// The discount `γ` of the shaping term.
    pub fn gamma(&self) -> f32 {
        self.gamma
    }

    /// Input width of `g`: `obs_dim` (AIRL-SO) or `obs_dim + act_dim` (AIRL-SA).
    pub fn g_input_dim(&self) -> usize {
        self.obs_dim + if self.state_only { 0 } else { self.act_dim }
    }

    /// The reward net `g` (`[B, g_input_dim] → [B, 1]`).
    pub fn g(&self) -> &Mlp {
        &self.g
    }

    /// The potential `h` (`[B, obs_dim] → [B, 1]`).
    pub fn h(&self) -> &Mlp {
        &self.h
    }

    /// Parameter count of `g` and `h`.
    pub fn n_params(&self) -> usize {
        self.g.n_params() + self.h.n_params()
    }

    /// RMSProp over `g` and `h` with learning rate `lr` (the paper's discriminator
    /// optimizer, [`crate::paper::DISCRIMINATOR_LR`]).
    pub fn optimizer(&self, lr: f32) -> DiscriminatorOptimizer {
        DiscriminatorOptimizer::for_parts(&[self.g.n_params(), self.h.n_params()], lr)
    }

    fn check_batch(&self, b: &AirlBatch<'_>) -> Result<(), RewardError> {
        let n = b.len();
        check_len("AIRL obs", b.obs.len(), n * self.obs_dim)?;
        check_len("AIRL act", b.act.len(), n * self.act_dim)?;
        check_len("AIRL next_obs", b.next_obs.len(), n * self.obs_dim)?;
        check_len("AIRL log_pi", b.log_pi.len(), n)?;
        if let Some(i) = b.log_pi.iter().position(|l| !l.is_finite()) {
            return Err(RewardError::Batch(format!(
                "AIRL log π(a|s) of row {i} is {} (a zero-probability action?)",
                b.log_pi[i]
            )));
        }
        Ok(())
    }

    /// Fills `cache.g_in` (`[n, g_input_dim]`) from `obs` and `act`.
    fn fill_g_input(&self, obs: &[f32], act: &[f32], cache: &mut AirlCache) {
        cache.g_in.clear();
        if self.state_only {
            cache.g_in.extend_from_slice(obs);
        } else {
            for (o, a) in obs
                .chunks_exact(self.obs_dim)
                .zip(act.chunks_exact(self.act_dim))
            {
                cache.g_in.extend_from_slice(o);
                cache.g_in.extend_from_slice(a);
            }
        }
    }

    /// Forward pass: the logits `f(s, a, s') − log π(a|s)` (`[B]`, also in
    /// [`AirlCache::logits`]) of `batch`; the cache keeps what
    /// [`AirlDiscriminator::backward`] needs.
    pub fn forward<'c>(
        &self,
        batch: &AirlBatch<'_>,
        cache: &'c mut AirlCache,
    ) -> Result<&'c [f32], RewardError> {
        self.check_batch(batch)?;
        let b = batch.len();
        if b == 0 {
            return Err(RewardError::Batch("AIRL forward on zero rows".into()));
        }
        cache.ran = false;
        cache.batch = b;
        self.fill_g_input(batch.obs, batch.act, cache);
        cache.h_in.clear();
        cache.h_in.extend_from_slice(batch.obs);
        cache.h_in.extend_from_slice(batch.next_obs);
        cache.bootstrap.clear();
        cache
            .bootstrap
            .extend(batch.done.iter().map(|&d| if d { 0.0 } else { self.gamma }));
        let g = self.g.forward(&cache.g_in, b, &mut cache.g);
        let h = self.h.forward(&cache.h_in, 2 * b, &mut cache.h);
        let (h_s, h_next) = h.split_at(b);
        cache.logits.clear();
        cache.logits.extend(
            g.iter()
                .zip(h_s)
                .zip(h_next)
                .zip(&cache.bootstrap)
                .zip(batch.log_pi)
                .map(|((((&g, &hs), &hn), &k), &lp)| g + k * hn - hs - lp),
        );
        cache.ran = true;
        Ok(&cache.logits)
    }

    /// Backward pass for the batch of the last [`AirlDiscriminator::forward`] (same
    /// cache): `d_logits` is dL/dlogit (`[B]`); the gradients of `g` and `h` are
    /// **added** to `grads` (flat layout `[g | h]`, `n_params`). `log π` is an input,
    /// not a parameter: no gradient flows to the policy.
    pub fn backward(
        &self,
        cache: &mut AirlCache,
        d_logits: &[f32],
        grads: &mut [f32],
    ) -> Result<(), RewardError> {
        if !cache.ran {
            return Err(RewardError::Shape(
                "AirlDiscriminator::backward needs a forward pass first".into(),
            ));
        }
        let b = cache.batch;
        check_len("AIRL d_logits", d_logits.len(), b)?;
        check_len("AIRL grads", grads.len(), self.n_params())?;
        let (g_grads, h_grads) = grads.split_at_mut(self.g.n_params());
        self.g
            .backward(&cache.g_in, &mut cache.g, d_logits, g_grads, None);
        // d logit / d h(s) = −1, d logit / d h(s') = γ (1 − done).
        cache.d_h.clear();
        cache.d_h.extend(d_logits.iter().map(|d| -d));
        cache
            .d_h
            .extend(d_logits.iter().zip(&cache.bootstrap).map(|(d, k)| d * k));
        self.h
            .backward(&cache.h_in, &mut cache.h, &cache.d_h, h_grads, None);
        Ok(())
    }

    /// The GAIL loss (Eq. 2) of the AIRL logits on `batch` with `is_expert` (`[B]`,
    /// both classes present) and its gradient (kept in [`AirlCache::grads`]), without
    /// stepping. `D` in the returned stats is `D_AIRL = σ(logit)`.
    pub fn gradients(
        &self,
        batch: &AirlBatch<'_>,
        is_expert: &[bool],
        cache: &mut AirlCache,
    ) -> Result<GailBce, RewardError> {
        check_len("AIRL is_expert", is_expert.len(), batch.len())?;
        self.forward(batch, cache)?;
        let mut d_logits = std::mem::take(&mut cache.d_logits);
        d_logits.resize(batch.len(), 0.0);
        let stats = gail_bce(&cache.logits, is_expert, &mut d_logits);
        let mut grads = std::mem::take(&mut cache.grads);
        grads.clear();
        grads.resize(self.n_params(), 0.0);
        let back = match stats {
            Ok(_) => self.backward(cache, &d_logits, &mut grads),
            Err(_) => Ok(()),
        };
        cache.d_logits = d_logits;
        cache.grads = grads;
        back?;
        stats
    }

    /// One discriminator update: [`AirlDiscriminator::gradients`], then one step of
    /// `opt` (from [`AirlDiscriminator::optimizer`]). Returns the stats measured
    /// before the step.
    pub fn update(
        &mut self,
        opt: &mut DiscriminatorOptimizer,
        batch: &AirlBatch<'_>,
        is_expert: &[bool],
        cache: &mut AirlCache,
    ) -> Result<GailBce, RewardError> {
        let stats = self.gradients(batch, is_expert, cache)?;
        let grads = std::mem::take(&mut cache.grads);
        let stepped = opt.step_parts(self.param_parts_mut(), &grads);
        cache.grads = grads;
        stepped?;
        Ok(stats)
    }

    /// The reward the policy is trained on while AIRL learns (`[B]` into `out`):
    /// `log D − log(1 − D)` = the logit `f(s, a, s') − log π(a|s)`, i.e. `f` plus the
    /// policy's entropy bonus. Evaluated tile by tile.
    pub fn policy_rewards(
        &self,
        batch: &AirlBatch<'_>,
        out: &mut [f32],
        cache: &mut AirlCache,
    ) -> Result<(), RewardError> {
        self.check_batch(batch)?;
        check_len("AIRL policy rewards", out.len(), batch.len())?;
        let (od, ad) = (self.obs_dim, self.act_dim);
        for (t, o) in out.chunks_mut(TILE_ROWS).enumerate() {
            let tile = batch.rows(t * TILE_ROWS, o.len(), od, ad);
            o.copy_from_slice(self.forward(&tile, cache)?);
        }
        // The caches now hold the last tile only: not a pass to back-propagate.
        cache.ran = false;
        Ok(())
    }

    /// The transfer reward `g(s)` or `g(s, a)` of `rows` rows (`obs` `[rows, obs_dim]`,
    /// `act` `[rows, act_dim]`, ignored under AIRL-SO) into `out` (`[rows]`).
    pub fn transfer_rewards(
        &self,
        obs: &[f32],
        act: &[f32],
        rows: usize,
        out: &mut [f32],
        cache: &mut AirlCache,
    ) -> Result<(), RewardError> {
        let (od, ad) = (self.obs_dim, self.act_dim);
        check_len("AIRL obs", obs.len(), rows * od)?;
        check_len("AIRL act", act.len(), rows * ad)?;
        check_len("AIRL transfer rewards", out.len(), rows)?;
        cache.ran = false;
        for (t, o) in out.chunks_mut(TILE_ROWS).enumerate() {
            let (r0, n) = (t * TILE_ROWS, o.len());
            self.fill_g_input(
                &obs[r0 * od..(r0 + n) * od],
                &act[r0 * ad..(r0 + n) * ad],
                cache,
            );
            o.copy_from_slice(self.g.forward(&cache.g_in, n, &mut cache.g));
        }
        Ok(())
    }

    /// The potential `h(s)` of `rows` states (`obs` `[rows, obs_dim]`) into `out`
    /// (`[rows]`), for diagnostics (at AIRL's optimum `h = V* + const`).
    pub fn potentials(
        &self,
        obs: &[f32],
        rows: usize,
        out: &mut [f32],
        cache: &mut AirlCache,
    ) -> Result<(), RewardError> {
        let od = self.obs_dim;
        check_len("AIRL obs", obs.len(), rows * od)?;
        check_len("AIRL potentials", out.len(), rows)?;
        cache.ran = false;
        for (t, o) in out.chunks_mut(TILE_ROWS).enumerate() {
            let (r0, n) = (t * TILE_ROWS, o.len());
            o.copy_from_slice(
                self.h
                    .forward(&obs[r0 * od..(r0 + n) * od], n, &mut cache.h),
            );
        }
        Ok(())
    }

    /// `g` as a plain [`Discriminator`] whose logit is the transfer reward: reads
    /// `[s | a]` (AIRL-SA) or, state-only, `s` (AIRL-SO, actions ignored).
    pub fn export_discriminator(&self) -> Result<Discriminator, RewardError> {
        if self.state_only {
            Discriminator::state_only_from_net(self.obs_dim, self.act_dim, self.g.clone())
        } else {
            Discriminator::from_nets(self.obs_dim, self.act_dim, self.g.clone(), None)
        }
    }

    /// A frozen ensemble member of `g` (see [`AirlDiscriminator::export_discriminator`]):
    /// an [`crate::Ensemble`] of such members with [`crate::RewardForm::MeanLogit`]
    /// returns the mean `g`, AIRL's transfer reward. `d_expert` / `d_learner` are
    /// recorded as given (probabilities, e.g. the mean `D_AIRL` of the last update's
    /// [`GailBce`]); `MeanLogit` does not use them.
    pub fn export_member(
        &self,
        d_expert: f32,
        d_learner: f32,
        iteration: u32,
    ) -> Result<Member, RewardError> {
        Member::new(self.export_discriminator()?, d_expert, d_learner, iteration)
    }
}

impl crate::params::ParamVector for AirlDiscriminator {
    /// The parameter vectors in flat-layout order: `g`, then `h`.
    fn param_parts(&self) -> Vec<&[f32]> {
        vec![self.g.params(), self.h.params()]
    }
    /// The parameter vectors, mutable, in flat-layout order.
    fn param_parts_mut(&mut self) -> Vec<&mut [f32]> {
        vec![self.g.params_mut(), self.h.params_mut()]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Ensemble, RewardForm};
    use darl_nn::RunningNorm;
    use darl_nn::grad_check::assert_gradient;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    fn rand_vec(n: usize, rng: &mut ChaCha8Rng) -> Vec<f32> {
        (0..n).map(|_| rng.random_range(-1.0..1.0)).collect()
    }

    fn small(state_only: bool, gamma: f32) -> AirlConfig {
        AirlConfig {
            state_only,
            gamma,
            g_hidden: vec![6, 5],
            h_hidden: vec![7],
        }
    }

    struct Data {
        obs: Vec<f32>,
        act: Vec<f32>,
        next: Vec<f32>,
        done: Vec<bool>,
        log_pi: Vec<f32>,
    }

    impl Data {
        fn random(b: usize, od: usize, ad: usize, rng: &mut ChaCha8Rng) -> Self {
            Self {
                obs: rand_vec(b * od, rng),
                act: rand_vec(b * ad, rng),
                next: rand_vec(b * od, rng),
                done: (0..b).map(|i| i % 3 == 1).collect(),
                log_pi: (0..b).map(|_| rng.random_range(-2.0..0.0)).collect(),
            }
        }

        fn batch(&self) -> AirlBatch<'_> {
            AirlBatch {
                obs: &self.obs,
                act: &self.act,
                next_obs: &self.next,
                done: &self.done,
                log_pi: &self.log_pi,
            }
        }
    }

    #[test]
    fn gradients_of_g_and_h_match_finite_differences() {
        for state_only in [true, false] {
            let mut rng = ChaCha8Rng::seed_from_u64(5);
            let (od, ad, b) = (4, 2, 9);
            let mut d = AirlDiscriminator::from_config(od, ad, &small(state_only, 0.9), &mut rng)
                .expect("valid");
            let data = Data::random(b, od, ad, &mut rng);
            let is_e = [true, false, true, false, false, true, true, false, false];
            let mut c = AirlCache::default();
            d.gradients(&data.batch(), &is_e, &mut c)
                .expect("both classes");
            let grads = c.grads().to_vec();
            let mut flat = d.params_flat();
            let what = format!("state_only {state_only} param");
            assert_gradient(&what, &mut flat, &grads, 1e-3, 3e-3, |p| {
                d.set_params_flat(p).expect("len");
                d.gradients(&data.batch(), &is_e, &mut AirlCache::default())
                    .expect("valid")
                    .loss as f64
            });
            // g, then h (in params_flat order).
            let n_g = d.g().n_params();
            let nonzero =
                [0..n_g, n_g..grads.len()].map(|r| grads[r].iter().filter(|&&g| g != 0.0).count());
            assert!(
                nonzero.iter().all(|&n| n > 10),
                "g and h both get gradient: {nonzero:?}"
            );
        }
    }

    #[test]
    fn logit_is_g_plus_shaping_minus_log_pi_and_done_drops_the_next_potential() {
        let mut rng = ChaCha8Rng::seed_from_u64(8);
        let (od, ad, b) = (3, 2, 6);
        let gamma = 0.8;
        let d =
            AirlDiscriminator::from_config(od, ad, &small(false, gamma), &mut rng).expect("valid");
        let data = Data::random(b, od, ad, &mut rng);
        let mut c = AirlCache::default();
        let logits = d.forward(&data.batch(), &mut c).expect("ok").to_vec();
        let (mut g, mut hs, mut hn) = (vec![0.0; b], vec![0.0; b], vec![0.0; b]);
        d.transfer_rewards(&data.obs, &data.act, b, &mut g, &mut c)
            .expect("ok");
        d.potentials(&data.obs, b, &mut hs, &mut c).expect("ok");
        d.potentials(&data.next, b, &mut hn, &mut c).expect("ok");
        for i in 0..b {
            let k = if data.done[i] { 0.0 } else { gamma };
            let want = g[i] + k * hn[i] - hs[i] - data.log_pi[i];
            assert!((logits[i] - want).abs() < 1e-5, "row {i}");
        }
        // Changing s' moves exactly the non-terminal rows.
        let mut other = data;
        other.next = rand_vec(b * od, &mut rng);
        let moved = d.forward(&other.batch(), &mut c).expect("ok").to_vec();
        for i in 0..b {
            assert_eq!(other.done[i], moved[i] == logits[i], "row {i}");
        }
        let mut rewards = vec![0.0; b];
        d.policy_rewards(&other.batch(), &mut rewards, &mut c)
            .expect("ok");
        assert_eq!(rewards, moved, "policy reward = logit");
        assert!(
            d.backward(&mut c, &[0.0; 6], &mut vec![0.0; d.n_params()])
                .is_err()
        );
        // Refused inputs.
        other.log_pi[2] = f32::NEG_INFINITY;
        assert!(matches!(
            d.forward(&other.batch(), &mut c),
            Err(RewardError::Batch(_))
        ));
        other.log_pi.pop();
        assert!(d.forward(&other.batch(), &mut c).is_err());
        assert!(AirlDiscriminator::from_config(od, ad, &small(true, 1.5), &mut rng).is_err());
        let paper = AirlDiscriminator::new(11, 3, false, 0.99, &mut rng).expect("ok");
        assert_eq!(paper.g().sizes(), &[14, 128, 256, 128, 1]);
        assert_eq!(paper.h().sizes(), &[11, 128, 256, 128, 1]);
        let so = AirlDiscriminator::new(11, 3, true, 0.99, &mut rng).expect("ok");
        assert_eq!(so.g().sizes(), &[11, 128, 256, 128, 1]);
    }

    #[test]
    fn exported_member_gives_g_through_the_ensemble_and_survives_a_file() {
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        let (od, ad, n) = (3, 2, 40);
        let obs = rand_vec(n * od, &mut rng);
        let act = rand_vec(n * ad, &mut rng);
        let act2 = rand_vec(n * ad, &mut rng);
        let norm = RunningNorm::from_stats(vec![0.0; od], vec![1.0; od], 1.0);
        for state_only in [true, false] {
            let d = AirlDiscriminator::from_config(od, ad, &small(state_only, 0.99), &mut rng)
                .expect("valid");
            let m = d.export_member(0.6, 0.4, 3).expect("valid");
            assert_eq!(m.discriminator().is_state_only(), state_only);
            let e = Ensemble::new("toy", "airl", norm.clone(), vec![m], RewardForm::MeanLogit)
                .expect("valid");
            let (mut want, mut got, mut got2) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
            d.transfer_rewards(&obs, &act, n, &mut want, &mut AirlCache::default())
                .expect("ok");
            e.rewards(&obs, &act, &mut got).expect("ok");
            e.rewards(&obs, &act2, &mut got2).expect("ok");
            for i in 0..n {
                assert!(
                    (got[i] - want[i]).abs() < 1e-5,
                    "row {i}: {} vs {}",
                    got[i],
                    want[i]
                );
            }
            let same = got.iter().zip(&got2).all(|(a, b)| a == b);
            assert_eq!(same, state_only, "only AIRL-SA's g reads the action");
            let path = std::env::temp_dir().join(format!(
                "darl-reward-{}-airl-{state_only}.ensemble",
                std::process::id()
            ));
            e.save(&path).expect("write");
            let back = Ensemble::load(&path).expect("read");
            std::fs::remove_file(&path).expect("cleanup");
            assert_eq!(back, e);
        }
    }

    /// A chain of `N` states with actions left / stay / right (deterministic, clamped at
    /// the ends), a known state-only reward and discount 0.9.
    struct Chain {
        r: [f32; Self::N],
        /// `[N, 3]` soft-optimal `π_E(a | s)`.
        pi: Vec<f64>,
        /// Soft-optimal `V*(s)`.
        v: Vec<f64>,
    }

    impl Chain {
        const N: usize = 8;
        const A: usize = 3;
        const GAMMA: f32 = 0.9;

        fn next(s: usize, a: usize) -> usize {
            (s + a).saturating_sub(1).min(Self::N - 1)
        }

        /// Soft value iteration: `Q = r(s) + γ V(s')`, `V = log Σ_a exp Q`.
        fn new(r: [f32; Self::N]) -> Self {
            let (n, na, gamma) = (Self::N, Self::A, Self::GAMMA as f64);
            let mut v = vec![0.0f64; n];
            let mut q = vec![0.0f64; n * na];
            for _ in 0..600 {
                for s in 0..n {
                    for a in 0..na {
                        q[s * na + a] = r[s] as f64 + gamma * v[Self::next(s, a)];
                    }
                }
                for s in 0..n {
                    let row = &q[s * na..(s + 1) * na];
                    let m = row.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
                    v[s] = m + row.iter().map(|x| (x - m).exp()).sum::<f64>().ln();
                }
            }
            let pi = (0..n * na).map(|i| (q[i] - v[i / na]).exp()).collect();
            Self { r, pi, v }
        }

        /// Appends one row `(s, a, s')` with one-hot `s`, `a`, `s'`; `a ~ π_E` or uniform.
        fn sample(&self, expert: bool, rng: &mut ChaCha8Rng, data: &mut Data) {
            let s = rng.random_range(0..Self::N);
            let a = if expert {
                let u: f64 = rng.random();
                let row = &self.pi[s * Self::A..(s + 1) * Self::A];
                let mut acc = 0.0;
                row.iter()
                    .position(|p| {
                        acc += p;
                        u < acc
                    })
                    .unwrap_or(Self::A - 1)
            } else {
                rng.random_range(0..Self::A)
            };
            let one_hot = |i: usize, n: usize| (0..n).map(move |k| f32::from(u8::from(k == i)));
            data.obs.extend(one_hot(s, Self::N));
            data.act.extend(one_hot(a, Self::A));
            data.next.extend(one_hot(Self::next(s, a), Self::N));
            data.done.push(false);
            // The learner's (uniform) policy, evaluated on expert and learner rows alike.
            data.log_pi.push(-(Self::A as f32).ln());
        }
    }

    fn pearson(x: &[f64], y: &[f64]) -> f64 {
        let n = x.len() as f64;
        let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
        let cov: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
        let vx: f64 = x.iter().map(|a| (a - mx).powi(2)).sum();
        let vy: f64 = y.iter().map(|b| (b - my).powi(2)).sum();
        cov / (vx * vy).sqrt()
    }

    /// AIRL-SO on [`Chain`]. Expert rows: `s ~ U`, `a ~ π_E(·|s)` (soft-optimal for the
    /// known `r`); learner rows: `s ~ U`, `a ~ U`, with `log π = −ln 3`. Both classes
    /// share the state distribution, so the GAIL-loss optimum is
    /// `logit = log π_E(a|s) − log π(a|s)`, i.e. `f(s, s') = log π_E(a|s) =
    /// r(s) + γ V*(s') − V*(s)` (deterministic dynamics); with the `stay` action every
    /// `(s, s)` pair is observed, which pins the decomposition `g + γ h(s') − h(s)` to
    /// `g = r + (1 − γ) k`, `h = V* + k` for one constant `k`. So `g` must match `r` up
    /// to an additive constant (slope 1, no rescaling) — that is what is asserted,
    /// together with the correlation of `h` and `V*`.
    #[test]
    fn airl_so_recovers_a_state_only_reward_on_a_chain() {
        let chain = Chain::new([0.0, 0.4, -0.6, 0.2, 0.9, 1.2, -0.3, 0.5]);
        let (n, na) = (Chain::N, Chain::A);
        let mut rng = ChaCha8Rng::seed_from_u64(21);
        let cfg = AirlConfig {
            state_only: true,
            gamma: Chain::GAMMA,
            g_hidden: vec![32, 32],
            h_hidden: vec![32, 32],
        };
        let mut d = AirlDiscriminator::from_config(n, na, &cfg, &mut rng).expect("valid");
        let mut opt = d.optimizer(2e-3);
        let mut cache = AirlCache::default();
        let half = 128;
        let is_expert: Vec<bool> = (0..2 * half).map(|i| i < half).collect();
        let mut last = None;
        const STEPS: usize = 1500;
        for _ in 0..STEPS {
            let mut data = Data {
                obs: vec![],
                act: vec![],
                next: vec![],
                done: vec![],
                log_pi: vec![],
            };
            for i in 0..2 * half {
                chain.sample(i < half, &mut rng, &mut data);
            }
            last = Some(
                d.update(&mut opt, &data.batch(), &is_expert, &mut cache)
                    .expect("valid"),
            );
        }
        let last = last.expect("trained");
        // g and h of every state.
        let obs: Vec<f32> = (0..n * n)
            .map(|i| f32::from(u8::from(i / n == i % n)))
            .collect();
        let (mut g, mut h) = (vec![0.0; n], vec![0.0; n]);
        d.transfer_rewards(&obs, &vec![0.0; n * na], n, &mut g, &mut cache)
            .expect("ok");
        d.potentials(&obs, n, &mut h, &mut cache).expect("ok");
        let g: Vec<f64> = g.iter().map(|&x| x as f64).collect();
        let h: Vec<f64> = h.iter().map(|&x| x as f64).collect();
        let r: Vec<f64> = chain.r.iter().map(|&x| x as f64).collect();
        let mean = |x: &[f64]| x.iter().sum::<f64>() / x.len() as f64;
        let offset = mean(&g) - mean(&r);
        let rms = (g
            .iter()
            .zip(&r)
            .map(|(g, r)| (g - offset - r).powi(2))
            .sum::<f64>()
            / n as f64)
            .sqrt();
        let std_r = (r.iter().map(|x| (x - mean(&r)).powi(2)).sum::<f64>() / n as f64).sqrt();
        let (corr_g, corr_h) = (pearson(&g, &r), pearson(&h, &chain.v));
        eprintln!(
            "AIRL-SO chain: corr(g, r) {corr_g:.4}, rms(g − k − r) {rms:.4} (std r {std_r:.3}), \
             corr(h, V*) {corr_h:.4}; last D_E {:.3} D_π {:.3}\n g {g:.3?}\n r {r:.3?}",
            last.d_expert, last.d_learner
        );
        assert!(corr_g > 0.97, "corr(g, r) = {corr_g}");
        assert!(rms < 0.15 * std_r, "rms {rms} vs std(r) {std_r}");
        assert!(corr_h > 0.9, "corr(h, V*) = {corr_h}");
    }
}
