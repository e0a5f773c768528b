//! The GAIL discriminator loss and the training reward, both from logits.
//!
//! The discriminator nets end in a *linear* logit `l`; `D = σ(l)` is applied here, in
//! closed forms that never evaluate `log(σ(l))` or `log(1 − σ(l))` directly: those
//! overflow to `-inf` once `|l|` passes ~17 in f32, which a confident discriminator
//! reaches within a few hundred updates.

use crate::RewardError;
use crate::error::check_len;

/// `ln(1 + eˣ)`, stable for every finite `x`: `max(x, 0) + ln(1 + e^{−|x|})`.
#[inline]
pub fn softplus(x: f32) -> f32 {
    x.max(0.0) + (-x.abs()).exp().ln_1p()
}

/// `1 / (1 + e^{−x})`, without overflow for large `|x|`.
#[inline]
pub fn sigmoid(x: f32) -> f32 {
    if x >= 0.0 {
        1.0 / (1.0 + (-x).exp())
    } else {
        let e = x.exp();
        e / (1.0 + e)
    }
}

/// Binary cross-entropy of one logit against `label ∈ [0, 1]`:
/// returns `(−y·log σ(l) − (1 − y)·log(1 − σ(l)), dloss/dl)`.
///
/// The loss is `softplus(l) − y·l` and its derivative `σ(l) − y`.
#[inline]
pub fn bce_with_logits(logit: f32, label: f32) -> (f32, f32) {
    (softplus(logit) - label * logit, sigmoid(logit) - label)
}

/// The reward the policy is trained on while the reward is learned (Algorithm 2):
/// `r̂ = −log(1 − D) = −log σ(−l) = softplus(l)`.
#[inline]
pub fn training_reward(logit: f32) -> f32 {
    softplus(logit)
}

/// What [`gail_bce`] measured on a batch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GailBce {
    /// `−E_E[log D] − E_π[log(1 − D)]`, each expectation over its own rows (Eq. 2).
    pub loss: f32,
    /// Fraction of expert rows with `D > 0.5`.
    pub acc_expert: f32,
    /// Fraction of learner rows with `D < 0.5`.
    pub acc_learner: f32,
    /// Mean `D` on the expert rows.
    pub d_expert: f32,
    /// Mean `D` on the learner rows.
    pub d_learner: f32,
    /// Number of expert rows.
    pub n_expert: usize,
    /// Number of learner rows.
    pub n_learner: usize,
}

