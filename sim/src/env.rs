//! One locomotion env: a task, its dynamics, an episode clock and a seeded RNG.

use crate::ant::AntRobot;
use crate::humanoid::HumanoidRobot;
use crate::planar::{PlanarModel, PlanarRobot};
use crate::task::{MAX_EPISODE_STEPS, Robot, Task, Variant};
use crate::{DynamicsParams, SimError, models};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

/// The reward of one step, term by term (Gymnasium v4 names).
///
/// `reward = forward + healthy - ctrl_cost - energy_cost`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct RewardTerms {
    /// Forward velocity along x, `w Δx / dt`: of the torso frame (Humanoid: of the
    /// centre of mass, `w` = 1.25; else `w` = 1).
    pub forward: f32,
    /// Alive bonus (1 per step; 5 for Humanoid; 0 for HalfCheetah).
    pub healthy: f32,
    /// `w ‖ctrl‖²` with the task's v4 weight, on the clipped action's control
    /// (`ctrl = Task::ctrl_range × action`).
    pub ctrl_cost: f32,
    /// `3 ‖a‖²` for the energy-limited tasks, else 0.
    pub energy_cost: f32,
}

impl RewardTerms {
    /// The step reward.
    pub fn total(&self) -> f32 {
        self.forward + self.healthy - self.ctrl_cost - self.energy_cost
    }
}

/// What one `step` returns besides the observation.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct StepOutcome {
    /// The step reward, `terms.total()`.
    pub reward: f32,
    /// The reward's terms.
    pub terms: RewardTerms,
    /// The episode ended in a terminal state (fell, or state became non-finite): do not bootstrap.
    pub terminated: bool,
    /// The episode hit the step limit in a non-terminal state: bootstrap from the last observation.
    pub truncated: bool,
    /// The physics state became NaN or infinite; non-finite observation entries were
    /// replaced by 0 and the reward terms by 0. Implies `terminated`.
    pub nonfinite: bool,
}

/// Builds an [`Env`] for a task with given dynamics.
///
/// ```
/// use darl_sim::{EnvBuilder, DynamicsParams, Task};
/// let task: Task = "hopper".parse().unwrap();
/// let mut env = EnvBuilder::new(task)
///     .dynamics(DynamicsParams { gravity_scale: 1.5, ..Default::default() })
///     .build()
///     .unwrap();
/// let mut obs = vec![0.0; task.obs_dim()];
/// env.reset(7, &mut obs).unwrap();
/// let out = env.step(&[0.0; 3], &mut obs).unwrap();
/// assert!(!out.truncated);
/// ```
#[derive(Debug, Clone)]
pub struct EnvBuilder {
    task: Task,
    dynamics: DynamicsParams,
    max_episode_steps: u32,
    reset_noise: f32,
}

impl EnvBuilder {
    /// Original dynamics, episodes of up to [`MAX_EPISODE_STEPS`].
    pub fn new(task: Task) -> Self {
        Self {
            task,
            dynamics: DynamicsParams::default(),
            max_episode_steps: MAX_EPISODE_STEPS,
            reset_noise: 1.0,
        }
    }

    /// Multiplies the task's reset noise (1: Gymnasium's; 0: every episode starts
    /// at the model's exact initial state). The noise is drawn either way, so the
    /// env's random stream does not depend on it.
    pub fn reset_noise(mut self, scale: f32) -> Self {
        self.reset_noise = scale;
        self
    }

    /// Sets the dynamics multipliers.
    pub fn dynamics(mut self, dynamics: DynamicsParams) -> Self {
        self.dynamics = dynamics;
        self
    }

    /// Sets the truncation limit (must be > 0).
    pub fn max_episode_steps(mut self, steps: u32) -> Self {
        self.max_episode_steps = steps;
        self
    }

    /// Validates the parameters and builds the env (not yet reset).
    pub fn build(self) -> Result<Env, SimError> {
        self.dynamics.validate(self.task.n_joints())?;
        if self.max_episode_steps == 0 {
            return Err(SimError::InvalidParam(
                "max_episode_steps must be > 0".into(),
            ));
        }
        if !(self.reset_noise.is_finite() && self.reset_noise >= 0.0) {
            return Err(SimError::InvalidParam(format!(
                "reset noise scale {} must be finite and >= 0",
                self.reset_noise
            )));
        }
        let planar = match self.task.robot {
            Robot::Hopper => Some(models::hopper()),
            Robot::Walker2d => Some(models::walker2d()),
            Robot::HalfCheetah => Some(models::halfcheetah()),
            Robot::Ant | Robot::Humanoid => None,
        };
        Ok(Env {
            task: self.task,
            dynamics: self.dynamics,
            max_episode_steps: self.max_episode_steps,
            reset_noise: self.reset_noise,
            planar,
            body: None,
            rng: ChaCha8Rng::seed_from_u64(0),
            t: 0,
            done: true,
            action: vec![0.0; self.task.act_dim()],
            episode_rng: ChaCha8Rng::seed_from_u64(0),
            episode_actions: Vec::new(),
        })
    }
}

