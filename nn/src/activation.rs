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

/// e^x for |x| <= 88 in plain arithmetic, so that loops over it vectorize (`f32::exp`
/// is a libm call per element): x = n ln2 + r with |r| <= ln2 / 2, e^r by its
/// degree-6 Taylor polynomial (relative error < 3e-7), 2^n through the exponent bits.
#[inline(always)]
fn fast_exp(x: f32) -> f32 {
    let x = x.clamp(-87.0, 88.0);
    // Round to nearest by adding and removing 1.5 · 2^23 (`f32::round` is a libm call).
    const SHIFT: f32 = 12_582_912.0;
    let n = (x * std::f32::consts::LOG2_E + SHIFT) - SHIFT;
    // ln 2 in two parts, so that n · ln2 loses no bits of r.
    let r = x - n * 0.693_145_75 - n * 1.428_606_8e-6;
    let p = 1.0
        + r * (1.0
            + r * (0.5
                + r * (1.0 / 6.0 + r * (1.0 / 24.0 + r * (1.0 / 120.0 + r * (1.0 / 720.0))))));
    p * f32::from_bits(((n as i32 + 127) as u32) << 23)
}

/// tanh via exp: `std`'s scalar `tanhf` call blocks vectorization of the loop.
#[inline(always)]
fn fast_tanh(x: f32) -> f32 {
    // tanh(x) = 1 - 2 / (e^{2x} + 1); clamp so e^{2x} stays finite.
    let e = fast_exp(2.0 * x.clamp(-15.0, 15.0));
    1.0 - 2.0 / (e + 1.0)
}

/// ReLU as a compare and select, never `f32::max`: `max` may return either zero
/// when its arguments are -0.0 and +0.0, so two compilations of it (the fused
/// kernel's and this one) could differ in a zero's sign. This gives +0.0 for -0.0
/// and for NaN, wherever it is compiled.
#[inline(always)]
pub(crate) fn relu(v: f32) -> f32 {
    if v > 0.0 { v } else { 0.0 }
}

impl Activation {
    /// The paper's layer pattern: ReLU after each of `n_hidden` hidden layers, then `output`.
    pub fn relu_then(n_hidden: usize, output: Activation) -> Vec<Activation> {
        let mut acts = vec![Self::Relu; n_hidden];
        acts.push(output);
        acts
    }

    /// Applies the activation in place.
    #[inline]
    pub fn forward(self, x: &mut [f32]) {
        match self {
            Self::Relu => x.iter_mut().for_each(|v| *v = relu(*v)),
            Self::Tanh => x.iter_mut().for_each(|v| *v = fast_tanh(*v)),
            Self::Sigmoid => x.iter_mut().for_each(|v| *v = 1.0 / (1.0 + fast_exp(-*v))),
            Self::Linear => {}
        }
    }

    /// `y = act(y + bias)` on every row of `y` (`[rows, bias.len()]`) in one pass:
    /// the bias add and the activation are one loop, not two trips through memory.
    /// Runs with AVX2 + FMA where the CPU has them (the workspace builds for baseline
    /// x86-64, whose SSE2 loops are 4 wide; AVX-512 measured no faster: the pass is
    /// memory-bound then); the results are the same.
    #[allow(unsafe_code)]
    pub fn forward_with_bias(self, y: &mut [f32], bias: &[f32]) {
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
            // SAFETY: the CPU features the function is compiled for were just detected.
            unsafe { self.forward_with_bias_avx2(y, bias) };
            return;
        }
        self.forward_with_bias_portable(y, bias);
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    fn forward_with_bias_avx2(self, y: &mut [f32], bias: &[f32]) {
        self.forward_with_bias_portable(y, bias);
    }

    #[inline(always)]
    fn forward_with_bias_portable(self, y: &mut [f32], bias: &[f32]) {
        let rows = y.chunks_exact_mut(bias.len());
        match self {
            Self::Relu => rows.for_each(|row| {
                row.iter_mut()
                    .zip(bias)
                    .for_each(|(v, b)| *v = relu(*v + b))
            }),
            Self::Tanh => rows.for_each(|row| {
                row.iter_mut()
                    .zip(bias)
                    .for_each(|(v, b)| *v = fast_tanh(*v + b))
            }),
            Self::Sigmoid => rows.for_each(|row| {
                row.iter_mut()
                    .zip(bias)
                    .for_each(|(v, b)| *v = 1.0 / (1.0 + fast_exp(-(*v + b))))
            }),
            Self::Linear => {
                rows.for_each(|row| row.iter_mut().zip(bias).for_each(|(v, b)| *v += b))
            }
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
    fn fast_exp_matches_std() {
        for i in -870..=880 {
            let x = i as f32 * 0.1;
            let (a, b) = (fast_exp(x), x.exp());
            assert!((a - b).abs() <= 1e-6 * b, "{x}: {a} vs {b}");
        }
    }

    #[test]
    fn bias_then_activation_in_one_pass_equals_two_passes() {
        let bias = [0.5f32, -1.0, 2.0];
        let x: Vec<f32> = (0..12).map(|i| (i as f32 * 0.7).sin() * 3.0).collect();
        for act in [
            Activation::Relu,
            Activation::Tanh,
            Activation::Sigmoid,
            Activation::Linear,
        ] {
            let mut two = x.clone();
            two.chunks_exact_mut(3)
                .for_each(|r| r.iter_mut().zip(&bias).for_each(|(v, b)| *v += b));
            act.forward(&mut two);
            let mut one = x.clone();
            act.forward_with_bias(&mut one, &bias);
            assert_eq!(one, two, "{act:?}");
        }
    }

    #[test]
    fn fast_tanh_matches_std() {
        for i in -400..400 {
            let x = i as f32 * 0.05;
            assert!((fast_tanh(x) - x.tanh()).abs() < 2e-6, "{x}");
        }
    }
}
