//! A [`Discriminator`] frozen for inference: its networks as [`FrozenMlp`]s, weights
//! laid out for the layer kernel once (what the reward server evaluates per query).

use crate::Discriminator;
use darl_nn::{FrozenCache, FrozenMlp};

/// The forward pass of a [`Discriminator`] only, with the same logits bit for bit.
#[derive(Debug, Clone, PartialEq)]
pub struct FrozenDiscriminator {
    obs_dim: usize,
    act_dim: usize,
    /// `(E_s, E_a)`.
    encoders: Option<(FrozenMlp, FrozenMlp)>,
    head: FrozenMlp,
    state_only: bool,
}

/// Scratch of [`FrozenDiscriminator::logits`].
#[derive(Debug, Default, Clone)]
pub struct FrozenDiscriminatorCache {
    state: FrozenCache,
    action: FrozenCache,
    head: FrozenCache,
    /// `[B, z_dim]`.
    z: Vec<f32>,
}

impl FrozenDiscriminator {
    /// The frozen copy of `d`.
    pub fn new(d: &Discriminator) -> Self {
        Self {
            obs_dim: d.obs_dim(),
            act_dim: d.act_dim(),
            encoders: d
                .state_encoder()
                .zip(d.action_encoder())
                .map(|(s, a)| (FrozenMlp::new(s), FrozenMlp::new(a))),
            head: FrozenMlp::new(d.head()),
            state_only: d.is_state_only(),
        }
    }

    /// Logits `[batch]` of `obs` (`[batch, obs_dim]`, normalized) and `act`
    /// (`[batch, act_dim]`), as [`Discriminator::forward`] computes them. `then` is the
    /// discriminator the caller runs next on this thread, if known: each network
    /// prefetches its counterpart's weights layer by layer (see [`FrozenMlp::forward`]).
    ///
    /// # Panics
    /// If the inputs are not of those shapes (callers check them first).
    pub fn logits<'c>(
        &self,
        obs: &[f32],
        act: &[f32],
        batch: usize,
        cache: &'c mut FrozenDiscriminatorCache,
        then: Option<&FrozenDiscriminator>,
    ) -> &'c [f32] {
        assert!(
            obs.len() == batch * self.obs_dim && act.len() == batch * self.act_dim,
            "FrozenDiscriminator::logits: input shape"
        );
        let z: &[f32] = match &self.encoders {
            Some((state, action)) => {
                let then_enc = then.and_then(|t| t.encoders.as_ref());
                let s = state.forward(obs, batch, &mut cache.state, then_enc.map(|e| &e.0));
                let a = action.forward(act, batch, &mut cache.action, then_enc.map(|e| &e.1));
                let (zs, za) = (state.output_dim(), action.output_dim());
                cache.z.clear();
                for (sr, ar) in s.chunks_exact(zs).zip(a.chunks_exact(za)) {
                    cache.z.extend_from_slice(sr);
                    cache.z.extend_from_slice(ar);
                }
                &cache.z
            }
            None if self.state_only => obs,
            None => {
                cache.z.clear();
                for (o, a) in obs
                    .chunks_exact(self.obs_dim)
                    .zip(act.chunks_exact(self.act_dim))
                {
                    cache.z.extend_from_slice(o);
                    cache.z.extend_from_slice(a);
                }
                &cache.z
            }
        };
        self.head
            .forward(z, batch, &mut cache.head, then.map(|t| &t.head))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{DiscriminatorCache, DiscriminatorConfig};
    use rand::SeedableRng;

    #[test]
    fn frozen_logits_equal_the_discriminator_forward() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let (od, ad, batch) = (11, 3, 70);
        let obs: Vec<f32> = (0..batch * od).map(|i| (i as f32 * 0.3).sin()).collect();
        let act: Vec<f32> = (0..batch * ad).map(|i| (i as f32 * 0.7).cos()).collect();
        for cfg in [
            DiscriminatorConfig::darl(),
            DiscriminatorConfig::gail(),
            DiscriminatorConfig::state_only(&[64, 64]),
        ] {
            let d = Discriminator::new(od, ad, &cfg, &mut rng).expect("discriminator");
            let mut cache = DiscriminatorCache::default();
            d.forward(&obs, &act, batch, &mut cache).expect("forward");
            let mut fc = FrozenDiscriminatorCache::default();
            let frozen = FrozenDiscriminator::new(&d);
            let got = frozen.logits(&obs, &act, batch, &mut fc, None).to_vec();
            assert_eq!(got, cache.logits(), "{cfg:?}");
            let got = frozen.logits(&obs, &act, batch, &mut fc, Some(&frozen));
            assert_eq!(got, cache.logits(), "{cfg:?}, then");
        }
    }
}