enum Body {
    Planar(Box<PlanarRobot>),
    Ant(Box<AntRobot>),
    Humanoid(Box<HumanoidRobot>),
}

impl Body {
    fn qpos(&self) -> &[f32] {
        match self {
            Body::Planar(r) => &r.qpos,
            Body::Ant(r) => &r.qpos,
            Body::Humanoid(r) => &r.qpos,
        }
    }
    fn qvel(&self) -> &[f32] {
        match self {
            Body::Planar(r) => &r.qvel,
            Body::Ant(r) => &r.qvel,
            Body::Humanoid(r) => &r.qvel,
        }
    }
    /// The x whose rate the forward reward pays: the torso frame's, or (Humanoid)
    /// the centre of mass's.
    fn forward_x(&self) -> f32 {
        match self {
            Body::Humanoid(r) => r.center_of_mass().x,
            _ => self.qpos()[0],
        }
    }
}

/// A locomotion env with Gymnasium MuJoCo v4 semantics.
///
/// Actions outside `[-1, 1]` are clipped (the control cost is computed on the clipped
/// action; Humanoid's are then scaled to its ±0.4 ctrlrange, [`Task::ctrl_range`]); NaN or infinite actions are refused with [`SimError::NonFiniteAction`] and
/// leave the state untouched.
pub struct Env {
    task: Task,
    dynamics: DynamicsParams,
    max_episode_steps: u32,
    /// Multiplier on the task's reset noise.
    reset_noise: f32,
    planar: Option<PlanarModel>,
    body: Option<Body>,
    rng: ChaCha8Rng,
    t: u32,
    done: bool,
    /// The clipped action of the current step.
    action: Vec<f32>,
    /// The RNG as it was when the current episode started, and the actions taken in
    /// it since: enough to rebuild the exact state by replay (see [`Env::snapshot`]).
    episode_rng: ChaCha8Rng,
    episode_actions: Vec<f32>,
}

/// A ChaCha8 generator's position, to resume its stream exactly.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct RngState {
    /// ChaCha8 seed of the stream.
    pub seed: [u8; 32],
    /// ChaCha8 stream number.
    pub stream: u64,
    /// Position in the stream (32-bit words).
    pub word_pos: u128,
}

impl RngState {
    /// The state of `rng`.
    pub fn of(rng: &ChaCha8Rng) -> Self {
        Self {
            seed: rng.get_seed(),
            stream: rng.get_stream(),
            word_pos: rng.get_word_pos(),
        }
    }

    /// A generator at this state.
    pub fn to_rng(&self) -> ChaCha8Rng {
        let mut r = ChaCha8Rng::from_seed(self.seed);
        r.set_stream(self.stream);
        r.set_word_pos(self.word_pos);
        r
    }
}

/// An env's state as "episode start + actions since": every episode builds a fresh
/// physics world from the RNG, so replaying the actions reproduces the state bit
/// for bit (no need to serialize rapier's internals).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EnvSnapshot {
    /// The RNG when the current episode started.
    pub episode_rng: RngState,
    /// `[t, act_dim]` actions of the current episode so far, as given to `step`.
    pub actions: Vec<f32>,
}

impl Env {
    /// The task.
    pub fn task(&self) -> Task {
        self.task
    }

    /// The dynamics multipliers of this env.
    pub fn dynamics(&self) -> &DynamicsParams {
        &self.dynamics
    }

    /// Steps taken in the current episode.
    pub fn elapsed_steps(&self) -> u32 {
        self.t
    }

    /// The current episode as a replayable snapshot (None before the first reset or
    /// after a finished episode).
    pub fn snapshot(&self) -> Option<EnvSnapshot> {
        (!self.done && self.body.is_some()).then(|| EnvSnapshot {
            episode_rng: RngState::of(&self.episode_rng),
            actions: self.episode_actions.clone(),
        })
    }

