//! One DARL discriminator update (Eq. 7): GAIL loss + η · vCLUB, into D and the encoders.

use crate::error::check_len;
use crate::loss::gail_bce;
use crate::{
    Discriminator, DiscriminatorCache, DiscriminatorOptimizer, RewardError, TransitionNet, Vclub,
};
use rand::Rng;

/// One training batch of `B^π ∪ B^E`, rows in any order.
#[derive(Debug, Clone, Copy)]
pub struct DiscriminatorBatch<'a> {
    /// `[B, obs_dim]` normalized states.
    pub obs: &'a [f32],
    /// `[B, act_dim]` actions.
    pub act: &'a [f32],
    /// `[B, obs_dim]` normalized next states; needed only when `η > 0`.
    pub next_obs: Option<&'a [f32]>,
    /// `[B]`: `true` for expert rows (label 1), `false` for learner rows (label 0).
    pub is_expert: &'a [bool],
}

impl DiscriminatorBatch<'_> {
    /// Number of rows.
    pub fn len(&self) -> usize {
        self.is_expert.len()
    }

    /// Whether the batch has no rows.
    pub fn is_empty(&self) -> bool {
        self.is_expert.is_empty()
    }
}

/// The weights of the loss terms beside the GAIL loss.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct LossWeights {
    /// DARL's MI-loss weight η (0: none).
    pub eta: f32,
    /// DAC's gradient penalty λ (0: none; see
    /// [`DiscriminatorUpdate::add_gradient_penalty`]).
    pub grad_penalty: f32,
}

/// What one update measured, before its step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UpdateStats {
    /// `bce + η · mi`, the loss the step descends.
    pub loss: f32,
    /// The GAIL loss (Eq. 2, each class averaged over its own rows).
    pub bce: f32,
    /// The vCLUB estimate `L_E` on the whole batch (0 when `η = 0`: not computed).
    pub mi: f32,
    /// Fraction of expert rows with `D > 0.5`.
    pub acc_expert: f32,
    /// Fraction of learner rows with `D < 0.5`.
    pub acc_learner: f32,
    /// Mean `D` on the expert rows.
    pub d_expert: f32,
    /// Mean `D` on the learner rows.
    pub d_learner: f32,
    /// The gradient penalty added to `loss` (0 without one).
    pub gp: f32,
}

/// Scratch and gradient of discriminator updates; the learner owns data and schedule.
///
/// The loss is the paper's Eq. 7 written as a quantity to minimize:
/// `−E_E[log D(E(s,a))] − E_π[log(1 − D(E(s,a)))] + η · L_E(B^π ∪ B^E)`, with `L_E`
/// the shuffled vCLUB estimate (Eq. 5) on the `z` of every row and the batch's next
/// states. `q` is held fixed; the gradient reaches the head and both encoders.
#[derive(Debug, Default, Clone)]
pub struct DiscriminatorUpdate {
    cache: DiscriminatorCache,
    /// The interpolated rows of the gradient penalty.
    gp_cache: DiscriminatorCache,
    gp_head: darl_nn::MlpCache,
    gp_obs: Vec<f32>,
    gp_act: Vec<f32>,
    vclub: Vclub,
    d_logits: Vec<f32>,
    d_z: Vec<f32>,
    grads: Vec<f32>,
}

impl DiscriminatorUpdate {
    /// Empty scratch.
    pub fn new() -> Self {
        Self::default()
    }

    /// The gradient of the last [`DiscriminatorUpdate::gradients`] (flat layout).
    pub fn grads(&self) -> &[f32] {
        &self.grads
    }

