//! The discriminator `D(E(s, a))`: optional state/action encoders and a logit head.

use crate::RewardError;
use crate::error::check_len;
use crate::loss::{sigmoid, training_reward};
use crate::params::ParamVector;
use darl_nn::{Activation, Mlp, MlpCache};
use rand::Rng;
use serde::{Deserialize, Serialize};

/// Rows per forward pass when a helper walks a large data set, so the layer outputs
/// of one tile stay in cache. (A row's reward does not depend on the tile it lands
/// in: `darl_nn::matmul` sums each row in one fixed order.)
pub const TILE_ROWS: usize = 1024;

/// One encoder: hidden widths (ReLU after each) and the embedding width (Tanh output).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EncoderConfig {
    /// Hidden layer widths.
    pub hidden: Vec<usize>,
    /// Embedding width.
    pub out: usize,
}

/// The two encoders of DARL (the paper keeps state and action apart so that no single
/// encoder can mix them into a next-state predictor).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EncodersConfig {
    /// `E_s`.
    pub state: EncoderConfig,
    /// `E_a`.
    pub action: EncoderConfig,
}

/// Shape of a [`Discriminator`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DiscriminatorConfig {
    /// Encoders `E_s`, `E_a` (DARL) or none: the head then reads `[s | a]` directly
    /// (GAIL, GAIL-B, GAIL-DAC, GAIL-E).
    pub encoders: Option<EncodersConfig>,
    /// Hidden widths of the head `D(z)` (ReLU after each; the output is one linear
    /// logit, the sigmoid of the paper's tables is applied by the loss).
    pub head_hidden: Vec<usize>,
    /// A state-only plain head: `z = s` (`[B, obs_dim]`), the action is accepted and
    /// ignored (AIRL-SO's exported `g(s)`). Only without encoders.
    #[serde(default)]
    pub state_only: bool,
}

impl DiscriminatorConfig {
    /// The paper's DARL shape (table "Particular hyper-parameters for DARL"):
    /// `E_s` [128, 128] → 32, `E_a` [128, 128] → 8 (ReLU, ReLU, Tanh), `D(z)` [128, 128] → 1.
    pub fn darl() -> Self {
        Self {
            encoders: Some(EncodersConfig {
                state: EncoderConfig {
                    hidden: vec![128, 128],
                    out: 32,
                },
                action: EncoderConfig {
                    hidden: vec![128, 128],
                    out: 8,
                },
            }),
            head_hidden: vec![128, 128],
            state_only: false,
        }
    }

    /// The GAIL-family shape without encoders (table "Particular hyper-parameters for
    /// GAIL"): `D(s, a)` [128, 128, 128] → 1 (ReLU ×3, then the logit).
    pub fn gail() -> Self {
        Self::plain(&[128, 128, 128])
    }

    /// A plain `D(s, a)` with the given hidden widths.
    pub fn plain(hidden: &[usize]) -> Self {
        Self {
            encoders: None,
            head_hidden: hidden.to_vec(),
            state_only: false,
        }
    }

