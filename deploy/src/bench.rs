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
    /// GFLOP/s of one 1024×1024×1024 f32 product through the same GEMM shim, on
    /// each of `threads` threads at once (the sum).
    pub gemm_gflops: f64,
    /// Threads of the PPO update (1: policy then value; 2: side by side).
    pub threads: usize,
    /// Seconds of one full PPO update on Hopper-sized nets: 10,000 samples, 10
    /// epochs × 5 minibatches of 2,000, policy and value (best of the timed updates).
    pub ppo_update_seconds: f64,
    /// Rollout samples per second of that update (10,000 / `ppo_update_seconds`).
    pub ppo_update_samples_per_sec: f64,
    /// GFLOP/s of the update's network passes (the V(s), V(s') forwards, and per
    /// minibatch a forward and backward of each net: 3 × 2 · params FLOPs a row).
    pub mlp_gflops: f64,
    /// The copy of the kernels that ran ([`darl_nn::Isa`]; `DARL_NN_ISA` pins one).
    pub nn_isa: &'static str,
}

/// Times a Hopper-sized policy step (11 → 256 → 128 → 3) at `batch` rows against a
/// large square GEMM, both single-threaded through `darl_nn::matmul`; then full PPO
/// updates of Hopper's nets on a synthetic 10,000-sample rollout with `threads`
/// threads (1 or 2; the policy and value epochs are the two threads' work).
pub fn nn(batch: usize, reps: usize, threads: usize) -> Result<NnBench> {
    anyhow::ensure!(
        threads == 1 || threads == 2,
        "--threads must be 1 or 2: a PPO update has two independent parts (policy, value)"
    );
    use darl_nn::{Activation, Adam, Mlp, MlpCache};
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
    let (ppo_s, ppo_flops) = ppo_update(threads)?;
    Ok(NnBench {
        batch,
        policy_step_ms: step_s * 1e3,
        policy_step_gflops: flops / step_s / 1e9,
        gemm_gflops: gemm_rate(threads),
        threads,
        ppo_update_seconds: ppo_s,
        ppo_update_samples_per_sec: 10_000.0 / ppo_s,
        mlp_gflops: ppo_flops / ppo_s / 1e9,
        nn_isa: darl_nn::Isa::active().name(),
    })
}

/// The best time of five full PPO updates (after one warm-up) of Hopper-sized nets
/// on a synthetic 10,000-sample rollout (20 envs × 500 steps), and their FLOPs.
fn ppo_update(threads: usize) -> Result<(f64, f64)> {
    let cfg = darl_learner::ppo::PpoConfig {
        update_threads: threads,
        ..Default::default()
    };
    let (epochs, total) = (cfg.epochs as f64, 10_000.0);
    let ro = darl_learner::rollout::Rollout::synthetic(500, 20, 11, 3, 0);
    let mut ppo = darl_learner::ppo::Ppo::new(cfg, 11, 3, 0)?;
    let (pol, val) = (
        ppo.agent.policy.net.flops_per_row() as f64,
        ppo.agent.value.flops_per_row() as f64,
    );
    let flops = total * (2.0 * val + epochs * 3.0 * (pol + val));
    ppo.update(&ro);
    let mut best = f64::INFINITY;
    for _ in 0..5 {
        let t0 = Instant::now();
        ppo.update(&ro);
        best = best.min(t0.elapsed().as_secs_f64());
    }
    Ok((best, flops))
}

/// The JSON line `bench layers` prints last.
#[derive(Debug, Clone, Serialize)]
pub struct LayersBench {
    /// Rows per forward pass.
    pub rows: usize,
    /// µs per member forward, all nine layers, GEMM shim + bias/activation pass.
    pub member_gemm_us: f64,
    /// µs per member forward through the frozen layer kernel.
    pub member_kernel_us: f64,
    /// `member_gemm_us / member_kernel_us`.
    pub speedup: f64,
}

