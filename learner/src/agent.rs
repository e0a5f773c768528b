//! The agent PPO trains and policy files store: policy, value function and the
//! observation normalizer they both read through.

use darl_nn::{Activation, GaussianPolicy, Mlp, MlpCache, NnError, RunningNorm};
use darl_protocol::{CodecError, FileKind, read_file, write_file};
use rand::Rng;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Policy, value head and observation normalizer.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Agent {
    /// `π(a|s)` on normalized observations.
    pub policy: GaussianPolicy,
    /// `V(s)` on normalized observations: hidden ReLU layers, linear output.
    pub value: Mlp,
    /// Running observation statistics.
    pub obs_norm: RunningNorm,
}

impl Agent {
    /// A fresh agent with the given hidden widths for both networks.
    pub fn new(
        obs_dim: usize,
        act_dim: usize,
        hidden: &[usize],
        init_log_std: f32,
        rng: &mut impl Rng,
    ) -> Result<Self, NnError> {
        let acts = Activation::relu_then(hidden.len(), Activation::Linear);
        Ok(Self {
            policy: GaussianPolicy::new(obs_dim, act_dim, hidden, init_log_std, rng)?,
            value: Mlp::new(obs_dim, hidden, 1, &acts, 1.0, rng)?,
            obs_norm: RunningNorm::new(obs_dim),
        })
    }

    /// Checks a (possibly deserialized) agent for `obs_dim` → `act_dim`: the policy
    /// ([`GaussianPolicy::check`]), a value net `obs_dim → 1` and the normalizer.
    pub fn check(&self, obs_dim: usize, act_dim: usize) -> Result<(), NnError> {
        self.policy.check(obs_dim, act_dim)?;
        self.value
            .check(obs_dim, 1)
            .map_err(|e| NnError::Shape(format!("value net: {e}")))?;
        self.obs_norm.check(obs_dim)
    }

    /// Deterministic actions (the policy means) for raw observations `[batch, obs_dim]`.
    pub fn act_deterministic(
        &self,
        obs: &[f32],
        batch: usize,
        cache: &mut MlpCache,
        norm_buf: &mut Vec<f32>,
        out: &mut [f32],
    ) {
        norm_buf.resize(obs.len(), 0.0);
        self.obs_norm.normalize(obs, norm_buf);
        out.copy_from_slice(self.policy.mean(norm_buf, batch, cache));
    }
}

/// What a policy file holds: the agent plus where it came from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PolicyFile {
    /// Task name the agent was trained on.
    pub task: String,
    /// Observation width.
    pub obs_dim: usize,
    /// Action width.
    pub act_dim: usize,
    /// The policy, its value net and its observation normalizer.
    pub agent: Agent,
    /// Free-form provenance (command, seed, iterations, git commit).
    pub provenance: Provenance,
}

/// Where an artifact came from.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Provenance {
    /// The command line that produced it.
    pub command: String,
    /// Random seed (envs, networks, samples).
    pub seed: u64,
    /// PPO iterations trained.
    pub iterations: u32,
    /// Env steps trained.
    pub env_steps: u64,
    /// Git commit of the code, when known.
    pub commit: String,
}

impl PolicyFile {
    /// Saves with the codec's header and checksum.
    pub fn save(&self, path: &Path) -> Result<(), CodecError> {
        write_file(path, FileKind::Policy, self)
    }

    /// Loads and checks a policy file.
    pub fn load(path: &Path) -> Result<Self, CodecError> {
        let f: Self = read_file(path, FileKind::Policy)?;
        f.agent
            .check(f.obs_dim, f.act_dim)
            .map_err(|e| CodecError::Body {
                path: path.into(),
                why: format!(
                    "the agent does not fit the file's obs {} / act {}: {e}",
                    f.obs_dim, f.act_dim
                ),
            })?;
        Ok(f)
    }
}