    /// A plain state-only `D(s)` with the given hidden widths (the action is ignored).
    pub fn state_only(hidden: &[usize]) -> Self {
        Self {
            state_only: true,
            ..Self::plain(hidden)
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Encoders {
    state: Mlp,
    action: Mlp,
}

/// A discriminator: `logit = D(z)`, `z = [E_s(s) | E_a(a)]` (`[B, z_s + z_a]`), or
/// `z = [s | a]` without encoders, or `z = s` for the state-only plain variant (which
/// still takes, checks and ignores `[B, act_dim]` actions, so ensembles treat every
/// member alike).
///
/// Observations are expected normalized (the [`crate::Ensemble`] stores the normalizer
/// and applies it; the learner must apply the same one while training).
///
/// Flat parameter and gradient layout, used by [`Discriminator::backward`],
/// [`crate::DiscriminatorOptimizer`] and the `*_flat` accessors:
/// `[head | state encoder | action encoder]`, each part in [`Mlp`]'s layer order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Discriminator {
    obs_dim: usize,
    act_dim: usize,
    encoders: Option<Encoders>,
    head: Mlp,
    /// `z = s` (plain variant only).
    #[serde(default)]
    state_only: bool,
}

/// Reusable scratch of a [`Discriminator`]'s forward and backward passes.
#[derive(Debug, Default, Clone)]
pub struct DiscriminatorCache {
    state: MlpCache,
    action: MlpCache,
    head: MlpCache,
    /// `[B, z_dim]` head input.
    z: Vec<f32>,
    /// `[B]` head output.
    logits: Vec<f32>,
    /// `[B, z_dim]` dL/dz.
    gz: Vec<f32>,
    /// `[B, z_s]`, `[B, z_a]`: dL/dz split per encoder.
    gzs: Vec<f32>,
    gza: Vec<f32>,
    batch: usize,
    /// Whether the last pass ran the head (backward needs it).
    head_ran: bool,
}

impl DiscriminatorCache {
    /// Logits `[B]` of the last [`Discriminator::forward`].
    pub fn logits(&self) -> &[f32] {
        &self.logits
    }

    /// Embeddings `z` (`[B, z_dim]`) of the last forward or encode.
    pub fn z(&self) -> &[f32] {
        &self.z
    }

    /// Rows of the last pass.
    pub fn batch(&self) -> usize {
        self.batch
    }
}

/// Checks a (possibly deserialized) network ([`Mlp::check`]), naming it in the error.
pub(crate) fn check_mlp(
    what: &str,
    net: &Mlp,
    input: usize,
    output: usize,
) -> Result<(), RewardError> {
    net.check(input, output)
        .map_err(|e| RewardError::Config(format!("{what}: {e}")))
}

impl Discriminator {
    /// A freshly initialized discriminator for `obs_dim`-wide states and `act_dim`-wide
    /// actions (PyTorch-default uniform initialization).
    pub fn new(
        obs_dim: usize,
        act_dim: usize,
        config: &DiscriminatorConfig,
        rng: &mut impl Rng,
    ) -> Result<Self, RewardError> {
        if obs_dim == 0 || act_dim == 0 {
            return Err(RewardError::Config(format!(
                "obs_dim {obs_dim} and act_dim {act_dim} must be positive"
            )));
        }
        if config.state_only && config.encoders.is_some() {
            return Err(RewardError::Config(
                "a state-only discriminator has no encoders".into(),
            ));
        }
        let encoders = match &config.encoders {
            None => None,
            Some(c) => {
                let enc = |input: usize, e: &EncoderConfig, rng: &mut _| {
                    Mlp::new(
                        input,
                        &e.hidden,
                        e.out,
                        &Activation::relu_then(e.hidden.len(), Activation::Tanh),
                        1.0,
                        rng,
                    )
                };
                let state = enc(obs_dim, &c.state, rng)?;
                let action = enc(act_dim, &c.action, rng)?;
                Some(Encoders { state, action })
            }
        };
        let plain_width = obs_dim + if config.state_only { 0 } else { act_dim };
        let z_dim = encoders.as_ref().map_or(plain_width, |e| {
            e.state.output_dim() + e.action.output_dim()
        });
        let head = Mlp::new(
            z_dim,
            &config.head_hidden,
            1,
            &Activation::relu_then(config.head_hidden.len(), Activation::Linear),
            1.0,
            rng,
        )?;
        Ok(Self {
            obs_dim,
            act_dim,
            encoders,
            head,
            state_only: config.state_only,
        })
    }

    /// A discriminator from existing networks (e.g. the learner's VAIL or AIRL `g`
    /// nets): `head` maps `z` to one logit; `encoders` is `(E_s, E_a)` or none.
    pub fn from_nets(
        obs_dim: usize,
        act_dim: usize,
        head: Mlp,
        encoders: Option<(Mlp, Mlp)>,
    ) -> Result<Self, RewardError> {
        let d = Self {
            obs_dim,
            act_dim,
            encoders: encoders.map(|(state, action)| Encoders { state, action }),
            head,
            state_only: false,
        };
        d.validate()?;
        Ok(d)
    }

    /// A state-only plain discriminator from an existing network (e.g. AIRL-SO's
    /// `g(s)`): `head` maps `[B, obs_dim]` states to one logit; actions
    /// (`[B, act_dim]`) are accepted and ignored.
    pub fn state_only_from_net(
        obs_dim: usize,
        act_dim: usize,
        head: Mlp,
    ) -> Result<Self, RewardError> {
        let d = Self {
            obs_dim,
            act_dim,
            encoders: None,
            head,
            state_only: true,
        };
        d.validate()?;
        Ok(d)
    }

    /// Checks every network's shape against the declared widths (used on files).
    pub fn validate(&self) -> Result<(), RewardError> {
        if self.obs_dim == 0 || self.act_dim == 0 {
            return Err(RewardError::Config("zero obs or act width".into()));
        }
        if self.state_only && self.encoders.is_some() {
            return Err(RewardError::Config(
                "a state-only discriminator has no encoders".into(),
            ));
        }
        if let Some(e) = &self.encoders {
            check_mlp(
                "state encoder",
                &e.state,
                self.obs_dim,
                e.state.output_dim(),
            )?;
            check_mlp(
                "action encoder",
                &e.action,
                self.act_dim,
                e.action.output_dim(),
            )?;
        }
        check_mlp("discriminator head", &self.head, self.z_dim(), 1)
    }

    /// State width.
    pub fn obs_dim(&self) -> usize {
        self.obs_dim
    }

    /// Action width.
    pub fn act_dim(&self) -> usize {
        self.act_dim
    }

    /// Width of `z`, the head's input: `z_s + z_a`, or `obs_dim + act_dim` without
    /// encoders, or `obs_dim` for the state-only variant.
    pub fn z_dim(&self) -> usize {
        match &self.encoders {
            Some(e) => e.state.output_dim() + e.action.output_dim(),
            None if self.state_only => self.obs_dim,
            None => self.obs_dim + self.act_dim,
        }
    }

    /// Whether the head reads the state only (`z = s`, actions ignored).
    pub fn is_state_only(&self) -> bool {
        self.state_only
    }

    /// Whether `z` comes from learned encoders (only then can the MI penalty act).
    pub fn has_encoders(&self) -> bool {
        self.encoders.is_some()
    }

    /// The head `D(z)` (logit output).
    pub fn head(&self) -> &Mlp {
        &self.head
    }

    /// `E_s`, if any.
    pub fn state_encoder(&self) -> Option<&Mlp> {
        self.encoders.as_ref().map(|e| &e.state)
    }

    /// `E_a`, if any.
    pub fn action_encoder(&self) -> Option<&Mlp> {
        self.encoders.as_ref().map(|e| &e.action)
    }

    /// Parameter count of all nets.
    pub fn n_params(&self) -> usize {
        self.param_parts().iter().map(|p| p.len()).sum()
    }

    fn check_inputs(&self, obs: &[f32], act: &[f32], batch: usize) -> Result<(), RewardError> {
        check_len("discriminator obs", obs.len(), batch * self.obs_dim)?;
        check_len("discriminator act", act.len(), batch * self.act_dim)
    }

    /// Computes `z` (`[B, z_dim]`) of `obs` (`[B, obs_dim]`, normalized) and `act`
    /// (`[B, act_dim]`) into `cache` and returns it; the head does not run.
    pub fn encode<'c>(
        &self,
        obs: &[f32],
        act: &[f32],
        batch: usize,
        cache: &'c mut DiscriminatorCache,
    ) -> Result<&'c [f32], RewardError> {
        self.check_inputs(obs, act, batch)?;
        let zd = self.z_dim();
        cache.z.resize(batch * zd, 0.0);
        cache.batch = batch;
        cache.head_ran = false;
        match &self.encoders {
            Some(e) => {
                let (zs, za) = (e.state.output_dim(), e.action.output_dim());
                let s = e.state.forward(obs, batch, &mut cache.state);
                for (zr, sr) in cache.z.chunks_exact_mut(zd).zip(s.chunks_exact(zs)) {
                    zr[..zs].copy_from_slice(sr);
                }
                let a = e.action.forward(act, batch, &mut cache.action);
                for (zr, ar) in cache.z.chunks_exact_mut(zd).zip(a.chunks_exact(za)) {
                    zr[zs..].copy_from_slice(ar);
                }
            }
            None if self.state_only => cache.z.copy_from_slice(obs),
            None => {
                let (od, ad) = (self.obs_dim, self.act_dim);
                for ((zr, o), a) in cache
                    .z
                    .chunks_exact_mut(zd)
                    .zip(obs.chunks_exact(od))
                    .zip(act.chunks_exact(ad))
                {
                    zr[..od].copy_from_slice(o);
                    zr[od..].copy_from_slice(a);
                }
            }
        }
        Ok(&cache.z)
    }