    /// Rebuilds the state of `snap` by restarting its episode and replaying its
    /// actions; writes the current observation and returns the episode's return so
    /// far (summed in step order, as the vector env does).
    pub fn restore(&mut self, snap: &EnvSnapshot, obs: &mut [f32]) -> Result<f32, SimError> {
        let ad = self.task.act_dim();
        if !snap.actions.len().is_multiple_of(ad)
            || snap.actions.len() / ad >= self.max_episode_steps as usize
        {
            return Err(SimError::InvalidParam(format!(
                "snapshot of {} action floats does not fit {} (act_dim {ad})",
                snap.actions.len(),
                self.task
            )));
        }
        self.rng = snap.episode_rng.to_rng();
        self.reset_next(obs)?;
        let mut ret = 0.0f32;
        for a in snap.actions.chunks_exact(ad) {
            let out = self.step(a, obs)?;
            ret += out.reward;
            if out.terminated || out.truncated {
                return Err(SimError::InvalidParam(
                    "snapshot replays past the end of its episode (wrong task or dynamics?)".into(),
                ));
            }
        }
        Ok(ret)
    }

    /// Starts an episode from a state drawn with `seed`, writing the first observation.
    pub fn reset(&mut self, seed: u64, obs: &mut [f32]) -> Result<(), SimError> {
        self.rng = ChaCha8Rng::seed_from_u64(seed);
        self.reset_next(obs)
    }

    /// Starts an episode drawing from the env's RNG stream (used by auto-reset).
    pub fn reset_next(&mut self, obs: &mut [f32]) -> Result<(), SimError> {
        self.check_obs(obs)?;
        self.episode_rng = self.rng.clone();
        self.episode_actions.clear();
        let (pos_noise, vel_noise, uniform_vel) = match self.task.robot {
            Robot::Hopper | Robot::Walker2d => (5e-3, 5e-3, true),
            Robot::HalfCheetah | Robot::Ant => (0.1, 0.1, false),
            Robot::Humanoid => (1e-2, 1e-2, true),
        };
        let (nq, nv) = match (&self.planar, self.task.robot) {
            (Some(m), _) => (3 + m.n_hinges(), 3 + m.n_hinges()),
            (None, Robot::Humanoid) => (24, 23),
            (None, _) => (15, 14),
        };
        let k = self.reset_noise;
        let dq: Vec<f32> = (0..nq)
            .map(|_| k * self.rng.random_range(-pos_noise..=pos_noise))
            .collect();
        let v: Vec<f32> = (0..nv)
            .map(|_| {
                k * if uniform_vel {
                    self.rng.random_range(-vel_noise..=vel_noise)
                } else {
                    vel_noise * self.rng.sample::<f32, _>(StandardNormal)
                }
            })
            .collect();
        self.body = Some(match &self.planar {
            Some(m) => Body::Planar(Box::new(PlanarRobot::build(m, &self.dynamics, &dq, &v))),
            None if self.task.robot == Robot::Humanoid => {
                Body::Humanoid(Box::new(HumanoidRobot::build(&self.dynamics, &dq, &v)))
            }
            None => Body::Ant(Box::new(AntRobot::build(
                &self.dynamics,
                self.task.variant == Variant::Disabled,
                &dq,
                &v,
            ))),
        });
        self.t = 0;
        self.done = false;
        self.write_obs(obs);
        Ok(())
    }

    fn check_obs(&self, obs: &[f32]) -> Result<(), SimError> {
        if obs.len() != self.task.obs_dim() {
            return Err(SimError::BufferLength {
                what: "observation",
                expected: self.task.obs_dim(),
                got: obs.len(),
            });
        }
        Ok(())
    }

    /// Applies `action` for one control step and writes the next observation.
    pub fn step(&mut self, action: &[f32], obs: &mut [f32]) -> Result<StepOutcome, SimError> {
        self.check_obs(obs)?;
        if action.len() != self.task.act_dim() {
            return Err(SimError::ActionLength {
                task: self.task.name().into(),
                expected: self.task.act_dim(),
                got: action.len(),
            });
        }
        if let Some((index, &value)) = action.iter().enumerate().find(|(_, a)| !a.is_finite()) {
            return Err(SimError::NonFiniteAction { index, value });
        }
        if self.done {
            return Err(SimError::NeedsReset);
        }
        let Some(body) = self.body.as_mut() else {
            return Err(SimError::NeedsReset);
        };
        for (c, a) in self.action.iter_mut().zip(action) {
            *c = a.clamp(-1.0, 1.0);
        }
        self.episode_actions.extend_from_slice(action);
        let x_before = body.forward_x();
        match body {
            Body::Planar(r) => {
                r.set_controls(&self.action);
                let steps = self.planar.as_ref().map_or(1, |m| m.physics_steps);
                r.step(steps);
            }
            Body::Ant(r) => {
                r.set_controls(&self.action);
                r.step();
            }
            Body::Humanoid(r) => {
                r.set_controls(&self.action);
                r.step();
            }
        }
        self.t += 1;

        let (qpos, qvel) = (body.qpos(), body.qvel());
        let nonfinite = qpos.iter().chain(qvel).any(|v| !v.is_finite());
        let range = self.task.ctrl_range();
        let sq: f32 = self.action.iter().map(|a| (range * a) * (range * a)).sum();
        let terms = if nonfinite {
            RewardTerms::default()
        } else {
            RewardTerms {
                forward: self.task.forward_reward_weight() * (body.forward_x() - x_before)
                    / self.task.control_dt(),
                healthy: self.task.healthy_reward(),
                ctrl_cost: self.task.ctrl_cost_weight() * sq,
                energy_cost: self.task.energy_penalty() * sq,
            }
        };
        let terminated = nonfinite || !self.is_healthy();
        let truncated = !terminated && self.t >= self.max_episode_steps;
        self.done = terminated || truncated;
        self.write_obs(obs);
        Ok(StepOutcome {
            reward: terms.total(),
            terms,
            terminated,
            truncated,
            nonfinite,
        })
    }

