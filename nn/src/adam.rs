//! Adam (Kingma & Ba), PyTorch's defaults.

use serde::{Deserialize, Serialize};

/// Adam state for one parameter vector.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Adam {
    /// Learning rate.
    pub lr: f32,
    /// First-moment decay.
    pub beta1: f32,
    /// Second-moment decay.
    pub beta2: f32,
    /// Denominator guard.
    pub eps: f32,
    m: Vec<f32>,
    v: Vec<f32>,
    t: u32,
}

impl Adam {
    /// Adam for `n` parameters with learning rate `lr` (betas 0.9, 0.999; eps 1e-8).
    pub fn new(n: usize, lr: f32) -> Self {
        Self {
            lr,
            beta1: 0.9,
            beta2: 0.999,
            eps: 1e-8,
            m: vec![0.0; n],
            v: vec![0.0; n],
            t: 0,
        }
    }

    /// Whether it fits `n` parameters (a deserialized state may not).
    pub fn fits(&self, n: usize) -> bool {
        self.m.len() == n && self.v.len() == n
    }

    /// One step: `params -= lr · m̂ / (√v̂ + eps)`.
    pub fn step(&mut self, params: &mut [f32], grads: &[f32]) {
        assert_eq!(params.len(), self.m.len(), "Adam::step: parameter count");
        self.t += 1;
        let (b1, b2) = (self.beta1, self.beta2);
        let c1 = 1.0 - b1.powi(self.t as i32);
        let c2 = 1.0 - b2.powi(self.t as i32);
        let step = self.lr / c1;
        let c2_sqrt = c2.sqrt();
        for (((p, g), m), v) in params
            .iter_mut()
            .zip(grads)
            .zip(&mut self.m)
            .zip(&mut self.v)
        {
            *m = b1 * *m + (1.0 - b1) * g;
            *v = b2 * *v + (1.0 - b2) * g * g;
            *p -= step * *m / (v.sqrt() / c2_sqrt + self.eps);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_first_steps_move_each_parameter_by_lr_against_its_gradient_sign() {
        // Bias-corrected, Adam's first step is lr · g / (|g| + eps') for every entry.
        let mut a = Adam::new(3, 0.01);
        let mut p = vec![1.0f32, -2.0, 0.5];
        a.step(&mut p, &[4.0, -0.001, 0.0]);
        assert!((p[0] - 0.99).abs() < 1e-6, "{p:?}");
        assert!((p[1] - -1.99).abs() < 1e-4, "{p:?}");
        assert_eq!(p[2], 0.5, "a zero gradient leaves the parameter");
        // A second, equal gradient: m̂ = g, v̂ = g², the same step again.
        a.step(&mut p, &[4.0, -0.001, 0.0]);
        assert!((p[0] - 0.98).abs() < 1e-6, "{p:?}");
        assert!(a.fits(3) && !a.fits(2));
    }
}
