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

    /// The output (`[batch, out]`) of `x` (`[batch, in]`).
    ///
    /// `then` is the network the caller runs next on this thread, if known. When it has
    /// as many layers, each layer here pulls the same layer of `then` into L2 while it
    /// computes (same size, same time to do it: a member of a large ensemble finds its
    /// weights in L2, prefetched while the previous member ran); otherwise each layer
    /// prefetches the next one's weights and the last one `then`'s first. See
    /// [`DenseLayer::forward`].
    ///
    /// # Panics
    /// If `x` is not `[batch, in]` (a programming error: callers check inputs first).
    pub fn forward<'c>(
        &self,
        x: &[f32],
        batch: usize,
        cache: &'c mut FrozenCache,
        then: Option<&FrozenMlp>,
    ) -> &'c [f32] {
        assert_eq!(
            x.len(),
            batch * self.input_dim(),
            "FrozenMlp::forward: input shape"
        );
        let same_depth = then.filter(|t| t.layers.len() == self.layers.len());
        let [cur, out] = &mut cache.bufs;
        for (l, layer) in self.layers.iter().enumerate() {
            out.resize(batch * layer.output_dim(), 0.0);
            let input: &[f32] = if l == 0 { x } else { cur };
            let prefetch = match (same_depth, self.layers.get(l + 1)) {
                (Some(t), _) => t.layers[l].weights(),
                (None, Some(next)) => next.weights(),
                (None, None) => then.map_or(&[][..], |t| t.layers[0].weights()),
            };
            layer.forward(input, batch, out, prefetch);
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
            let got = frozen.forward(&x, batch, &mut cache, None).to_vec();
            assert_eq!(got, want, "{input} -> {hidden:?} -> {out}");
            // Prefetching another net (same depth or not) changes nothing.
            let other_acts = Activation::relu_then(1, Activation::Linear);
            let other =
                FrozenMlp::new(&Mlp::new(5, &[16], 8, &other_acts, 1.0, &mut rng).expect("mlp"));
            for then in [&frozen, &other] {
                let got = frozen.forward(&x, batch, &mut cache, Some(then));
                assert_eq!(got, &want[..], "{input} -> {hidden:?} -> {out}, then");
            }
        }
    }
}
