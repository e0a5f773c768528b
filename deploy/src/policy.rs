//! Where actions come from in `rollout`, `render` and `bench`: a built-in policy or a
//! trained policy file (its deterministic actions).

use anyhow::{Context, Result, ensure};
use darl_learner::{Agent, PolicyFile};
use darl_nn::MlpCache;
use darl_sim::Task;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::PathBuf;
use std::str::FromStr;

/// `zero`, `random`, or the path of a policy file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum PolicySpec {
    /// All-zero torques.
    Zero,
    /// Uniform random actions in [-1, 1].
    Random,
    /// A trained policy's deterministic actions.
    File(PathBuf),
}

impl FromStr for PolicySpec {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Ok(match s {
            "zero" => Self::Zero,
            "random" => Self::Random,
            path => Self::File(path.into()),
        })
    }
}

impl PolicySpec {
    /// A short name for summaries.
    pub fn name(&self) -> String {
        match self {
            Self::Zero => "zero".into(),
            Self::Random => "random".into(),
            Self::File(p) => p.display().to_string(),
        }
    }
}

/// Loads a policy file and checks that it was trained on `task`'s dimensions.
pub fn load_for(task: Task, path: &std::path::Path) -> Result<PolicyFile> {
    let f = PolicyFile::load(path).with_context(|| format!("loading policy {}", path.display()))?;
    ensure!(
        f.obs_dim == task.obs_dim() && f.act_dim == task.act_dim(),
        "{} was trained on {} ({} obs, {} actions), not on {task} ({} obs, {} actions)",
        path.display(),
        f.task,
        f.obs_dim,
        f.act_dim,
        task.obs_dim(),
        task.act_dim()
    );
    Ok(f)
}

enum Kind {
    Zero,
    Random(Box<ChaCha8Rng>),
    Agent {
        agent: Box<Agent>,
        cache: MlpCache,
        norm: Vec<f32>,
    },
}

/// Produces action batches for observations.
pub struct Actor {
    kind: Kind,
    act_dim: usize,
}

impl Actor {
    /// An actor for `spec` on `task`; random actions are drawn from a stream of `seed`.
    pub fn new(spec: &PolicySpec, task: Task, seed: u64) -> Result<Self> {
        let kind = match spec {
            PolicySpec::Zero => Kind::Zero,
            PolicySpec::Random => {
                let mut rng = ChaCha8Rng::seed_from_u64(seed);
                // A separate stream from the env's reset noise drawn from the same seed.
                rng.set_stream(7);
                Kind::Random(Box::new(rng))
            }
            PolicySpec::File(path) => {
                let f = load_for(task, path)?;
                Kind::Agent {
                    agent: Box::new(f.agent),
                    cache: MlpCache::default(),
                    norm: Vec::new(),
                }
            }
        };
        Ok(Self {
            kind,
            act_dim: task.act_dim(),
        })
    }

    /// Writes actions for `obs` (`[batch, obs_dim]`) into `out` (`[batch, act_dim]`).
    pub fn act(&mut self, obs: &[f32], out: &mut [f32]) {
        let batch = out.len() / self.act_dim;
        match &mut self.kind {
            Kind::Zero => out.fill(0.0),
            Kind::Random(rng) => out
                .iter_mut()
                .for_each(|a| *a = rng.random_range(-1.0..=1.0)),
            Kind::Agent { agent, cache, norm } => {
                agent.act_deterministic(obs, batch, cache, norm, out)
            }
        }
    }
}
