//! One flat parameter vector over a model's networks, for gradient checks against
//! finite differences and for anything that treats a model as one vector.

use crate::error::{RewardError, check_len};

/// A model whose parameters are the concatenation of its networks' parameter
/// slices, in a fixed order (the flat layout).
pub trait ParamVector {
    /// Each network's parameters, in the flat layout's order.
    fn param_parts(&self) -> Vec<&[f32]>;

    /// The same slices, writable.
    fn param_parts_mut(&mut self) -> Vec<&mut [f32]>;

    /// All parameters, concatenated in the flat layout.
    fn params_flat(&self) -> Vec<f32> {
        self.param_parts().concat()
    }

    /// Overwrites all parameters from the flat layout.
    fn set_params_flat(&mut self, flat: &[f32]) -> Result<(), RewardError> {
        let want = self.param_parts().iter().map(|p| p.len()).sum();
        check_len("set_params_flat", flat.len(), want)?;
        let mut rest = flat;
        for part in self.param_parts_mut() {
            let (now, later) = rest.split_at(part.len());
            part.copy_from_slice(now);
            rest = later;
        }
        Ok(())
    }
}
