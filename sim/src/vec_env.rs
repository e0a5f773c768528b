//! N envs stepped together from one action batch, with auto-reset.

use crate::{DynamicsParams, Env, EnvSnapshot, RewardTerms, SimError, Task, flat_len};

/// A vector env's state: its task and dynamics (checked on restore) and each env's
/// replayable episode.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct VecEnvSnapshot {
    /// Task name.
    pub task: String,
    /// `[n, flat_len]` dynamics parameters.
    pub params_flat: Vec<f32>,
    /// One per env.
    pub envs: Vec<EnvSnapshot>,
}

/// N envs of one task, stepped together into preallocated, row-major buffers.
///
/// When an env's episode ends during [`VecEnv::step`], its terminal observation is
/// copied to [`VecEnv::final_obs`] (the `s'` of that transition) and the env is reset
/// from its own RNG stream, so [`VecEnv::obs`] always holds the observation to act on.
pub struct VecEnv {
    envs: Vec<Env>,
    task: Task,
    /// `[n, obs_dim]`: observation to act on next.
    obs: Vec<f32>,
    /// `[n, obs_dim]`: for envs whose episode just ended, the last observation of it.
    final_obs: Vec<f32>,
    /// `[n]` per-step outputs.
    rewards: Vec<f32>,
    terms: Vec<RewardTerms>,
    terminated: Vec<bool>,
    truncated: Vec<bool>,
    nonfinite: Vec<bool>,
    /// `[n]` running return and length of the current episode; for envs that just
    /// finished, `finished_*` holds the completed episode's values.
    ep_return: Vec<f32>,
    ep_len: Vec<u32>,
    finished_return: Vec<f32>,
    finished_len: Vec<u32>,
    /// `[n, flat_len]`: each env's dynamics parameters in the wire layout.
    params_flat: Vec<f32>,
}

impl VecEnv {
    /// Wraps built envs; they must all run the same task.
    pub fn new(envs: Vec<Env>) -> Result<Self, SimError> {
        let Some(first) = envs.first() else {
            return Err(SimError::InvalidParam(
                "a vector env needs at least one env".into(),
            ));
        };
        let task = first.task();
        if let Some(e) = envs.iter().find(|e| e.task() != task) {
            return Err(SimError::InvalidParam(format!(
                "all envs of a vector env must run one task: found {} and {}",
                task,
                e.task()
            )));
        }
        let n = envs.len();
        let od = task.obs_dim();
        let fl = flat_len(task.n_joints());
        let mut params_flat = vec![0.0; n * fl];
        for (e, row) in envs.iter().zip(params_flat.chunks_mut(fl)) {
            e.dynamics().write_flat(task.n_joints(), row);
        }
        Ok(Self {
            envs,
            task,
            obs: vec![0.0; n * od],
            final_obs: vec![0.0; n * od],
            rewards: vec![0.0; n],
            terms: vec![RewardTerms::default(); n],
            terminated: vec![false; n],
            truncated: vec![false; n],
            nonfinite: vec![false; n],
            ep_return: vec![0.0; n],
            ep_len: vec![0; n],
            finished_return: vec![0.0; n],
            finished_len: vec![0; n],
            params_flat,
        })
    }

    /// Builds one env per entry of `params` (e.g. a [`crate::TransferTask`] sample).
    pub fn from_params(task: Task, params: &[DynamicsParams]) -> Result<Self, SimError> {
        let envs = params
            .iter()
            .map(|p| crate::EnvBuilder::new(task).dynamics(p.clone()).build())
            .collect::<Result<Vec<_>, _>>()?;
        Self::new(envs)
    }

    /// Number of envs.
    pub fn len(&self) -> usize {
        self.envs.len()
    }

    /// Always false: a vector env has at least one env.
    pub fn is_empty(&self) -> bool {
        self.envs.is_empty()
    }

    /// The task all envs run.
    pub fn task(&self) -> Task {
        self.task
    }

    /// Resets every env; env `i` is seeded with a value derived from `(seed, i)`.
    pub fn reset(&mut self, seed: u64) -> Result<(), SimError> {
        let od = self.task.obs_dim();
        for (i, (env, obs)) in self
            .envs
            .iter_mut()
            .zip(self.obs.chunks_mut(od))
            .enumerate()
        {
            env.reset(env_seed(seed, i), obs)?;
        }
        self.ep_return.fill(0.0);
        self.ep_len.fill(0);
        Ok(())
    }

    /// Every env's current episode, replayable by [`VecEnv::restore`].
    pub fn snapshot(&self) -> Result<VecEnvSnapshot, SimError> {
        Ok(VecEnvSnapshot {
            task: self.task.name().into(),
            params_flat: self.params_flat.clone(),
            envs: self
                .envs
                .iter()
                .map(|e| e.snapshot().ok_or(SimError::NeedsReset))
                .collect::<Result<_, _>>()?,
        })
    }