/// The GAIL discriminator loss of the paper's Eq. 2 (expert label 1, learner label 0)
/// over a batch of `logits` (`[B]`) with `is_expert` (`[B]`); **overwrites** `grad`
/// (`[B]`) with dloss/dlogit.
///
/// Each class is averaged over its own rows, as the two expectations of Eq. 2 / Eq. 7
/// are written, so the loss does not depend on the expert/learner mix of the batch
/// (with equal halves it is twice the usual mean BCE). Both classes must be present.
pub fn gail_bce(
    logits: &[f32],
    is_expert: &[bool],
    grad: &mut [f32],
) -> Result<GailBce, RewardError> {
    check_len("gail_bce is_expert", is_expert.len(), logits.len())?;
    check_len("gail_bce grad", grad.len(), logits.len())?;
    let n_expert = is_expert.iter().filter(|&&e| e).count();
    let n_learner = logits.len() - n_expert;
    if n_expert == 0 || n_learner == 0 {
        return Err(RewardError::Batch(format!(
            "the GAIL loss needs expert and learner rows, got {n_expert} expert and \
             {n_learner} learner"
        )));
    }
    let (inv_e, inv_l) = (1.0 / n_expert as f32, 1.0 / n_learner as f32);
    let (mut loss_e, mut loss_l) = (0.0f64, 0.0f64);
    let (mut d_e, mut d_l) = (0.0f64, 0.0f64);
    let (mut hit_e, mut hit_l) = (0usize, 0usize);
    for ((&l, &e), g) in logits.iter().zip(is_expert).zip(grad.iter_mut()) {
        let d = sigmoid(l);
        if e {
            let (loss, dl) = bce_with_logits(l, 1.0);
            loss_e += loss as f64;
            d_e += d as f64;
            hit_e += usize::from(l > 0.0);
            *g = dl * inv_e;
        } else {
            let (loss, dl) = bce_with_logits(l, 0.0);
            loss_l += loss as f64;
            d_l += d as f64;
            hit_l += usize::from(l < 0.0);
            *g = dl * inv_l;
        }
    }
    let (ne, nl) = (n_expert as f64, n_learner as f64);
    Ok(GailBce {
        loss: (loss_e / ne + loss_l / nl) as f32,
        acc_expert: (hit_e as f64 / ne) as f32,
        acc_learner: (hit_l as f64 / nl) as f32,
        d_expert: (d_e / ne) as f32,
        d_learner: (d_l / nl) as f32,
        n_expert,
        n_learner,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn softplus_and_sigmoid_are_finite_and_exact_at_extremes() {
        assert!((softplus(0.0) - 2f32.ln()).abs() < 1e-7);
        assert_eq!(softplus(100.0), 100.0);
        assert!(softplus(-100.0) > 0.0 && softplus(-100.0) < 1e-40);
        assert_eq!(sigmoid(-200.0), 0.0);
        assert_eq!(sigmoid(200.0), 1.0);
        assert!((sigmoid(3f32.ln()) - 0.75).abs() < 1e-7);
        for i in -50..50 {
            let x = i as f32 * 0.3;
            // −log(1 − σ(x)) computed naively where that is still accurate.
            let naive = -(1.0 - 1.0 / (1.0 + (-x as f64).exp())).ln();
            if x < 10.0 {
                assert!((training_reward(x) as f64 - naive).abs() < 1e-5 * (1.0 + naive));
            }
        }
        assert!((training_reward(80.0) - 80.0).abs() < 1e-6, "no overflow");
    }

    #[test]
    fn bce_gradient_matches_finite_differences() {
        for &y in &[0.0f32, 1.0, 0.3] {
            for i in -20..20 {
                let l = i as f32 * 0.7;
                let (_, g) = bce_with_logits(l, y);
                let h = 1e-2;
                let fd = (bce_with_logits(l + h, y).0 - bce_with_logits(l - h, y).0) / (2.0 * h);
                assert!((fd - g).abs() < 2e-3, "l {l} y {y}: fd {fd} vs {g}");
            }
        }
        // The loss is finite where a naive log(σ) is not.
        let (loss, g) = bce_with_logits(-120.0, 1.0);
        assert!((loss - 120.0).abs() < 1e-4 && (g + 1.0).abs() < 1e-6);
    }

    #[test]
    fn gail_bce_averages_each_class_and_reports_accuracy() {
        // Expert logits 0 and ln 3 (D = 0.5, 0.75); learner logit −ln 3 (D = 0.25).
        let l3 = 3f32.ln();
        let logits = [0.0, l3, -l3];
        let mut grad = [0.0; 3];
        let s = gail_bce(&logits, &[true, true, false], &mut grad).expect("valid");
        // −(ln 0.5 + ln 0.75)/2 − ln 0.75.
        let want = -(0.5f32.ln() + 0.75f32.ln()) / 2.0 - 0.75f32.ln();
        assert!((s.loss - want).abs() < 1e-6, "{} vs {want}", s.loss);
        assert_eq!((s.acc_expert, s.acc_learner), (0.5, 1.0));
        assert!((s.d_expert - 0.625).abs() < 1e-6 && (s.d_learner - 0.25).abs() < 1e-6);
        // (σ − 1)/2 for experts, σ/1 for the learner row.
        assert!((grad[0] + 0.25).abs() < 1e-6);
        assert!((grad[1] + 0.125).abs() < 1e-6);
        assert!((grad[2] - 0.25).abs() < 1e-6);
        assert!(gail_bce(&logits, &[true; 3], &mut grad).is_err());
        assert!(gail_bce(&logits, &[true; 2], &mut grad).is_err());
    }
}