    /// Forward pass: logits (`[B]`, [`DiscriminatorCache::logits`]) and `z`
    /// (`[B, z_dim]`, [`DiscriminatorCache::z`]) of `obs` (`[B, obs_dim]`, normalized)
    /// and `act` (`[B, act_dim]`).
    pub fn forward(
        &self,
        obs: &[f32],
        act: &[f32],
        batch: usize,
        cache: &mut DiscriminatorCache,
    ) -> Result<(), RewardError> {
        self.encode(obs, act, batch, cache)?;
        let out = self.head.forward(&cache.z, batch, &mut cache.head);
        cache.logits.clear();
        cache.logits.extend_from_slice(out);
        cache.head_ran = true;
        Ok(())
    }

    /// Backward pass for the batch of the last [`Discriminator::forward`] (same `obs`,
    /// `act`, same cache): `d_logits` is dL/dlogit (`[B]`), `d_z` an optional extra
    /// dL/dz (`[B, z_dim]`, e.g. the MI penalty's gradient). Parameter gradients of all
    /// nets are **added** to `grads` (flat layout, `n_params`).
    pub fn backward(
        &self,
        obs: &[f32],
        act: &[f32],
        cache: &mut DiscriminatorCache,
        d_logits: &[f32],
        d_z: Option<&[f32]>,
        grads: &mut [f32],
    ) -> Result<(), RewardError> {
        let batch = cache.batch;
        if !cache.head_ran {
            return Err(RewardError::Shape(
                "Discriminator::backward needs a forward pass first".into(),
            ));
        }
        self.check_inputs(obs, act, batch)?;
        check_len("discriminator d_logits", d_logits.len(), batch)?;
        check_len("discriminator grads", grads.len(), self.n_params())?;
        let zd = self.z_dim();
        if let Some(dz) = d_z {
            check_len("discriminator d_z", dz.len(), batch * zd)?;
        }
        let (g_head, g_rest) = grads.split_at_mut(self.head.n_params());
        let Some(e) = &self.encoders else {
            // z = [s | a] has no parameters upstream: dL/dz stops here.
            self.head
                .backward(&cache.z, &mut cache.head, d_logits, g_head, None);
            return Ok(());
        };
        cache.gz.resize(batch * zd, 0.0);
        self.head.backward(
            &cache.z,
            &mut cache.head,
            d_logits,
            g_head,
            Some(&mut cache.gz),
        );
        if let Some(dz) = d_z {
            cache.gz.iter_mut().zip(dz).for_each(|(g, d)| *g += d);
        }
        let (zs, za) = (e.state.output_dim(), e.action.output_dim());
        cache.gzs.resize(batch * zs, 0.0);
        cache.gza.resize(batch * za, 0.0);
        for ((g, s), a) in cache
            .gz
            .chunks_exact(zd)
            .zip(cache.gzs.chunks_exact_mut(zs))
            .zip(cache.gza.chunks_exact_mut(za))
        {
            s.copy_from_slice(&g[..zs]);
            a.copy_from_slice(&g[zs..]);
        }
        let (g_state, g_action) = g_rest.split_at_mut(e.state.n_params());
        e.state
            .backward(obs, &mut cache.state, &cache.gzs, g_state, None);
        e.action
            .backward(act, &mut cache.action, &cache.gza, g_action, None);
        Ok(())
    }

