//! A multi-layer perceptron with explicit forward and backward passes.

use crate::{Activation, NnError, Trans, dense, matmul};
use rand::Rng;
use serde::{Deserialize, Serialize};

/// A fully connected network `x → act_0(x W_0 + b_0) → ... → act_L(h W_L + b_L)`.
///
/// Parameters live in one flat vector, layer by layer: `W_l` (`[in_l, out_l]`,
/// row-major) then `b_l` (`[out_l]`), so optimizers and files treat them as one slice.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Mlp {
    /// Layer widths, input first: `[in, h_1, ..., out]`.
    sizes: Vec<usize>,
    /// One activation per layer (`sizes.len() - 1` of them).
    activations: Vec<Activation>,
    /// All weights and biases.
    params: Vec<f32>,
}

/// Per-batch scratch space of an [`Mlp`]: layer outputs kept for the backward pass.
/// Reused across calls, so a training loop allocates only on its first batch.
#[derive(Debug, Default, Clone)]
pub struct MlpCache {
    /// `outs[l]`: `[batch, sizes[l + 1]]`, the output of layer `l` after its activation.
    outs: Vec<Vec<f32>>,
    /// Gradient buffers for the backward pass, one per layer output.
    grads: Vec<Vec<f32>>,
    batch: usize,
}

impl Mlp {
    /// A network with `hidden` layer widths; `activations` has one entry per layer
    /// (`hidden.len() + 1`). Weights and biases start `U(-1/√in, 1/√in)` (PyTorch's
    /// default), the last layer's scaled by `last_layer_scale`.
    pub fn new(
        input: usize,
        hidden: &[usize],
        output: usize,
        activations: &[Activation],
        last_layer_scale: f32,
        rng: &mut impl Rng,
    ) -> Result<Self, NnError> {
        let mut sizes = vec![input];
        sizes.extend_from_slice(hidden);
        sizes.push(output);
        if activations.len() != sizes.len() - 1 {
            return Err(NnError::Shape(format!(
                "{} layers need {} activations, got {}",
                sizes.len() - 1,
                sizes.len() - 1,
                activations.len()
            )));
        }
        if sizes.contains(&0) {
            return Err(NnError::Shape(format!(
                "layer widths must be positive: {sizes:?}"
            )));
        }
        let n_layers = sizes.len() - 1;
        let mut params = Vec::new();
        for l in 0..n_layers {
            let (i, o) = (sizes[l], sizes[l + 1]);
            let bound = 1.0 / (i as f32).sqrt()
                * if l + 1 == n_layers {
                    last_layer_scale
                } else {
                    1.0
                };
            params.extend((0..i * o + o).map(|_| rng.random_range(-bound..=bound)));
        }
        Ok(Self {
            sizes,
            activations: activations.to_vec(),
            params,
        })
    }

    /// Input width.
    pub fn input_dim(&self) -> usize {
        self.sizes[0]
    }

    /// Output width.
    pub fn output_dim(&self) -> usize {
        self.sizes[self.sizes.len() - 1]
    }

    /// Layer widths, input first.
    pub fn sizes(&self) -> &[usize] {
        &self.sizes
    }

    /// The activations, one per layer.
    pub fn activations(&self) -> &[Activation] {
        &self.activations
    }

    /// The flat parameter vector.
    pub fn params(&self) -> &[f32] {
        &self.params
    }

    /// The flat parameter vector, mutable (for optimizers).
    pub fn params_mut(&mut self) -> &mut [f32] {
        &mut self.params
    }

    /// Number of parameters.
    pub fn n_params(&self) -> usize {
        self.params.len()
    }

    /// Parameters of a network with layer widths `sizes` (input first), or `None`
    /// where the count overflows: widths from a file or a message can be checked
    /// against the parameters they come with before anything is allocated.
    pub fn param_count(sizes: &[usize]) -> Option<usize> {
        sizes.windows(2).try_fold(0usize, |n, w| {
            w[0].checked_mul(w[1])?.checked_add(w[1])?.checked_add(n)
        })
    }

