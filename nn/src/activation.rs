//! Element-wise activations, with the choice hoisted out of the loops so they vectorize.

use serde::{Deserialize, Serialize};

/// An activation applied after a linear layer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Activation {
    /// max(0, x)
    Relu,
    /// tanh(x)
    Tanh,
    /// 1 / (1 + e^-x)
    Sigmoid,
    /// x
    Linear,
}

/// tanh via exp: `std`'s scalar `tanhf` call blocks vectorization of the loop.
#[inline(always)]
fn fast_tanh(x: f32) -> f32 {
    // tanh(x) = 1 - 2 / (e^{2x} + 1); clamp so e^{2x} stays finite.
    let e = (2.0 * x.clamp(-15.0, 15.0)).exp();
    1.0 - 2.0 / (e + 1.0)
}

impl Activation {
    /// The paper's layer pattern: ReLU after each of `n_hidden` hidden layers, then `output`.
    pub fn relu_then(n_hidden: usize, output: Activation) -> Vec<Activation> {
        let mut acts = vec![Self::Relu; n_hidden];
        acts.push(output);
        acts
    }

    /// Applies the activation in place.
    pub fn forward(self, x: &mut [f32]) {
        match self {
            Self::Relu => x.iter_mut().for_each(|v| *v = v.max(0.0)),
            Self::Tanh => x.iter_mut().for_each(|v| *v = fast_tanh(*v)),
            Self::Sigmoid => x.iter_mut().for_each(|v| *v = 1.0 / (1.0 + (-*v).exp())),
            Self::Linear => {}
        }
    }

    /// Multiplies `grad` (dL/dy) by dy/dx, given the activation's output `y`.
    pub fn backward(self, y: &[f32], grad: &mut [f32]) {
        match self {
            Self::Relu => grad
                .iter_mut()
                .zip(y)
                .for_each(|(g, &y)| *g = if y > 0.0 { *g } else { 0.0 }),
            Self::Tanh => grad.iter_mut().zip(y).for_each(|(g, &y)| *g *= 1.0 - y * y),
            Self::Sigmoid => grad
                .iter_mut()
                .zip(y)
                .for_each(|(g, &y)| *g *= y * (1.0 - y)),
            Self::Linear => {}
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_tanh_matches_std() {
        for i in -400..400 {
            let x = i as f32 * 0.05;
            assert!((fast_tanh(x) - x.tanh()).abs() < 2e-6, "{x}");
        }
    }
}
