//! `darl bench sim`: single-threaded vector-env throughput with random actions.

use crate::policy::{Actor, PolicySpec};
use anyhow::Result;
use darl_sim::{EnvBuilder, Task, VecEnv};
use serde::Serialize;
use std::time::Instant;

/// The JSON line `bench sim` prints last.
#[derive(Debug, Clone, Serialize)]
pub struct SimBench {
    /// Task name.
    pub task: String,
    /// Envs in the vector env.
    pub envs: usize,
    /// Env steps taken in total (over all envs).
    pub steps: u64,
    /// Wall-clock seconds.
    pub seconds: f64,
    /// Env steps per second, resets included.
    pub steps_per_sec: f64,
    /// Episodes finished during the run.
    pub episodes: u64,
}

/// Steps `envs` envs of `task` until `steps` env steps are done, timing only the stepping.
pub fn sim(task: Task, envs: usize, steps: u64, seed: u64) -> Result<SimBench> {
    anyhow::ensure!(envs > 0, "--envs must be at least 1");
    let list = (0..envs)
        .map(|_| EnvBuilder::new(task).build())
        .collect::<Result<Vec<_>, _>>()?;
    let mut venv = VecEnv::new(list)?;
    venv.reset(seed)?;
    let mut actor = Actor::new(&PolicySpec::Random, task, seed)?;
    let mut actions = vec![0.0; envs * task.act_dim()];
    let iters = steps.div_ceil(envs as u64);
    let mut episodes = 0;
    let t0 = Instant::now();
    for _ in 0..iters {
        actor.act(venv.obs(), &mut actions);
        venv.step(&actions)?;
        episodes += (0..envs).filter(|&i| venv.done(i)).count() as u64;
    }
    let seconds = t0.elapsed().as_secs_f64();
    let total = iters * envs as u64;
    Ok(SimBench {
        task: task.name().into(),
        envs,
        steps: total,
        seconds,
        steps_per_sec: total as f64 / seconds,
        episodes,
    })
}