    /// Checks a (possibly deserialized) network before it is used: consistent widths,
    /// activations and parameter count, finite parameters, input width `input` and
    /// output width `output`. A file or a message that passes cannot make a pass panic.
    pub fn check(&self, input: usize, output: usize) -> Result<(), NnError> {
        let sizes = &self.sizes;
        let bad = |why: String| Err(NnError::Shape(why));
        if sizes.len() < 2 || sizes.contains(&0) {
            return bad(format!("layer widths {sizes:?}"));
        }
        if self.activations.len() != sizes.len() - 1 {
            return bad(format!(
                "{} activations for {} layers",
                self.activations.len(),
                sizes.len() - 1
            ));
        }
        if Self::param_count(sizes) != Some(self.params.len()) {
            return bad(format!(
                "{} parameters, widths {sizes:?} need {}",
                self.params.len(),
                Self::param_count(sizes)
                    .map_or("more than fit in memory".into(), |n| n.to_string())
            ));
        }
        if self.input_dim() != input || self.output_dim() != output {
            return bad(format!(
                "maps {} → {}, expected {input} → {output}",
                self.input_dim(),
                self.output_dim()
            ));
        }
        if self.params.iter().any(|p| !p.is_finite()) {
            return bad("non-finite parameters".into());
        }
        Ok(())
    }

    /// Multiply-adds of one forward pass for one input row.
    pub fn flops_per_row(&self) -> usize {
        self.sizes.windows(2).map(|w| 2 * w[0] * w[1]).sum()
    }

    /// `W_l` (`[in_l, out_l]`), `b_l` and the activation of layer `l`.
    pub(crate) fn layer_params(&self, l: usize) -> (&[f32], &[f32], Activation) {
        let (w, b) = self.layer(l);
        (
            &self.params[w..b],
            &self.params[b..b + self.sizes[l + 1]],
            self.activations[l],
        )
    }

    /// Offsets of `W_l` and `b_l` in the flat parameter vector.
    fn layer(&self, l: usize) -> (usize, usize) {
        let mut off = 0;
        for k in 0..l {
            off += self.sizes[k] * self.sizes[k + 1] + self.sizes[k + 1];
        }
        (off, off + self.sizes[l] * self.sizes[l + 1])
    }