    /// Computes the loss and its gradient with respect to every parameter of `disc`
    /// (kept in [`DiscriminatorUpdate::grads`]) without stepping. `q` and
    /// `batch.next_obs` are required when `eta > 0`; `rng` draws the vCLUB shuffle.
    pub fn gradients(
        &mut self,
        disc: &Discriminator,
        q: Option<&TransitionNet>,
        batch: &DiscriminatorBatch<'_>,
        eta: f32,
        rng: &mut impl Rng,
    ) -> Result<UpdateStats, RewardError> {
        if !(eta >= 0.0 && eta.is_finite()) {
            return Err(RewardError::Config(format!("η = {eta} must be ≥ 0")));
        }
        let b = batch.len();
        disc.forward(batch.obs, batch.act, b, &mut self.cache)?;
        self.d_logits.resize(b, 0.0);
        let bce = gail_bce(self.cache.logits(), batch.is_expert, &mut self.d_logits)?;
        let mut mi = 0.0;
        let use_mi = eta > 0.0;
        if use_mi {
            let (Some(q), Some(next)) = (q, batch.next_obs) else {
                return Err(RewardError::Config(
                    "η > 0 needs the transition net and the batch's next states".into(),
                ));
            };
            if !disc.has_encoders() {
                return Err(RewardError::Config(
                    "η > 0 needs a discriminator with encoders (the MI penalty acts on them)"
                        .into(),
                ));
            }
            if q.z_dim() != disc.z_dim() || q.s_dim() != disc.obs_dim() {
                return Err(RewardError::Shape(format!(
                    "transition net maps {} → {}, the discriminator has z {} and obs {}",
                    q.z_dim(),
                    q.s_dim(),
                    disc.z_dim(),
                    disc.obs_dim()
                )));
            }
            check_len("batch next_obs", next.len(), batch.obs.len())?;
            self.d_z.resize(b * disc.z_dim(), 0.0);
            mi = self
                .vclub
                .estimate(q, self.cache.z(), next, b, rng, Some(&mut self.d_z))?;
            self.d_z.iter_mut().for_each(|g| *g *= eta);
        }
        self.grads.clear();
        self.grads.resize(disc.n_params(), 0.0);
        disc.backward(
            batch.obs,
            batch.act,
            &mut self.cache,
            &self.d_logits,
            use_mi.then_some(&self.d_z[..]),
            &mut self.grads,
        )?;
        Ok(UpdateStats {
            loss: bce.loss + eta * mi,
            bce: bce.loss,
            mi,
            acc_expert: bce.acc_expert,
            acc_learner: bce.acc_learner,
            d_expert: bce.d_expert,
            d_learner: bce.d_learner,
            gp: 0.0,
        })
    }

    /// Adds DAC's gradient penalty to the gradient of the last
    /// [`DiscriminatorUpdate::gradients`] on the same `batch`, and returns its value:
    /// WGAN-GP's `λ · E[(‖∇_x D(x̂)‖ − 1)²]` on the head's input (logit `D`), at
    /// `x̂ = ε x_E + (1 − ε) x_π`, `ε ~ U(0, 1)` per pair, the i-th expert row of the
    /// batch paired with its i-th learner row (as many pairs as the smaller class
    /// has rows). The paper's GAIL-DAC has none (it describes GAIL-B with absorbing
    /// states); DAC's code uses λ = 10. Only for discriminators without encoders.
    pub fn add_gradient_penalty(
        &mut self,
        disc: &Discriminator,
        batch: &DiscriminatorBatch<'_>,
        lambda: f32,
        rng: &mut impl Rng,
    ) -> Result<f32, RewardError> {
        if !(lambda >= 0.0 && lambda.is_finite()) || disc.has_encoders() {
            return Err(RewardError::Config(format!(
                "a gradient penalty needs λ ≥ 0 (got {lambda}) and a discriminator without encoders"
            )));
        }
        if self.grads.len() != disc.n_params() {
            return Err(RewardError::Config(
                "add_gradient_penalty comes after gradients() on the same discriminator".into(),
            ));
        }
        let (od, ad) = (disc.obs_dim(), disc.act_dim());
        let rows = |expert: bool| (0..batch.len()).filter(move |&i| batch.is_expert[i] == expert);
        self.gp_obs.clear();
        self.gp_act.clear();
        let mut n = 0;
        for (e, l) in rows(true).zip(rows(false)) {
            let eps: f32 = rng.random_range(0.0..1.0);
            let mix = |x: &[f32], i: usize, j: usize, d: usize, out: &mut Vec<f32>| {
                let (xe, xl) = (&x[i * d..(i + 1) * d], &x[j * d..(j + 1) * d]);
                out.extend(xe.iter().zip(xl).map(|(a, b)| eps * a + (1.0 - eps) * b));
            };
            mix(batch.obs, e, l, od, &mut self.gp_obs);
            mix(batch.act, e, l, ad, &mut self.gp_act);
            n += 1;
        }
        if n == 0 || lambda == 0.0 {
            return Ok(0.0);
        }
        let z = disc.encode(&self.gp_obs, &self.gp_act, n, &mut self.gp_cache)?;
        let head = disc.head();
        let (g_head, _) = self.grads.split_at_mut(head.n_params());
        head.input_gradient_penalty(z, n, lambda, &mut self.gp_head, g_head)
            .map_err(|e| RewardError::Config(e.to_string()))
    }