    /// Gymnasium v4 `is_healthy`, given a finite state.
    fn is_healthy(&self) -> bool {
        let Some(body) = &self.body else { return false };
        let (qpos, qvel) = (body.qpos(), body.qvel());
        match self.task.robot {
            Robot::Hopper => {
                let state_ok = qpos[2..].iter().chain(qvel).all(|v| v.abs() < 100.0);
                state_ok && qpos[1] > 0.7 && qpos[2].abs() < 0.2
            }
            Robot::Walker2d => qpos[1] > 0.8 && qpos[1] < 2.0 && qpos[2] > -1.0 && qpos[2] < 1.0,
            Robot::HalfCheetah => true,
            Robot::Ant => (0.2..=1.0).contains(&qpos[2]),
            Robot::Humanoid => qpos[2] > 1.0 && qpos[2] < 2.0,
        }
    }

    /// Observation: qpos without x (Ant, Humanoid: without x, y), then qvel (clipped
    /// to ±10 for Hopper and Walker2d), then Humanoid's cinert, cvel, qfrc_actuator and
    /// cfrc_ext. Non-finite entries are written as 0.
    fn write_obs(&self, obs: &mut [f32]) {
        let Some(body) = &self.body else { return };
        let (qpos, qvel) = (body.qpos(), body.qvel());
        let skip = if matches!(self.task.robot, Robot::Ant | Robot::Humanoid) {
            2
        } else {
            1
        };
        let clip = matches!(self.task.robot, Robot::Hopper | Robot::Walker2d);
        let npos = qpos.len() - skip;
        obs[..npos].copy_from_slice(&qpos[skip..]);
        let (vel, extra) = obs[npos..].split_at_mut(qvel.len());
        for (o, v) in vel.iter_mut().zip(qvel) {
            *o = if clip { v.clamp(-10.0, 10.0) } else { *v };
        }
        if let Body::Humanoid(r) = body {
            r.write_extra_obs(extra);
        }
        for o in obs.iter_mut() {
            if !o.is_finite() {
                *o = 0.0;
            }
        }
    }

    /// The x coordinate whose rate the forward reward pays: the torso frame's, or
    /// Humanoid's centre of mass (Gymnasium's `x_position` info); NaN before the
    /// first reset.
    pub fn forward_x(&self) -> f32 {
        self.body.as_ref().map_or(f32::NAN, |b| b.forward_x())
    }

    /// MuJoCo generalized positions of the current state (empty before the first reset).
    pub fn qpos(&self) -> &[f32] {
        self.body.as_ref().map_or(&[], |b| b.qpos())
    }

    /// MuJoCo generalized velocities of the current state (empty before the first reset).
    pub fn qvel(&self) -> &[f32] {
        self.body.as_ref().map_or(&[], |b| b.qvel())
    }

    /// Actuator gears in action order (torque = gear × action).
    pub fn actuator_gears(&self) -> Vec<f32> {
        match (&self.planar, &self.body) {
            (_, Some(Body::Ant(r))) => r.actuator_gears().to_vec(),
            (_, Some(Body::Humanoid(r))) => r.actuator_gears(),
            (Some(m), _) => m.links[1..]
                .iter()
                .filter_map(|l| l.hinge.as_ref().map(|h| h.gear))
                .collect(),
            _ => Vec::new(),
        }
    }

    /// The robot's capsules in world coordinates `(a, b, radius)`, x forward, z up
    /// (planar robots have y = 0); a sphere is a capsule with `a == b`.
    pub fn capsules(&self) -> Vec<([f32; 3], [f32; 3], f32)> {
        match &self.body {
            Some(Body::Planar(r)) => r
                .capsules()
                .into_iter()
                .map(|(a, b, rad)| ([a[0], 0.0, a[1]], [b[0], 0.0, b[1]], rad))
                .collect(),
            Some(Body::Ant(r)) => r.capsules(),
            Some(Body::Humanoid(r)) => r.capsules(),
            None => Vec::new(),
        }
    }
}