    /// Forward pass of `x` (`[batch, in]`); returns the output (`[batch, out]`), which
    /// stays in `cache` for [`Mlp::backward`].
    pub fn forward<'c>(&self, x: &[f32], batch: usize, cache: &'c mut MlpCache) -> &'c [f32] {
        assert_eq!(
            x.len(),
            batch * self.input_dim(),
            "Mlp::forward: input shape"
        );
        let n_layers = self.sizes.len() - 1;
        cache.outs.resize_with(n_layers, Vec::new);
        cache.grads.resize_with(n_layers, Vec::new);
        cache.batch = batch;
        for l in 0..n_layers {
            let (i, o) = (self.sizes[l], self.sizes[l + 1]);
            let (w_off, b_off) = self.layer(l);
            let (prev, rest) = cache.outs.split_at_mut(l);
            let out = &mut rest[0];
            out.resize(batch * o, 0.0);
            let input: &[f32] = if l == 0 { x } else { &prev[l - 1] };
            dense(
                input,
                batch,
                &self.params[w_off..b_off],
                i,
                o,
                &self.params[b_off..b_off + o],
                self.activations[l],
                out,
            );
        }
        &cache.outs[n_layers - 1]
    }

    /// Backward pass for the batch last given to [`Mlp::forward`] with input `x`.
    ///
    /// `grad_out` is dL/d(output) (`[batch, out]`). Parameter gradients are **added**
    /// to `grads` (flat, same layout as the parameters), so several losses can
    /// accumulate; dL/dx is written to `grad_input` (`[batch, in]`) when given.
    pub fn backward(
        &self,
        x: &[f32],
        cache: &mut MlpCache,
        grad_out: &[f32],
        grads: &mut [f32],
        grad_input: Option<&mut [f32]>,
    ) {
        assert_eq!(grads.len(), self.params.len(), "Mlp::backward: grads shape");
        self.backward_into(x, cache, grad_out, Some(grads), grad_input);
    }

    /// [`Mlp::backward`], the parameter gradients only when `grads` is given (the
    /// gradient penalty needs the pre-activation gradients and `∇_x` alone).
    fn backward_into(
        &self,
        x: &[f32],
        cache: &mut MlpCache,
        grad_out: &[f32],
        mut grads: Option<&mut [f32]>,
        grad_input: Option<&mut [f32]>,
    ) {
        let batch = cache.batch;
        let n_layers = self.sizes.len() - 1;
        assert_eq!(
            grad_out.len(),
            batch * self.output_dim(),
            "Mlp::backward: grad_out shape"
        );
        cache.grads[n_layers - 1].clear();
        cache.grads[n_layers - 1].extend_from_slice(grad_out);
        let mut grad_input = grad_input;
        for l in (0..n_layers).rev() {
            let (i, o) = (self.sizes[l], self.sizes[l + 1]);
            let (w_off, b_off) = self.layer(l);
            let (lower, upper) = cache.grads.split_at_mut(l);
            let g = &mut upper[0];
            // dL/d(pre-activation).
            self.activations[l].backward(&cache.outs[l], g);
            let input: &[f32] = if l == 0 { x } else { &cache.outs[l - 1] };
            // dW += inputᵀ g ; db += Σ_rows g.
            if let Some(grads) = grads.as_deref_mut() {
                let (gw, gb) = grads[w_off..b_off + o].split_at_mut(b_off - w_off);
                matmul(gw, input, Trans::Yes, g, Trans::No, i, batch, o, true);
                for row in g.chunks_exact(o) {
                    gb.iter_mut().zip(row).for_each(|(b, v)| *b += v);
                }
            }
            // dL/d(input) = g Wᵀ.
            let w = &self.params[w_off..b_off];
            if l > 0 {
                let prev = &mut lower[l - 1];
                prev.resize(batch * i, 0.0);
                matmul(prev, g, Trans::No, w, Trans::Yes, batch, o, i, false);
            } else if let Some(gi) = grad_input.as_deref_mut() {
                assert_eq!(gi.len(), batch * i, "Mlp::backward: grad_input shape");
                matmul(gi, g, Trans::No, w, Trans::Yes, batch, o, i, false);
            }
        }
    }

    /// WGAN-GP's gradient penalty on the input, as DAC's discriminator uses it:
    /// `P = λ/B · Σ_r (‖∇_x f(x_r)‖ − 1)²` over the rows of `x` (`[B, in]`), for a
    /// network with one output and ReLU or linear layers only. Adds `dP/dθ` to
    /// `grads` (flat, the parameters' layout) and returns `P`.
    ///
    /// Such a network is linear between the kinks of its ReLUs, so `∇_x f` is a
    /// product of the weights with the ReLU masks `m_l` held fixed (their derivative
    /// is zero almost everywhere, and so is every bias's part of `dP/dθ`). With
    /// `δ_l` the pre-activation gradient of `f` at layer `l` (a backward pass from the
    /// output) and `v_l` the forward image of `u = dP/d(∇_x f)` (`v_0 = u`,
    /// `v_l = (v_{l−1} W_l) ⊙ m_l`), `dP/dW_l = v_{l−1}ᵀ δ_l`.
    pub fn input_gradient_penalty(
        &self,
        x: &[f32],
        batch: usize,
        lambda: f32,
        cache: &mut MlpCache,
        grads: &mut [f32],
    ) -> Result<f32, NnError> {
        let n_layers = self.sizes.len() - 1;
        if self.output_dim() != 1
            || self
                .activations
                .iter()
                .any(|a| !matches!(a, Activation::Relu | Activation::Linear))
        {
            return Err(NnError::Shape(format!(
                "the gradient penalty needs one output and ReLU or linear layers, not {:?} → {}",
                self.activations,
                self.output_dim()
            )));
        }
        if grads.len() != self.params.len() || x.len() != batch * self.input_dim() {
            return Err(NnError::Shape(format!(
                "gradient penalty: {} grads for {} params, {} inputs for {batch} rows of {}",
                grads.len(),
                self.params.len(),
                x.len(),
                self.input_dim()
            )));
        }
        if batch == 0 {
            return Ok(0.0);
        }
        self.forward(x, batch, cache);
        // δ_l: backward from df/dout = 1; cache.grads[l] ends as layer l's
        // pre-activation gradient, and `gx` as ∇_x f.
        let mut gx = vec![0.0; batch * self.input_dim()];
        self.backward_into(x, cache, &vec![1.0; batch], None, Some(&mut gx));
        // u = dP/d(∇_x f), row by row.
        let din = self.input_dim();
        let mut penalty = 0.0f64;
        let mut u = vec![0.0f32; gx.len()];
        for (ur, gr) in u.chunks_exact_mut(din).zip(gx.chunks_exact(din)) {
            let norm = gr.iter().map(|g| (*g as f64).powi(2)).sum::<f64>().sqrt();
            penalty += (norm - 1.0).powi(2);
            if norm > 0.0 {
                let k = (2.0 * lambda as f64 * (norm - 1.0) / (norm * batch as f64)) as f32;
                ur.iter_mut().zip(gr).for_each(|(u, g)| *u = k * g);
            }
        }
        // v_l forward through the masked weights; dW_l += v_{l−1}ᵀ δ_l.
        let mut v = u;
        for l in 0..n_layers {
            let (i, o) = (self.sizes[l], self.sizes[l + 1]);
            let (w_off, b_off) = self.layer(l);
            let delta = &cache.grads[l];
            matmul(
                &mut grads[w_off..b_off],
                &v,
                Trans::Yes,
                delta,
                Trans::No,
                i,
                batch,
                o,
                true,
            );
            if l + 1 < n_layers {
                let mut next = vec![0.0; batch * o];
                matmul(
                    &mut next,
                    &v,
                    Trans::No,
                    &self.params[w_off..b_off],
                    Trans::No,
                    batch,
                    i,
                    o,
                    false,
                );
                if self.activations[l] == Activation::Relu {
                    next.iter_mut()
                        .zip(&cache.outs[l])
                        .for_each(|(n, h)| *n = if *h > 0.0 { *n } else { 0.0 });
                }
                v = next;
            }
        }
        Ok((lambda as f64 * penalty / batch as f64) as f32)
    }
}