    /// Writes `f(logit)` of every row into `out` (`[B]`), tile by tile.
    fn map_logits(
        &self,
        obs: &[f32],
        act: &[f32],
        rows: usize,
        out: &mut [f32],
        cache: &mut DiscriminatorCache,
        f: impl Fn(f32) -> f32,
    ) -> Result<(), RewardError> {
        self.check_inputs(obs, act, rows)?;
        check_len("discriminator out", out.len(), rows)?;
        let (od, ad) = (self.obs_dim, self.act_dim);
        for (t, o) in out.chunks_mut(TILE_ROWS).enumerate() {
            let (r0, n) = (t * TILE_ROWS, o.len());
            self.forward(
                &obs[r0 * od..(r0 + n) * od],
                &act[r0 * ad..(r0 + n) * ad],
                n,
                cache,
            )?;
            o.iter_mut()
                .zip(&cache.logits)
                .for_each(|(v, &l)| *v = f(l));
        }
        Ok(())
    }

    /// `D = σ(logit)` of every row (`[B]`).
    pub fn probabilities(
        &self,
        obs: &[f32],
        act: &[f32],
        rows: usize,
        out: &mut [f32],
        cache: &mut DiscriminatorCache,
    ) -> Result<(), RewardError> {
        self.map_logits(obs, act, rows, out, cache, sigmoid)
    }

