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

/// The JSON line `bench nn` prints last.
#[derive(Debug, Clone, Serialize)]
pub struct NnBench {
    /// Rows per training step.
    pub batch: usize,
    /// Milliseconds per policy training step (forward, backward, Adam), one thread.
    pub policy_step_ms: f64,
    /// GFLOP/s of that step (forward 2·params·batch, backward twice that).
    pub policy_step_gflops: f64,
    /// GFLOP/s of one 1024×1024×1024 f32 product through the same GEMM shim.
    pub gemm_gflops: f64,
}

/// Times a Hopper-sized policy step ([11] → 256 → 128 → [3]) at `batch` rows against a
/// large square GEMM, both single-threaded through `darl_nn::matmul`.
pub fn nn(batch: usize, reps: usize) -> Result<NnBench> {
    use darl_nn::{Activation, Adam, Mlp, MlpCache, Trans, matmul};
    use rand::{Rng, SeedableRng};
    anyhow::ensure!(batch > 0 && reps > 0, "--batch and --reps must be positive");
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
    let acts = [Activation::Relu, Activation::Relu, Activation::Tanh];
    let mut net = Mlp::new(11, &[256, 128], 3, &acts, 1.0, &mut rng)?;
    let x: Vec<f32> = (0..batch * 11)
        .map(|_| rng.random_range(-1.0..1.0))
        .collect();
    let target: Vec<f32> = (0..batch * 3)
        .map(|_| rng.random_range(-1.0..1.0))
        .collect();
    let mut opt = Adam::new(net.n_params(), 3e-4);
    let mut cache = MlpCache::default();
    let mut grads = vec![0.0; net.n_params()];
    let mut d_out = vec![0.0; batch * 3];
    let mut step = |net: &mut Mlp| {
        let y = net.forward(&x, batch, &mut cache);
        for ((d, y), t) in d_out.iter_mut().zip(y).zip(&target) {
            *d = (y - t) / batch as f32;
        }
        grads.fill(0.0);
        net.backward(&x, &mut cache, &d_out, &mut grads, None);
        opt.step(net.params_mut(), &grads);
    };
    step(&mut net);
    let t0 = Instant::now();
    for _ in 0..reps {
        step(&mut net);
    }
    let step_s = t0.elapsed().as_secs_f64() / reps as f64;
    let flops = 3.0 * net.flops_per_row() as f64 * batch as f64;
    let n = 1024;
    let a: Vec<f32> = (0..n * n).map(|_| rng.random_range(-1.0..1.0)).collect();
    let mut c = vec![0.0; n * n];
    matmul(&mut c, &a, Trans::No, &a, Trans::No, n, n, n, false);
    let t0 = Instant::now();
    let gemm_reps = 5;
    for _ in 0..gemm_reps {
        matmul(&mut c, &a, Trans::No, &a, Trans::No, n, n, n, false);
    }
    let gemm_s = t0.elapsed().as_secs_f64() / gemm_reps as f64;
    Ok(NnBench {
        batch,
        policy_step_ms: step_s * 1e3,
        policy_step_gflops: flops / step_s / 1e9,
        gemm_gflops: 2.0 * (n * n * n) as f64 / gemm_s / 1e9,
    })
}

/// The JSON line `bench pipeline` prints last.
#[derive(Debug, Clone, Serialize)]
pub struct PipelineBench {
    /// Task.
    pub task: String,
    /// Actor processes of the bus run.
    pub actors: usize,
    /// Samples per round (both runs).
    pub samples_per_round: usize,
    /// Rounds timed (after one warm-up round) in each run.
    pub rounds_timed: usize,
    /// Bus run: env steps per second over the timed rounds (publish, gather, update).
    pub env_steps_per_sec: f64,
    /// Bus run: share of the timed rounds' wall time spent on the bus (see
    /// `bus_seconds` in the learner's metrics).
    pub bus_time_fraction: f64,
    /// In-process trainer (one process, same PPO): env steps per second.
    pub in_process_env_steps_per_sec: f64,
    /// `env_steps_per_sec / in_process_env_steps_per_sec`.
    pub ratio_to_in_process: f64,
    /// Bus run wall time including process start and the recorder's audit.
    pub bus_run_seconds: f64,
}

/// Times PPO rounds at paper scale in one process and through the bus (learner,
/// `actors` actor processes, recorder), side by side in one invocation.
pub fn pipeline(
    task: Task,
    actors: usize,
    rounds: u32,
    out: &std::path::Path,
) -> Result<PipelineBench> {
    anyhow::ensure!(
        rounds >= 2,
        "--rounds must be at least 2 (one is a warm-up)"
    );
    let (envs, steps, _) = crate::expert::Scale::Paper.shape(actors);
    let samples = actors * envs * steps;
    // In-process: the same PPO on one 20-env collector.
    let mut cfg = darl_learner::expert::ExpertConfig::new(task, rounds, 0);
    cfg.ppo.samples_per_iter = samples;
    cfg.eval_every = u32::MAX;
    cfg.eval_episodes = 1;
    let (_, _, logs) = darl_learner::expert::train(&cfg, |l| {
        println!(
            "{}",
            serde_json::json!({"run": "in_process", "iteration": l.iteration, "seconds": l.collect_seconds + l.update_seconds})
        );
    })?;
    let timed = &logs[1..];
    let in_secs: f64 = timed
        .iter()
        .map(|l| l.collect_seconds + l.update_seconds)
        .sum();
    let in_sps = (timed.len() * samples) as f64 / in_secs;

    let mut topo = crate::launch::Topology::new(task, actors, envs, steps, rounds);
    topo.checkpoint_every = 0;
    let t0 = Instant::now();
    crate::launch::run(&topo, out, crate::launch::RunOptions::default())?;
    let bus_run_seconds = t0.elapsed().as_secs_f64();
    let text = std::fs::read_to_string(out.join("metrics.jsonl"))?;
    let rows: Vec<serde_json::Value> = text
        .lines()
        .filter_map(|l| serde_json::from_str(l).ok())
        .collect();
    anyhow::ensure!(
        rows.len() == rounds as usize,
        "the bus run logged {} of {rounds} rounds",
        rows.len()
    );
    let (mut secs, mut bus) = (0.0, 0.0);
    for r in &rows[1..] {
        println!(
            "{}",
            serde_json::json!({"run": "bus", "iteration": r["iteration"], "seconds": r["round_seconds"], "bus_seconds": r["bus_seconds"]})
        );
        secs += r["round_seconds"].as_f64().unwrap_or(f64::NAN);
        bus += r["bus_seconds"].as_f64().unwrap_or(f64::NAN);
    }
    let sps = ((rows.len() - 1) * samples) as f64 / secs;
    Ok(PipelineBench {
        task: task.name().into(),
        actors,
        samples_per_round: samples,
        rounds_timed: rows.len() - 1,
        env_steps_per_sec: sps,
        bus_time_fraction: bus / secs,
        in_process_env_steps_per_sec: in_sps,
        ratio_to_in_process: sps / in_sps,
        bus_run_seconds,
    })
}