#[cfg(test)]
// Finite-difference checks perturb parameter k and compare with gradient entry k.
#[allow(clippy::needless_range_loop)]
mod tests {
    use super::*;
    use crate::grad_check::assert_gradient;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn check_refuses_what_a_file_or_message_may_get_wrong() {
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        let acts = [Activation::Relu, Activation::Tanh];
        let net = Mlp::new(3, &[4], 2, &acts, 1.0, &mut rng).expect("valid");
        assert_eq!(Mlp::param_count(&[3, 4, 2]), Some(net.n_params()));
        assert_eq!(Mlp::param_count(&[1 << 40, 1 << 40, 1]), None);
        assert!(net.check(3, 2).is_ok());
        assert!(net.check(3, 1).is_err(), "another output width");
        let mut short = net.clone();
        short.params.pop();
        assert!(short.check(3, 2).is_err(), "a parameter missing");
        let mut nan = net.clone();
        nan.params[0] = f32::NAN;
        assert!(nan.check(3, 2).is_err(), "a NaN weight");
        let mut acts_off = net.clone();
        acts_off.activations.pop();
        assert!(acts_off.check(3, 2).is_err(), "an activation missing");
        let mut empty = net;
        empty.sizes.clear();
        assert!(
            empty.check(3, 2).is_err(),
            "no layers (input_dim would panic)"
        );
    }

    /// Loss = Σ y ⊙ r for a fixed random r, so dL/dy = r.
    fn loss(net: &Mlp, x: &[f32], batch: usize, r: &[f32]) -> f64 {
        let mut c = MlpCache::default();
        net.forward(x, batch, &mut c)
            .iter()
            .zip(r)
            .map(|(y, r)| (*y as f64) * (*r as f64))
            .sum()
    }

    fn check(acts: &[Activation]) {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let (input, batch) = (4, 3);
        let hidden: Vec<usize> = (0..acts.len() - 1).map(|k| 5 + k).collect();
        let mut net = Mlp::new(input, &hidden, 2, acts, 1.0, &mut rng).expect("valid");
        let x: Vec<f32> = (0..batch * input)
            .map(|_| rng.random_range(-1.0..1.0))
            .collect();
        let r: Vec<f32> = (0..batch * 2)
            .map(|_| rng.random_range(-1.0..1.0))
            .collect();
        let mut cache = MlpCache::default();
        net.forward(&x, batch, &mut cache);
        let mut grads = vec![0.0; net.n_params()];
        let mut gx = vec![0.0; x.len()];
        net.backward(&x, &mut cache, &r, &mut grads, Some(&mut gx));
        let mut params = net.params.clone();
        assert_gradient(
            &format!("{acts:?} param"),
            &mut params,
            &grads,
            1e-3,
            2e-3,
            |p| {
                net.params.copy_from_slice(p);
                loss(&net, &x, batch, &r)
            },
        );
        net.params.copy_from_slice(&params);
        assert_gradient(
            &format!("{acts:?} input"),
            &mut x.clone(),
            &gx,
            1e-3,
            2e-3,
            |xp| loss(&net, xp, batch, &r),
        );
    }