    /// The training reward `r̂ = −log(1 − D)` of every row (`[B]`), as Algorithm 2 uses
    /// while the reward is learned.
    pub fn training_rewards(
        &self,
        obs: &[f32],
        act: &[f32],
        rows: usize,
        out: &mut [f32],
        cache: &mut DiscriminatorCache,
    ) -> Result<(), RewardError> {
        self.map_logits(obs, act, rows, out, cache, training_reward)
    }

    /// The logit of every row (`[B]`).
    pub fn logits_into(
        &self,
        obs: &[f32],
        act: &[f32],
        rows: usize,
        out: &mut [f32],
        cache: &mut DiscriminatorCache,
    ) -> Result<(), RewardError> {
        self.map_logits(obs, act, rows, out, cache, |l| l)
    }

    /// Mean `D` over `rows` rows (the `D_expert_i` / `D_learner_i` of a snapshot).
    pub fn mean_probability(
        &self,
        obs: &[f32],
        act: &[f32],
        rows: usize,
        cache: &mut DiscriminatorCache,
    ) -> Result<f32, RewardError> {
        if rows == 0 {
            return Err(RewardError::Batch("mean D over zero rows".into()));
        }
        let mut d = vec![0.0; rows];
        self.probabilities(obs, act, rows, &mut d, cache)?;
        Ok((d.iter().map(|&v| v as f64).sum::<f64>() / rows as f64) as f32)
    }
}

impl crate::params::ParamVector for Discriminator {
    /// The parameter vectors in flat-layout order: head, then the encoders if any.
    fn param_parts(&self) -> Vec<&[f32]> {
        let mut v = vec![self.head.params()];
        if let Some(e) = &self.encoders {
            v.push(e.state.params());
            v.push(e.action.params());
        }
        v
    }
    /// The parameter vectors, mutable, in flat-layout order (for optimizers).
    fn param_parts_mut(&mut self) -> Vec<&mut [f32]> {
        let mut v = vec![self.head.params_mut()];
        if let Some(e) = &mut self.encoders {
            v.push(e.state.params_mut());
            v.push(e.action.params_mut());
        }
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::loss::gail_bce;
    use darl_nn::grad_check::assert_gradient;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    fn small() -> DiscriminatorConfig {
        DiscriminatorConfig {
            encoders: Some(EncodersConfig {
                state: EncoderConfig {
                    hidden: vec![6, 5],
                    out: 4,
                },
                action: EncoderConfig {
                    hidden: vec![5],
                    out: 3,
                },
            }),
            head_hidden: vec![7, 6],
            state_only: false,
        }
    }

    fn rand_vec(n: usize, rng: &mut ChaCha8Rng) -> Vec<f32> {
        (0..n).map(|_| rng.random_range(-1.0..1.0)).collect()
    }

    /// BCE + Σ z ⊙ r (r fixed), so the extra dL/dz is r.
    fn total_loss(d: &Discriminator, obs: &[f32], act: &[f32], is_e: &[bool], r: &[f32]) -> f64 {
        let mut c = DiscriminatorCache::default();
        d.forward(obs, act, is_e.len(), &mut c).expect("shapes");
        let mut g = vec![0.0; is_e.len()];
        let bce = gail_bce(c.logits(), is_e, &mut g)
            .expect("both classes")
            .loss as f64;
        bce + c
            .z()
            .iter()
            .zip(r)
            .map(|(z, r)| *z as f64 * *r as f64)
            .sum::<f64>()
    }

    #[test]
    fn bce_through_encoders_matches_finite_differences() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let (od, ad, b) = (5, 2, 6);
        let mut d = Discriminator::new(od, ad, &small(), &mut rng).expect("valid");
        let obs = rand_vec(b * od, &mut rng);
        let act = rand_vec(b * ad, &mut rng);
        let is_e = [true, false, true, false, false, true];
        let r = rand_vec(b * d.z_dim(), &mut rng);
        let mut c = DiscriminatorCache::default();
        d.forward(&obs, &act, b, &mut c).expect("shapes");
        let mut gl = vec![0.0; b];
        gail_bce(c.logits(), &is_e, &mut gl).expect("both classes");
        let mut grads = vec![0.0; d.n_params()];
        d.backward(&obs, &act, &mut c, &gl, Some(&r), &mut grads)
            .expect("shapes");
        let mut flat = d.params_flat();
        assert_gradient("param", &mut flat, &grads, 1e-3, 3e-3, |p| {
            d.set_params_flat(p).expect("len");
            total_loss(&d, &obs, &act, &is_e, &r)
        });
        d.set_params_flat(&flat).expect("len");
        // Head, E_s, E_a (in params_flat order) each got gradient.
        let (head, e_s) = (
            d.head().n_params(),
            d.state_encoder().expect("enc").n_params(),
        );
        let checked = [0..head, head..head + e_s, head + e_s..grads.len()]
            .map(|r| grads[r].iter().filter(|&&g| g != 0.0).count());
        assert!(
            checked.iter().all(|&n| n > 10),
            "every net got gradient: {checked:?}"
        );
    }