    /// Puts every env back into the state of `snap`, which must come from a vector
    /// env of the same task, size and dynamics.
    pub fn restore(&mut self, snap: &VecEnvSnapshot) -> Result<(), SimError> {
        if snap.task != self.task.name() || snap.envs.len() != self.envs.len() {
            return Err(SimError::InvalidParam(format!(
                "snapshot of {} {} envs for a vector env of {} {} envs",
                snap.envs.len(),
                snap.task,
                self.envs.len(),
                self.task
            )));
        }
        if snap.params_flat != self.params_flat {
            return Err(SimError::InvalidParam(
                "snapshot was taken with other dynamics parameters".into(),
            ));
        }
        let od = self.task.obs_dim();
        for (i, e) in snap.envs.iter().enumerate() {
            let obs = &mut self.obs[i * od..(i + 1) * od];
            self.ep_return[i] = self.envs[i].restore(e, obs)?;
            self.ep_len[i] = (e.actions.len() / self.task.act_dim()) as u32;
        }
        Ok(())
    }

    /// Steps every env with its row of `actions` (`[n, act_dim]`, row-major).
    ///
    /// All actions are checked before any env moves: on error no env has stepped.
    pub fn step(&mut self, actions: &[f32]) -> Result<(), SimError> {
        let (od, ad) = (self.task.obs_dim(), self.task.act_dim());
        if actions.len() != self.envs.len() * ad {
            return Err(SimError::ActionLength {
                task: self.task.name().into(),
                expected: self.envs.len() * ad,
                got: actions.len(),
            });
        }
        if let Some((index, &value)) = actions.iter().enumerate().find(|(_, a)| !a.is_finite()) {
            return Err(SimError::NonFiniteAction { index, value });
        }
        for i in 0..self.envs.len() {
            let obs = &mut self.obs[i * od..(i + 1) * od];
            let out = self.envs[i].step(&actions[i * ad..(i + 1) * ad], obs)?;
            self.rewards[i] = out.reward;
            self.terms[i] = out.terms;
            self.terminated[i] = out.terminated;
            self.truncated[i] = out.truncated;
            self.nonfinite[i] = out.nonfinite;
            self.ep_return[i] += out.reward;
            self.ep_len[i] += 1;
            if out.terminated || out.truncated {
                self.final_obs[i * od..(i + 1) * od].copy_from_slice(obs);
                self.finished_return[i] = self.ep_return[i];
                self.finished_len[i] = self.ep_len[i];
                self.ep_return[i] = 0.0;
                self.ep_len[i] = 0;
                self.envs[i].reset_next(obs)?;
            }
        }
        Ok(())
    }

    /// `[n, obs_dim]` observations to act on.
    pub fn obs(&self) -> &[f32] {
        &self.obs
    }
    /// `[n, obs_dim]` terminal observations, valid for rows where `done(i)`.
    pub fn final_obs(&self) -> &[f32] {
        &self.final_obs
    }
    /// `[n]` rewards of the last step.
    pub fn rewards(&self) -> &[f32] {
        &self.rewards
    }
    /// `[n]` reward terms of the last step.
    pub fn reward_terms(&self) -> &[RewardTerms] {
        &self.terms
    }
    /// `[n]` terminated flags of the last step.
    pub fn terminated(&self) -> &[bool] {
        &self.terminated
    }
    /// `[n]` truncated flags of the last step.
    pub fn truncated(&self) -> &[bool] {
        &self.truncated
    }
    /// `[n]` non-finite-state flags of the last step.
    pub fn nonfinite(&self) -> &[bool] {
        &self.nonfinite
    }
    /// Whether env `i` finished an episode in the last step.
    pub fn done(&self, i: usize) -> bool {
        self.terminated[i] || self.truncated[i]
    }
    /// Return and length of the episode env `i` finished in the last step (if `done(i)`).
    pub fn finished_episode(&self, i: usize) -> Option<(f32, u32)> {
        self.done(i)
            .then(|| (self.finished_return[i], self.finished_len[i]))
    }
    /// `[n, flat_len(n_joints)]` dynamics parameters, `[gravity, mass, friction, damping..]`.
    pub fn params_flat(&self) -> &[f32] {
        &self.params_flat
    }
    /// The envs.
    pub fn envs(&self) -> &[Env] {
        &self.envs
    }
}

/// SplitMix64 of `(seed, i)`: well-spread, independent per-env seeds.
pub fn env_seed(seed: u64, i: usize) -> u64 {
    let mut z = seed
        ^ (i as u64)
            .wrapping_add(1)
            .wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}