/// Times the nine layers `[k, n]` of a DARL member for Hopper (E_s, E_a, D) at `rows`
/// rows, each through `matmul` + `forward_with_bias` and through a
/// [`darl_nn::DenseLayer`], alternating in 20 groups and keeping each path's best
/// group (the machine is shared: the best group is the least disturbed). Prints one
/// line per layer; returns the sums.
pub fn layers(rows: usize, reps: usize) -> Result<LayersBench> {
    use darl_nn::{Activation, DenseLayer, Trans, matmul};
    anyhow::ensure!(
        rows > 0 && reps >= 20,
        "--rows must be positive and --reps at least 20"
    );
    let shapes = [
        (11, 128),
        (128, 128),
        (128, 32),
        (3, 128),
        (128, 128),
        (128, 8),
        (40, 128),
        (128, 128),
        (128, 1),
    ];
    let (mut sum_gemm, mut sum_kernel) = (0.0, 0.0);
    for (k, n) in shapes {
        let x: Vec<f32> = (0..rows * k).map(|i| (i as f32 * 0.37).sin()).collect();
        let w: Vec<f32> = (0..k * n).map(|i| (i as f32 * 0.11).cos() * 0.1).collect();
        let b = vec![0.1f32; n];
        let layer = DenseLayer::new(&w, k, n, &b, Activation::Relu)?;
        let mut out = vec![0.0f32; rows * n];
        let per_group = reps / 20;
        let time = |f: &mut dyn FnMut()| {
            let t0 = Instant::now();
            for _ in 0..per_group {
                f();
            }
            t0.elapsed().as_secs_f64() * 1e6 / per_group as f64
        };
        let (mut gemm_us, mut kernel_us) = (f64::MAX, f64::MAX);
        for _ in 0..20 {
            gemm_us = gemm_us.min(time(&mut || {
                matmul(&mut out, &x, Trans::No, &w, Trans::No, rows, k, n, false);
                Activation::Relu.forward_with_bias(&mut out, &b);
            }));
            kernel_us = kernel_us.min(time(&mut || layer.forward(&x, rows, &mut out, &[])));
        }
        let gflops = |us: f64| 2.0 * (rows * k * n) as f64 / us / 1e3;
        darl_protocol::print_line(
            serde_json::json!({"k": k, "n": n, "rows": rows, "gemm_us": gemm_us,
                "kernel_us": kernel_us, "gemm_gflops": gflops(gemm_us),
                "kernel_gflops": gflops(kernel_us), "speedup": gemm_us / kernel_us}),
        )?;
        sum_gemm += gemm_us;
        sum_kernel += kernel_us;
    }
    Ok(LayersBench {
        rows,
        member_gemm_us: sum_gemm,
        member_kernel_us: sum_kernel,
        speedup: sum_gemm / sum_kernel,
    })
}

/// GFLOP/s of 1024×1024×1024 f32 products through `darl_nn::matmul`, one per thread
/// on `threads` threads at once (the machine's large-GEMM rate on that many cores).
pub fn gemm_rate(threads: usize) -> f64 {
    use darl_nn::{Trans, matmul};
    let n = 1024;
    let a: Vec<f32> = (0..n * n)
        .map(|i| ((i % 97) as f32 - 48.0) / 97.0)
        .collect();
    let reps = 5;
    let run = || {
        let mut c = vec![0.0; n * n];
        matmul(&mut c, &a, Trans::No, &a, Trans::No, n, n, n, false);
        let t0 = Instant::now();
        for _ in 0..reps {
            matmul(&mut c, &a, Trans::No, &a, Trans::No, n, n, n, false);
        }
        t0.elapsed().as_secs_f64()
    };
    let secs: Vec<f64> = std::thread::scope(|s| {
        let hs: Vec<_> = (0..threads.max(1)).map(|_| s.spawn(run)).collect();
        hs.into_iter()
            .map(|h| h.join().unwrap_or(f64::NAN))
            .collect()
    });
    let slowest = secs.iter().copied().fold(0.0, f64::max);
    threads.max(1) as f64 * reps as f64 * 2.0 * (n * n * n) as f64 / slowest / 1e9
}

/// The JSON line `bench reward` prints last.
#[derive(Debug, Clone, Serialize)]
pub struct RewardBench {
    /// Task of the synthetic ensemble.
    pub task: String,
    /// Members (DARL-shaped: E_s, E_a, D).
    pub members: usize,
    /// Pairs per request.
    pub pairs: usize,
    /// Concurrent clients (threads, one connection each).
    pub clients: usize,
    /// Requests per client.
    pub requests: usize,
    /// Client-side round-trip latency, median, ms.
    pub p50_ms: f64,
    /// 99th percentile, ms.
    pub p99_ms: f64,
    /// Server-side time per request (from taking the batch to sending the answers),
    /// median, ms: `p50_ms` minus it is the transport and the client's waiting.
    pub server_p50_ms: f64,
    /// Pairs answered per second over all clients.
    pub pairs_per_sec: f64,
    /// FLOPs of the member networks per second (`pairs_per_sec` × FLOPs per pair).
    pub gflops: f64,
    /// The machine's large f32 GEMM rate on the server's threads (reference).
    pub gemm_gflops: f64,
    /// `gflops / gemm_gflops`.
    pub gemm_fraction: f64,
    /// Server evaluation threads.
    pub server_threads: usize,
}