    #[test]
    fn plain_variant_reads_state_and_action_and_validates() {
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        let d = Discriminator::new(3, 2, &DiscriminatorConfig::gail(), &mut rng).expect("ok");
        assert!(!d.has_encoders());
        assert_eq!(d.z_dim(), 5);
        assert_eq!(d.head().sizes(), &[5, 128, 128, 128, 1]);
        let mut c = DiscriminatorCache::default();
        d.forward(&[0.1; 6], &[0.2; 4], 2, &mut c).expect("ok");
        assert_eq!(c.logits().len(), 2);
        assert_eq!(&c.z()[..5], &[0.1, 0.1, 0.1, 0.2, 0.2]);
        assert!(d.forward(&[0.1; 5], &[0.2; 4], 2, &mut c).is_err());
        let darl = Discriminator::new(11, 3, &DiscriminatorConfig::darl(), &mut rng).expect("ok");
        assert_eq!(darl.z_dim(), 40);
        assert_eq!(
            darl.state_encoder().expect("enc").sizes(),
            &[11, 128, 128, 32]
        );
        assert_eq!(
            darl.action_encoder().expect("enc").sizes(),
            &[3, 128, 128, 8]
        );
        assert_eq!(darl.head().sizes(), &[40, 128, 128, 1]);
        let wrong_head = Mlp::new(7, &[], 1, &[Activation::Linear], 1.0, &mut rng).expect("ok");
        assert!(Discriminator::from_nets(3, 2, wrong_head, None).is_err());
    }

    #[test]
    fn state_only_variant_reads_the_state_and_ignores_the_action() {
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        let cfg = DiscriminatorConfig::state_only(&[8]);
        let d = Discriminator::new(3, 2, &cfg, &mut rng).expect("ok");
        assert!(d.is_state_only() && !d.has_encoders());
        assert_eq!((d.z_dim(), d.head().sizes()), (3, &[3, 8, 1][..]));
        let obs = rand_vec(4 * 3, &mut rng);
        let (a1, a2) = (rand_vec(4 * 2, &mut rng), rand_vec(4 * 2, &mut rng));
        let mut c = DiscriminatorCache::default();
        d.forward(&obs, &a1, 4, &mut c).expect("ok");
        assert_eq!(c.z(), &obs[..]);
        let first = c.logits().to_vec();
        d.forward(&obs, &a2, 4, &mut c).expect("ok");
        assert_eq!(c.logits(), &first[..]);
        // The action is still checked, so every member of an ensemble reads alike.
        assert!(d.forward(&obs, &a1[..6], 4, &mut c).is_err());
        let mut grads = vec![0.0; d.n_params()];
        d.backward(&obs, &a1, &mut c, &[1.0; 4], None, &mut grads)
            .expect("ok");
        assert!(grads.iter().any(|g| *g != 0.0));
        let with_encoders = DiscriminatorConfig {
            state_only: true,
            ..small()
        };
        assert!(Discriminator::new(3, 2, &with_encoders, &mut rng).is_err());
        let head = d.head().clone();
        assert!(Discriminator::state_only_from_net(3, 2, head.clone()).is_ok());
        assert!(Discriminator::state_only_from_net(4, 2, head.clone()).is_err());
        assert!(
            Discriminator::from_nets(3, 2, head, None).is_err(),
            "needs [s | a]"
        );
    }
}