    #[test]
    fn gradients_match_finite_differences_for_every_activation() {
        use Activation::*;
        check(&[Tanh, Tanh]);
        check(&[Sigmoid, Linear]);
        check(&[Relu, Relu, Tanh]);
        check(&[Linear, Sigmoid]);
    }

    #[test]
    fn input_gradient_penalty_matches_finite_differences() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let (input, batch, lambda) = (4, 6, 10.0);
        let mut net = Mlp::new(
            input,
            &[7, 5],
            1,
            &[Activation::Relu, Activation::Relu, Activation::Linear],
            1.0,
            &mut rng,
        )
        .expect("valid");
        let x: Vec<f32> = (0..batch * input)
            .map(|_| rng.random_range(-1.0..1.0))
            .collect();
        // P from ∇_x f by the backward pass (checked against finite differences above),
        // so that only the parameters are differenced here.
        let penalty = |net: &Mlp| -> f64 {
            let mut c = MlpCache::default();
            net.forward(&x, batch, &mut c);
            let mut gx = vec![0.0; x.len()];
            let mut scratch = vec![0.0; net.n_params()];
            net.backward(&x, &mut c, &vec![1.0; batch], &mut scratch, Some(&mut gx));
            gx.chunks_exact(input)
                .map(|g| {
                    let n = g.iter().map(|v| (*v as f64).powi(2)).sum::<f64>().sqrt();
                    (n - 1.0).powi(2)
                })
                .sum::<f64>()
                * lambda as f64
                / batch as f64
        };
        let mut grads = vec![0.0; net.n_params()];
        let p = net
            .input_gradient_penalty(&x, batch, lambda, &mut MlpCache::default(), &mut grads)
            .expect("ReLU net");
        assert!(
            (p as f64 - penalty(&net)).abs() < 1e-3 * penalty(&net).max(1.0),
            "{p}"
        );
        // Biases get no gradient; the weights' matches finite differences.
        let mut params = net.params.clone();
        assert_gradient("penalty", &mut params, &grads, 1e-3, 5e-3, |q| {
            net.params.copy_from_slice(q);
            penalty(&net)
        });
        // Refused: a tanh layer (not piecewise linear), two outputs.
        let tanh = Mlp::new(
            3,
            &[4],
            1,
            &[Activation::Tanh, Activation::Linear],
            1.0,
            &mut rng,
        )
        .expect("valid");
        let mut g = vec![0.0; tanh.n_params()];
        assert!(
            tanh.input_gradient_penalty(&[0.0; 3], 1, 1.0, &mut MlpCache::default(), &mut g)
                .is_err()
        );
    }

    #[test]
    fn backward_accumulates() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let net = Mlp::new(
            3,
            &[4],
            1,
            &[Activation::Tanh, Activation::Linear],
            1.0,
            &mut rng,
        )
        .expect("valid");
        let x = [0.1, -0.2, 0.3];
        let mut c = MlpCache::default();
        let mut once = vec![0.0; net.n_params()];
        net.forward(&x, 1, &mut c);
        net.backward(&x, &mut c, &[1.0], &mut once, None);
        let mut twice = vec![0.0; net.n_params()];
        for _ in 0..2 {
            net.forward(&x, 1, &mut c);
            net.backward(&x, &mut c, &[1.0], &mut twice, None);
        }
        for (a, b) in once.iter().zip(&twice) {
            assert!((2.0 * a - b).abs() < 1e-6);
        }
    }

    #[test]
    fn bad_shapes_are_refused() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        assert!(Mlp::new(3, &[4], 1, &[Activation::Tanh], 1.0, &mut rng).is_err());
        assert!(
            Mlp::new(
                3,
                &[0],
                1,
                &[Activation::Tanh, Activation::Linear],
                1.0,
                &mut rng
            )
            .is_err()
        );
    }
}
