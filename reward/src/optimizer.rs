//! RMSProp over a discriminator's nets (the paper's discriminator optimizer).

use crate::error::check_len;
use crate::{Discriminator, RewardError};
use darl_nn::RmsProp;
use serde::{Deserialize, Serialize};

/// One RMSProp state per net of a [`Discriminator`] (head, then encoders), stepping
/// from a gradient in the discriminator's flat layout.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DiscriminatorOptimizer {
    parts: Vec<RmsProp>,
    /// Parameter count of each part (the step refuses another discriminator's shape).
    sizes: Vec<usize>,
}

impl DiscriminatorOptimizer {
    /// RMSProp (PyTorch defaults: alpha 0.99, eps 1e-8) with learning rate `lr` for
    /// every net of `disc`; the paper uses [`crate::paper::DISCRIMINATOR_LR`].
    pub fn new(disc: &Discriminator, lr: f32) -> Self {
        let sizes: Vec<usize> = disc.param_parts().iter().map(|p| p.len()).collect();
        Self {
            parts: sizes.iter().map(|&n| RmsProp::new(n, lr)).collect(),
            sizes,
        }
    }

    /// One step with `grads` (flat layout, `disc.n_params()`).
    pub fn step(&mut self, disc: &mut Discriminator, grads: &[f32]) -> Result<(), RewardError> {
        check_len("DiscriminatorOptimizer grads", grads.len(), disc.n_params())?;
        let parts = disc.param_parts_mut();
        if parts.len() != self.sizes.len()
            || parts.iter().zip(&self.sizes).any(|(p, &n)| p.len() != n)
        {
            return Err(RewardError::Shape(
                "DiscriminatorOptimizer built for another discriminator".into(),
            ));
        }
        let mut rest = grads;
        for (p, o) in parts.into_iter().zip(&mut self.parts) {
            let (g, later) = rest.split_at(p.len());
            o.step(p, g);
            rest = later;
        }
        Ok(())
    }
}