    /// One update: [`DiscriminatorUpdate::gradients`] (and, with a gradient penalty,
    /// [`DiscriminatorUpdate::add_gradient_penalty`]), then one optimizer step
    /// (RMSProp in the paper) on `disc`. Returns the stats measured before the step.
    pub fn step(
        &mut self,
        disc: &mut Discriminator,
        opt: &mut DiscriminatorOptimizer,
        q: Option<&TransitionNet>,
        batch: &DiscriminatorBatch<'_>,
        weights: LossWeights,
        rng: &mut impl Rng,
    ) -> Result<UpdateStats, RewardError> {
        let mut stats = self.gradients(disc, q, batch, weights.eta, rng)?;
        if weights.grad_penalty > 0.0 {
            stats.gp = self.add_gradient_penalty(disc, batch, weights.grad_penalty, rng)?;
            stats.loss += stats.gp;
        }
        opt.step(disc, &self.grads)?;
        Ok(stats)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ParamVector;
    use crate::{
        DiscriminatorConfig, EncoderConfig, EncodersConfig, Member, TransitionCache,
        TransitionConfig,
    };
    use darl_nn::grad_check::assert_gradient;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use rand_distr::StandardNormal;

    fn small_config(z_s: usize, z_a: usize, width: usize) -> DiscriminatorConfig {
        DiscriminatorConfig {
            encoders: Some(EncodersConfig {
                state: EncoderConfig {
                    hidden: vec![width, width],
                    out: z_s,
                },
                action: EncoderConfig {
                    hidden: vec![width, width],
                    out: z_a,
                },
            }),
            head_hidden: vec![width, width],
            state_only: false,
        }
    }

    #[test]
    fn gradient_penalty_adds_its_exact_gradient_to_the_plain_discriminators() {
        let mut rng = ChaCha8Rng::seed_from_u64(8);
        let (od, ad, b) = (3, 2, 8);
        let mut d =
            Discriminator::new(od, ad, &DiscriminatorConfig::plain(&[6, 5]), &mut rng).expect("ok");
        let r = |n: usize, rng: &mut ChaCha8Rng| -> Vec<f32> {
            (0..n).map(|_| rng.sample(StandardNormal)).collect()
        };
        let (obs, act) = (r(b * od, &mut rng), r(b * ad, &mut rng));
        let is_expert = [true, false, true, true, false, false, true, false];
        let batch = DiscriminatorBatch {
            obs: &obs,
            act: &act,
            next_obs: None,
            is_expert: &is_expert,
        };
        let lambda = 10.0;
        let mut up = DiscriminatorUpdate::new();
        // The same seed draws the same ε on every evaluation.
        let loss = |d: &Discriminator, up: &mut DiscriminatorUpdate| {
            let s = up
                .gradients(d, None, &batch, 0.0, &mut ChaCha8Rng::seed_from_u64(5))
                .expect("valid");
            let gp = up
                .add_gradient_penalty(d, &batch, lambda, &mut ChaCha8Rng::seed_from_u64(9))
                .expect("plain discriminator");
            assert!(gp > 0.0, "{gp}");
            (s.loss + gp) as f64
        };
        loss(&d, &mut up);
        let grads = up.grads().to_vec();
        let mut flat = d.params_flat();
        assert_gradient("bce + gp", &mut flat, &grads, 1e-3, 5e-3, |p| {
            d.set_params_flat(p).expect("len");
            loss(&d, &mut up)
        });
        // DARL's discriminator (encoders) is refused.
        let darl = Discriminator::new(od, ad, &small_config(3, 2, 6), &mut rng).expect("ok");
        let mut up = DiscriminatorUpdate::new();
        up.gradients(&darl, None, &batch, 0.0, &mut rng)
            .expect("valid");
        assert!(
            up.add_gradient_penalty(&darl, &batch, lambda, &mut rng)
                .is_err()
        );
    }

    #[test]
    fn full_loss_gradient_matches_finite_differences() {
        let mut rng = ChaCha8Rng::seed_from_u64(31);
        let (od, ad, b) = (3, 2, 8);
        let mut d = Discriminator::new(od, ad, &small_config(3, 2, 6), &mut rng).expect("ok");
        let qc = TransitionConfig {
            hidden: vec![6],
            lr: 1e-3,
        };
        let q = TransitionNet::new(d.z_dim(), od, &qc, &mut rng).expect("ok");
        let r = |n: usize, rng: &mut ChaCha8Rng| -> Vec<f32> {
            (0..n).map(|_| rng.sample(StandardNormal)).collect()
        };
        let (obs, act, next) = (
            r(b * od, &mut rng),
            r(b * ad, &mut rng),
            r(b * od, &mut rng),
        );
        let is_expert = [true, false, true, true, false, false, true, false];
        let batch = DiscriminatorBatch {
            obs: &obs,
            act: &act,
            next_obs: Some(&next),
            is_expert: &is_expert,
        };
        let eta = 0.7;
        let mut up = DiscriminatorUpdate::new();
        // The same seed draws the same vCLUB shuffle on every evaluation.
        let loss = |d: &Discriminator, up: &mut DiscriminatorUpdate| {
            let s = up
                .gradients(d, Some(&q), &batch, eta, &mut ChaCha8Rng::seed_from_u64(5))
                .expect("valid");
            assert!((s.loss - (s.bce + eta * s.mi)).abs() < 1e-5);
            s.loss as f64
        };
        loss(&d, &mut up);
        let grads = up.grads().to_vec();
        let mut flat = d.params_flat();
        assert_gradient("param", &mut flat, &grads, 1e-3, 3e-3, |p| {
            d.set_params_flat(p).expect("len");
            loss(&d, &mut up)
        });
        // The MI term must actually move the encoders.
        d.set_params_flat(&flat).expect("len");
        let mut plain = DiscriminatorUpdate::new();
        plain
            .gradients(
                &d,
                None,
                &DiscriminatorBatch {
                    next_obs: None,
                    ..batch
                },
                0.0,
                &mut rng,
            )
            .expect("η = 0 needs no q");
        let head = d.head().n_params();
        let diff: f32 = grads[head..]
            .iter()
            .zip(&plain.grads()[head..])
            .map(|(a, b)| (a - b).abs())
            .sum();
        assert!(diff > 1e-3, "encoder gradients unchanged by η: {diff}");
        assert!(
            plain.gradients(&d, None, &batch, 0.1, &mut rng).is_err(),
            "η > 0 needs q"
        );
    }

    /// States s = (u, v₁, v₂, v₃), actions a (2), all N(0, 1) except the reward-relevant
    /// u ~ N(±1, 1) (expert +, learner −). The next state depends on (v, a) only, so a
    /// discriminator needs no next-state information at all.
    fn synthetic(rng: &mut ChaCha8Rng, n: usize, expert: bool) -> (Vec<f32>, Vec<f32>, Vec<f32>) {
        let mut g = || -> f32 { rng.sample(StandardNormal) };
        let (mut obs, mut act, mut next) = (vec![], vec![], vec![]);
        for _ in 0..n {
            let u = g() + if expert { 1.0 } else { -1.0 };
            let v = [g(), g(), g()];
            let a = [g(), g()];
            obs.extend_from_slice(&[u, v[0], v[1], v[2]]);
            act.extend_from_slice(&a);
            next.extend_from_slice(&[
                v[0] + 0.5 * a[0],
                v[1] - 0.5 * a[1],
                v[2],
                0.7 * (v[0] - v[1]),
            ]);
        }
        (obs, act, next)
    }

    /// Trains encoders + D (+ q, alternating as in Algorithm 2) with weight η, then
    /// measures what the frozen encoders still say about s': the vCLUB estimate of a
    /// freshly trained q. Returns (that estimate, final expert and learner accuracy).
    fn train_and_measure(eta: f32, seed: u64) -> (f32, f32, f32) {
        const ITERS: usize = 300;
        const Q_STEPS: usize = 4;
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let (od, ad, half) = (4, 2, 128);
        let mut d = Discriminator::new(od, ad, &small_config(6, 3, 32), &mut rng).expect("ok");
        let mut opt = DiscriminatorOptimizer::new(&d, 1e-3);
        let qc = TransitionConfig {
            hidden: vec![48, 48],
            lr: 3e-3,
        };
        let mut q = TransitionNet::new(d.z_dim(), od, &qc, &mut rng).expect("ok");
        let (mut up, mut qcache, mut dcache) = (
            DiscriminatorUpdate::new(),
            TransitionCache::default(),
            DiscriminatorCache::default(),
        );
        let is_expert: Vec<bool> = (0..2 * half).map(|i| i < half).collect();
        let mut last = None;
        for _ in 0..ITERS {
            let (mut obs, mut act, mut next) = synthetic(&mut rng, half, true);
            let (o, a, n) = synthetic(&mut rng, half, false);
            obs.extend(o);
            act.extend(a);
            next.extend(n);
            for _ in 0..Q_STEPS {
                let z = d.encode(&obs, &act, 2 * half, &mut dcache).expect("ok");
                q.train_step(z, &next, 2 * half, &mut qcache).expect("ok");
            }
            let batch = DiscriminatorBatch {
                obs: &obs,
                act: &act,
                next_obs: Some(&next),
                is_expert: &is_expert,
            };
            last = Some(
                up.step(
                    &mut d,
                    &mut opt,
                    Some(&q),
                    &batch,
                    LossWeights {
                        eta,
                        grad_penalty: 0.0,
                    },
                    &mut rng,
                )
                .expect("ok"),
            );
        }
        let last = last.expect("trained");
        // A fresh q, trained on the frozen encoders' z.
        let mut fresh = TransitionNet::new(d.z_dim(), od, &qc, &mut rng).expect("ok");
        let mut data = |rng: &mut ChaCha8Rng, n: usize| {
            let (mut obs, mut act, mut next) = synthetic(rng, n / 2, true);
            let (o, a, s) = synthetic(rng, n / 2, false);
            obs.extend(o);
            act.extend(a);
            next.extend(s);
            let z = d.encode(&obs, &act, n, &mut dcache).expect("ok").to_vec();
            (z, next)
        };
        for _ in 0..300 {
            let (z, next) = data(&mut rng, 256);
            fresh.train_step(&z, &next, 256, &mut qcache).expect("ok");
        }
        let (z, next) = data(&mut rng, 4096);
        let mi = Vclub::new()
            .estimate(&fresh, &z, &next, 4096, &mut rng, None)
            .expect("ok");
        (mi, last.acc_expert, last.acc_learner)
    }

    #[test]
    fn mi_penalty_removes_next_state_information_from_the_encoders() {
        // Hopper's η from the paper's table. On this problem larger η (≥ 1) fights q too
        // hard and keeps more information (0.2 → 0.10, 1 → 1.1 nats on seed 77).
        const ETA: f32 = 0.2;
        let (mi_free, acc_e0, acc_l0) = train_and_measure(0.0, 77);
        let (mi_pen, acc_e, acc_l) = train_and_measure(ETA, 77);
        eprintln!(
            "vCLUB of a fresh q: η=0 {mi_free:.3} (acc {acc_e0:.2}/{acc_l0:.2}), \
             η={ETA} {mi_pen:.3} (acc {acc_e:.2}/{acc_l:.2})"
        );
        assert!(
            mi_free > 2.0,
            "without the penalty z predicts s': {mi_free}"
        );
        // Seeds 1, 2, 3, 77 gave ratios 0.02, 0.22, 0.20, 0.02.
        assert!(
            mi_pen < 0.35 * mi_free,
            "η = {ETA}: {mi_pen} vs η = 0: {mi_free}"
        );
        // The reward information (u) survives: the classes stay separable (the Bayes
        // accuracy of u ~ N(±1, 1) is 0.84).
        assert!(acc_e > 0.7 && acc_l > 0.7, "accuracy {acc_e} / {acc_l}");
    }

    #[test]
    fn snapshot_records_mean_outputs() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let d = Discriminator::new(4, 2, &small_config(3, 2, 8), &mut rng).expect("ok");
        let (eo, ea, _) = synthetic(&mut rng, 300, true);
        let (lo, la, _) = synthetic(&mut rng, 500, false);
        let mut c = DiscriminatorCache::default();
        let m = Member::snapshot(&d, &eo, &ea, &lo, &la, 7, &mut c).expect("ok");
        let mut p = vec![0.0; 300];
        d.probabilities(&eo, &ea, 300, &mut p, &mut c).expect("ok");
        let mean = p.iter().sum::<f32>() / 300.0;
        assert!((m.d_expert() - mean).abs() < 1e-5);
        assert_eq!(m.iteration(), 7);
        assert!(Member::snapshot(&d, &eo, &ea, &lo[..3], &la, 7, &mut c).is_err());
    }
}
