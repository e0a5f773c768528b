//! The built-in action sources of `rollout`, `render` and `bench` (trained policies come later).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::str::FromStr;

/// A built-in policy.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BuiltinPolicy {
    /// All-zero torques.
    Zero,
    /// Uniform random actions in [-1, 1].
    Random,
}

impl FromStr for BuiltinPolicy {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "zero" => Ok(Self::Zero),
            "random" => Ok(Self::Random),
            other => Err(format!("unknown policy '{other}' (use zero or random)")),
        }
    }
}

/// Fills action batches for a built-in policy from a seeded stream.
pub struct ActionSource {
    policy: BuiltinPolicy,
    rng: ChaCha8Rng,
}

impl ActionSource {
    /// A source for `policy` seeded with `seed`.
    pub fn new(policy: BuiltinPolicy, seed: u64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        // A separate stream from the env's reset noise drawn from the same seed.
        rng.set_stream(7);
        Self { policy, rng }
    }

    /// Writes the next actions into `out` (any length: one or many envs).
    pub fn fill(&mut self, out: &mut [f32]) {
        match self.policy {
            BuiltinPolicy::Zero => out.fill(0.0),
            BuiltinPolicy::Random => out
                .iter_mut()
                .for_each(|a| *a = self.rng.random_range(-1.0..=1.0)),
        }
    }
}
