//! An [`Mlp`] frozen for inference: its layers as [`DenseLayer`]s, weights laid out
//! for the kernel once instead of on every forward pass.

use crate::{DenseLayer, Mlp};

/// A copy of an [`Mlp`] that only runs forward (what the reward server evaluates,
/// hundreds of members per query). Outputs agree with [`Mlp::forward`] bit for bit
/// (the same kernel runs the same sums).
#[derive(Debug, Clone, PartialEq)]
pub struct FrozenMlp {
    layers: Vec<DenseLayer>,
}

/// Scratch of [`FrozenMlp::forward`]: two buffers the layers write in turn.
#[derive(Debug, Default, Clone)]
pub struct FrozenCache {
    bufs: [Vec<f32>; 2],
}

impl FrozenMlp {
    /// The frozen copy of `mlp`.
    pub fn new(mlp: &Mlp) -> Self {
        let layers = (0..mlp.sizes().len() - 1)
            .map(|l| {
                let (w, b, act) = mlp.layer_params(l);
                let (k, n) = (mlp.sizes()[l], mlp.sizes()[l + 1]);
                DenseLayer::new(w, k, n, b, act)
                    .expect("an Mlp's layers have consistent shapes by construction")
            })
            .collect();
        Self { layers }
    }

    /// Input width.
    pub fn input_dim(&self) -> usize {
        self.layers[0].input_dim()
    }

    /// Output width.
    pub fn output_dim(&self) -> usize {
        self.layers[self.layers.len() - 1].output_dim()
    }

    /// The first layer's weights (a caller's `next` when this net runs next).
    pub fn first_weights(&self) -> &[f32] {
        self.layers[0].weights()
    }

    /// The output (`[batch, out]`) of `x` (`[batch, in]`). Each layer prefetches the
    /// next one's weights, the last one `next` (what the caller runs next; `&[]` for
    /// none): see [`DenseLayer::forward`].
    ///
    /// # Panics
    /// If `x` is not `[batch, in]` (a programming error: callers check inputs first).
    pub fn forward<'c>(
        &self,
        x: &[f32],
        batch: usize,
        cache: &'c mut FrozenCache,
        next: &[f32],
    ) -> &'c [f32] {
        assert_eq!(
            x.len(),
            batch * self.input_dim(),
            "FrozenMlp::forward: input shape"
        );
        let [cur, out] = &mut cache.bufs;
        for (l, layer) in self.layers.iter().enumerate() {
            out.resize(batch * layer.output_dim(), 0.0);
            let input: &[f32] = if l == 0 { x } else { cur };
            let after = self.layers.get(l + 1).map_or(next, |n| n.weights());
            layer.forward(input, batch, out, after);
            std::mem::swap(cur, out);
        }
        &cache.bufs[0]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Activation, MlpCache};
    use rand::SeedableRng;

    #[test]
    fn frozen_forward_equals_the_mlp_forward() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        for (input, hidden, out, last) in [
            (11, vec![128, 128], 32, Activation::Tanh),
            (40, vec![128, 128], 1, Activation::Linear),
            (3, vec![64], 3, Activation::Linear),
        ] {
            let acts = Activation::relu_then(hidden.len(), last);
            let mlp = Mlp::new(input, &hidden, out, &acts, 1.0, &mut rng).expect("mlp");
            let batch = 37;
            let x: Vec<f32> = (0..batch * input).map(|i| (i as f32 * 0.3).sin()).collect();
            let want = mlp.forward(&x, batch, &mut MlpCache::default()).to_vec();
            let frozen = FrozenMlp::new(&mlp);
            assert_eq!((frozen.input_dim(), frozen.output_dim()), (input, out));
            let mut cache = FrozenCache::default();
            let got = frozen.forward(&x, batch, &mut cache, &[]);
            assert_eq!(got, &want[..], "{input} -> {hidden:?} -> {out}");
        }
    }
}