/// Starts a reward server (a `darl serve` child on an isolated bus) with a synthetic
/// ensemble of `members`, drives it with `clients` clients sending `requests`
/// requests of `pairs` pairs each, and prints one JSON line per client, then the
/// summary.
pub fn reward(
    task: Task,
    members: usize,
    pairs: usize,
    clients: usize,
    requests: usize,
    threads: usize,
) -> Result<RewardBench> {
    use anyhow::Context;
    anyhow::ensure!(
        members > 0 && pairs > 0 && clients > 0 && requests > 0,
        "--members, --pairs, --clients and --requests must be positive"
    );
    let id = format!("rb{}", std::process::id());
    let root = std::env::temp_dir().join(format!("darl-{id}"));
    std::fs::create_dir_all(&root)?;
    let file = root.join("synth.ensemble");
    let ens =
        darl_reward::Ensemble::synth(task.name(), task.obs_dim(), task.act_dim(), members, 1)?;
    ens.save(&file)?;
    let flops_per_pair = ens.flops_per_pair() as f64;
    // The machine is shared and noisy: measure the GEMM reference before and after
    // serving and report the mean.
    let gemm_before = gemm_rate(threads);
    let ready = root.join("ready");
    let iox_root = root.join("iox");
    let mut server = std::process::Command::new(crate::launch::this_binary()?)
        .args(["serve", "--ensemble"])
        .arg(&file)
        .args(["--prefix", &id, "--root"])
        .arg(&iox_root)
        .args([
            "--audit-every",
            "0",
            "--threads",
            &threads.to_string(),
            "--ready-file",
        ])
        .arg(&ready)
        .args(["--max-pairs", &pairs.max(1).to_string()])
        .stdout(std::process::Stdio::null())
        .spawn()
        .context("starting darl serve")?;
    let t_ready = Instant::now();
    while !ready.exists() {
        anyhow::ensure!(
            t_ready.elapsed() < std::time::Duration::from_secs(30),
            "the reward server did not start"
        );
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let (od, ad) = (task.obs_dim(), task.act_dim());
    let t0 = Instant::now();
    let per_client: Vec<Result<Vec<(f64, f64)>>> = std::thread::scope(|s| {
        let hs: Vec<_> = (0..clients)
            .map(|c| {
                let (id, iox_root) = (id.clone(), iox_root.clone());
                s.spawn(move || -> Result<Vec<(f64, f64)>> {
                    let mut client = darl_reward_server::RewardClient::connect(
                        darl_protocol::bus::service::REWARD,
                        Some((id, iox_root)),
                        // Coalesced batches of 1000 members take tens of seconds.
                        std::time::Duration::from_secs(600),
                    )?;
                    let obs: Vec<f32> = (0..pairs * od)
                        .map(|i| ((i * 7 + c) as f32 * 0.013).sin())
                        .collect();
                    let act: Vec<f32> = (0..pairs * ad)
                        .map(|i| ((i * 3 + c) as f32 * 0.029).cos())
                        .collect();
                    let mut out = Vec::new();
                    // One warm-up request (page faults, allocation growth).
                    client.rewards(&obs, &act, od, ad, &mut out)?;
                    let mut lat = Vec::with_capacity(requests);
                    for _ in 0..requests {
                        let t = Instant::now();
                        let reply = client.rewards(&obs, &act, od, ad, &mut out)?;
                        lat.push((
                            t.elapsed().as_secs_f64() * 1e3,
                            reply.server_us as f64 / 1e3,
                        ));
                    }
                    Ok(lat)
                })
            })
            .collect();
        hs.into_iter()
            .map(|h| {
                h.join()
                    .unwrap_or_else(|_| Err(anyhow::anyhow!("client thread panicked")))
            })
            .collect()
    });
    let wall = t0.elapsed().as_secs_f64();
    let gemm = 0.5 * (gemm_before + gemm_rate(threads));
    let _ = server.kill();
    let _ = server.wait();
    let _ = std::fs::remove_dir_all(&root);
    let (mut all, mut server_side) = (Vec::new(), Vec::new());
    for (c, l) in per_client.into_iter().enumerate() {
        let (l, sv): (Vec<f64>, Vec<f64>) = l?.into_iter().unzip();
        server_side.extend(sv);
        let mean = l.iter().sum::<f64>() / l.len() as f64;
        darl_protocol::print_line(
            serde_json::json!({"client": c, "requests": l.len(), "mean_ms": mean}),
        )?;
        all.extend(l);
    }
    all.sort_by(f64::total_cmp);
    server_side.sort_by(f64::total_cmp);
    let pct = |p: f64| all[((all.len() - 1) as f64 * p).round() as usize];
    // Each client's warm-up request is outside the timed window's count but inside
    // its wall time only at the start; count the timed pairs.
    let pairs_per_sec = (clients * requests * pairs) as f64 / wall;
    let gflops = pairs_per_sec * flops_per_pair / 1e9;
    Ok(RewardBench {
        task: task.name().into(),
        members,
        pairs,
        clients,
        requests,
        p50_ms: pct(0.5),
        p99_ms: pct(0.99),
        server_p50_ms: server_side[server_side.len() / 2],
        pairs_per_sec,
        gflops,
        gemm_gflops: gemm,
        gemm_fraction: gflops / gemm,
        server_threads: threads,
    })
}

/// The JSON line `bench pipeline` prints last.
#[derive(Debug, Clone, Serialize)]
pub struct PipelineBench {
    /// Robot task (robot and variant, e.g. `hopper`).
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
        // A closed stdout fails the summary line below; no `?` inside the callback.
        let _ = darl_protocol::print_line(
            serde_json::json!({"run": "in_process", "iteration": l.iteration, "seconds": l.collect_seconds + l.update_seconds}),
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
    let rows = round_metrics(out, rounds)?;
    let (mut secs, mut bus) = (0.0, 0.0);
    for r in &rows[1..] {
        darl_protocol::print_line(
            serde_json::json!({"run": "bus", "iteration": r["iteration"], "seconds": r["round_seconds"], "bus_seconds": r["bus_seconds"]}),
        )?;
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

/// One bus run's figures over its timed rounds (every round but the first).
#[derive(Debug, Serialize)]
pub struct BusFigures {
    /// Env steps per second over the timed rounds.
    pub env_steps_per_sec: f64,
    /// Share of the timed rounds' wall time spent on the bus.
    pub bus_time_fraction: f64,
    /// Wall time of the whole run, process start and audit included.
    pub run_seconds: f64,
}

fn bus_figures(
    out: &std::path::Path,
    rounds: u32,
    samples: usize,
    run_seconds: f64,
) -> Result<BusFigures> {
    let rows = round_metrics(out, rounds)?;
    let (mut secs, mut bus) = (0.0, 0.0);
    for r in &rows[1..] {
        secs += r["round_seconds"].as_f64().unwrap_or(f64::NAN);
        bus += r["bus_seconds"].as_f64().unwrap_or(f64::NAN);
    }
    Ok(BusFigures {
        env_steps_per_sec: ((rows.len() - 1) * samples) as f64 / secs,
        bus_time_fraction: bus / secs,
        run_seconds,
    })
}

/// `darl bench pipeline --remote`: the same rounds on one host and with the
/// actors on another "host" (a network namespace behind a veth limited to `rate`),
/// side by side.
#[derive(Debug, Serialize)]
pub struct RemotePipelineBench {
    /// Robot task.
    pub task: String,
    /// Actor processes (all on the other host in the remote run).
    pub actors: usize,
    /// Samples per round.
    pub samples_per_round: usize,
    /// Rounds timed in each run.
    pub rounds_timed: usize,
    /// The link between the two hosts.
    pub link: String,
    /// Every role on one host, over iceoryx2.
    pub one_host: BusFigures,
    /// Learner and recorder on host a, the actors on host b, over zenoh between them.
    pub remote: BusFigures,
    /// `remote.env_steps_per_sec / one_host.env_steps_per_sec`.
    pub remote_to_one_host: f64,
}

/// Times `rounds` rounds at paper scale on one host, then across two network
/// namespaces joined by a link limited to `rate`; needs root and `darl-bridge`.
pub fn pipeline_remote(
    task: Task,
    actors: usize,
    rounds: u32,
    out: &std::path::Path,
    rate: &str,
) -> Result<RemotePipelineBench> {
    use crate::launch::{ActorGroup, Host, Placement, Topology};
    anyhow::ensure!(
        rounds >= 2,
        "--rounds must be at least 2 (one is a warm-up)"
    );
    let bridge = crate::launch::bridge_binary()?;
    std::fs::create_dir_all(out)?;
    let out = out.canonicalize()?;
    let (envs, steps, _) = crate::expert::Scale::Paper.shape(actors);
    let samples = actors * envs * steps;
    let mut topo = Topology::new(task, actors, envs, steps, rounds);
    topo.checkpoint_every = 0;

    let one = out.join("one-host");
    let t0 = Instant::now();
    crate::launch::run(&topo, &one, crate::launch::RunOptions::default())?;
    let one_host = bus_figures(&one, rounds, samples, t0.elapsed().as_secs_f64())?;

    let exe = crate::launch::binary_path()?;
    // Each namespace mounts its own /tmp: nothing the runs use may live there.
    for p in [&out, &exe, &bridge] {
        anyhow::ensure!(
            !p.starts_with("/tmp"),
            "{} is under /tmp, which --remote's hosts replace: use another folder",
            p.display()
        );
    }
    let net = crate::netns::Namespaces::star(
        &format!("bp{:x}", std::process::id() % 0xffff),
        &["a", "b"],
    )?;
    net.limit("b", rate)?;
    let secret = out.join("secret");
    std::fs::write(&secret, format!("darl:{:x}\n", crate::launch::random_u64()))?;
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&secret, std::fs::Permissions::from_mode(0o600))?;
    }
    topo.hosts = vec![
        Host {
            name: "a".into(),
            endpoint: format!("tcp/{}:7447", net.address("a")),
        },
        Host {
            name: "b".into(),
            endpoint: format!("tcp/{}:7447", net.address("b")),
        },
    ];
    topo.placement = Some(Placement {
        learner: "a".into(),
        actors: vec![ActorGroup {
            host: "b".into(),
            count: actors,
        }],
    });
    topo.credentials = Some(secret);
    let topo_file = out.join("remote.toml");
    std::fs::write(&topo_file, toml::to_string(&topo)?)?;
    let start = |host: &str| -> Result<std::process::Child> {
        let dir = out.join(format!("remote-{host}"));
        let args: Vec<&std::ffi::OsStr> = vec![
            "run".as_ref(),
            topo_file.as_os_str(),
            "--host".as_ref(),
            host.as_ref(),
            "--out".as_ref(),
            dir.as_os_str(),
            "--quiet".as_ref(),
        ];
        Ok(net
            .command(host, exe.as_os_str(), &args)
            .env(crate::launch::BRIDGE_ENV, &bridge)
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::piped())
            .spawn()?)
    };
    let t0 = Instant::now();
    let b = start("b")?;
    let a = start("a")?;
    for (host, child) in [("a", a), ("b", b)] {
        let o = child.wait_with_output()?;
        anyhow::ensure!(
            o.status.success(),
            "host {host} of the remote run failed: {}",
            String::from_utf8_lossy(&o.stderr).trim()
        );
    }
    let remote = bus_figures(
        &out.join("remote-a"),
        rounds,
        samples,
        t0.elapsed().as_secs_f64(),
    )?;
    Ok(RemotePipelineBench {
        task: task.name().into(),
        actors,
        samples_per_round: samples,
        rounds_timed: rounds as usize - 1,
        link: format!("veth, tc tbf {rate} both ways"),
        remote_to_one_host: remote.env_steps_per_sec / one_host.env_steps_per_sec,
        one_host,
        remote,
    })
}

/// The learner's metrics lines of the bus run in `out`, one per round; an error
/// unless there are `rounds` of them.
fn round_metrics(out: &std::path::Path, rounds: u32) -> Result<Vec<serde_json::Value>> {
    let path = out.join("metrics.jsonl");
    let text = std::fs::read_to_string(&path)
        .map_err(|e| anyhow::anyhow!("reading {}: {e}", path.display()))?;
    let rows: Vec<serde_json::Value> = text
        .lines()
        .filter_map(|l| serde_json::from_str(l).ok())
        .collect();
    anyhow::ensure!(
        rows.len() == rounds as usize,
        "the bus run logged {} of {rounds} rounds",
        rows.len()
    );
    Ok(rows)
}

/// The JSON line `bench pipeline --reward` prints last: where a transfer round's
/// time goes, over the timed rounds.
#[derive(Debug, Clone, Serialize)]
pub struct TransferRoundBench {
    /// Robot task.
    pub task: String,
    /// Transfer setting.
    pub perturb: String,
    /// Members of the served ensemble.
    pub members: usize,
    /// Samples per round.
    pub samples_per_round: usize,
    /// Rounds timed (after one warm-up round).
    pub rounds_timed: usize,
    /// Mean seconds of a round (publish, gather, reward, update).
    pub round_seconds: f64,
    /// Share of it the actors spend collecting while the learner waits (the gather
    /// minus its bus time: policy forward passes and physics).
    pub sim_fraction: f64,
    /// Share on the bus (policy publish and transit, packing, chunk transit, unpacking).
    pub bus_fraction: f64,
    /// Share waiting for the reward server's answer to the round's query.
    pub reward_query_fraction: f64,
    /// Share in `Ppo::update`.
    pub ppo_update_fraction: f64,
    /// The rest (bookkeeping, metrics).
    pub other_fraction: f64,
    /// Pairs × members per second of the reward queries.
    pub reward_pair_members_per_sec: f64,
}

/// Times `rounds` transfer rounds of `task` in `perturb` on the ensemble at
/// `reward` (the `darl transfer` topology at paper scale: 2 actors × 10 envs,
/// 10,000 samples per round, a reward server on the run's bus); the first round is
/// a warm-up. Prints one JSON line per timed round.
pub fn transfer_round(
    task: Task,
    perturb: &str,
    reward: &std::path::Path,
    rounds: u32,
    out: &std::path::Path,
) -> Result<TransferRoundBench> {
    anyhow::ensure!(
        rounds >= 2,
        "--rounds must be at least 2 (one is a warm-up)"
    );
    let members = darl_reward::Ensemble::load(reward)?.len();
    let tc = crate::transfer::TransferConfig::new(
        task,
        perturb,
        crate::transfer::RewardSource::Ensemble(reward.to_path_buf()),
        rounds,
        0,
    );
    let mut topo = tc.topology()?;
    topo.checkpoint_every = 0;
    // A fresh folder: a finished bench run would otherwise be resumed, or refused.
    if out.exists() {
        std::fs::remove_dir_all(out)
            .map_err(|e| anyhow::anyhow!("clearing {}: {e}", out.display()))?;
    }
    crate::launch::run(&topo, out, crate::launch::RunOptions::default())?;
    let rows = round_metrics(out, rounds)?;
    let f = |r: &serde_json::Value, k: &str| r[k].as_f64().unwrap_or(f64::NAN);
    let (mut round, mut gather, mut bus, mut query, mut ppo) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for r in &rows[1..] {
        darl_protocol::print_line(serde_json::json!({
            "round": r["iteration"], "round_seconds": r["round_seconds"],
            "gather_seconds": r["gather_seconds"], "bus_seconds": r["bus_seconds"],
            "reward_seconds": r["reward_seconds"], "ppo_seconds": r["ppo_seconds"],
        }))?;
        round += f(r, "round_seconds");
        gather += f(r, "gather_seconds");
        bus += f(r, "bus_seconds");
        query += f(r, "reward_seconds");
        ppo += f(r, "ppo_seconds");
    }
    anyhow::ensure!(
        [round, gather, bus, query, ppo]
            .iter()
            .all(|v| v.is_finite())
            && round > 0.0,
        "{}: the learner's metrics lack the round timings (reward_seconds, ppo_seconds)",
        out.display()
    );
    let n = rows.len() - 1;
    let samples = tc.samples_per_round;
    Ok(TransferRoundBench {
        task: task.name().into(),
        perturb: perturb.into(),
        members,
        samples_per_round: samples,
        rounds_timed: n,
        round_seconds: round / n as f64,
        sim_fraction: (gather - bus) / round,
        bus_fraction: bus / round,
        reward_query_fraction: query / round,
        ppo_update_fraction: ppo / round,
        other_fraction: (round - gather - query - ppo) / round,
        reward_pair_members_per_sec: (n * samples * members) as f64 / query,
    })
}
