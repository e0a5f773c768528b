//! `darl bench ...`: benchmarks; each prints JSON lines, the last a summary.

use super::print_json;
use anyhow::Result;
use clap::Subcommand;
use darl_sim::Task;
use std::path::PathBuf;

/// The subcommands.
#[derive(Subcommand)]
pub enum BenchCommand {
    /// One policy training step (forward, backward, Adam) against a large GEMM, one
    /// thread; then a full PPO update of Hopper's nets (ppo_update_samples_per_sec,
    /// mlp_gflops) on --threads threads, the GEMM reference on as many.
    Nn {
        /// Rows per training step.
        #[arg(long, default_value_t = 2000)]
        batch: usize,
        /// Timed repetitions.
        #[arg(long, default_value_t = 50)]
        reps: usize,
        /// Threads of the PPO update: 1 (policy, then value) or 2 (side by side).
        #[arg(long, default_value_t = 1)]
        threads: usize,
    },
    /// Each layer of a DARL member (Hopper) through the GEMM shim plus the bias and
    /// activation pass, and through the frozen layer kernel, interleaved; one JSON line
    /// per layer, the last the whole member.
    Layers {
        /// Rows per forward pass (a reward query's pairs).
        #[arg(long, default_value_t = 128)]
        rows: usize,
        /// Timed passes per layer and path.
        #[arg(long, default_value_t = 2000)]
        reps: usize,
    },
    /// PPO rounds at paper scale through the bus (learner, actors, recorder) next to
    /// the in-process trainer; last line JSON with env_steps_per_sec, bus_time_fraction.
    /// With --reward: transfer rounds on that ensemble (served by a reward server) in
    /// the 20-env transfer task, and where their time goes (sim, bus, reward query,
    /// PPO update) as fractions.
    Pipeline {
        /// Robot task: hopper, halfcheetah, walker2d, ant, humanoid (or an energylim- variant of the first four).
        #[arg(long, default_value = "hopper")]
        task: Task,
        /// Actor processes.
        #[arg(long, default_value_t = 2)]
        actors: usize,
        /// Rounds per run (the first is a warm-up and not timed).
        #[arg(long, default_value_t = 6)]
        rounds: u32,
        /// Run folder of the bus run.
        #[arg(long, default_value = "runs/bench-pipeline")]
        out: PathBuf,
        /// A reward ensemble: time transfer rounds on it instead (2 actors × 10 envs).
        #[arg(long)]
        reward: Option<PathBuf>,
        /// Transfer setting of the --reward rounds.
        #[arg(long, default_value = "gravity")]
        perturb: String,
        /// Also run the actors on another "host" (a network namespace behind a
        /// veth limited to --link; needs root and darl-bridge) and compare.
        #[arg(long, conflicts_with = "reward")]
        remote: bool,
        /// The remote run's link rate (tc's syntax).
        #[arg(long, default_value = "1gbit", requires = "remote")]
        link: String,
    },
    /// A reward server with a synthetic ensemble, driven by concurrent clients; last
    /// line JSON with p50_ms, p99_ms, pairs_per_sec, gflops and gemm_gflops.
    Reward {
        /// Robot task: hopper, halfcheetah, walker2d, ant, humanoid (or an energylim- variant of the first four).
        #[arg(long, default_value = "hopper")]
        task: Task,
        /// Ensemble members.
        #[arg(long, default_value_t = 100)]
        members: usize,
        /// Pairs per request.
        #[arg(long, default_value_t = 128)]
        pairs: usize,
        /// Concurrent clients.
        #[arg(long, default_value_t = 1)]
        clients: usize,
        /// Requests per client.
        #[arg(long, default_value_t = 50)]
        requests: usize,
        /// Server evaluation threads.
        #[arg(long, default_value_t = 2)]
        threads: usize,
    },
    /// Single-threaded vector-env steps/s with random actions, resets included.
    Sim {
        /// Robot task: hopper, halfcheetah, walker2d, ant, humanoid (or an energylim- variant of the first four).
        #[arg(long, default_value = "hopper")]
        task: Task,
        /// Envs in the vector env.
        #[arg(long, default_value_t = 20)]
        envs: usize,
        /// Total env steps (over all envs).
        #[arg(long, default_value_t = 200_000)]
        steps: u64,
        /// Random seed.
        #[arg(long, default_value_t = 0)]
        seed: u64,
    },
}

impl BenchCommand {
    /// Runs the command.
    pub fn run(self, _command_line: &str) -> Result<()> {
        match self {
            BenchCommand::Nn {
                batch,
                reps,
                threads,
            } => print_json(&crate::bench::nn(batch, reps, threads)?),
            BenchCommand::Layers { rows, reps } => print_json(&crate::bench::layers(rows, reps)?),
            BenchCommand::Reward {
                task,
                members,
                pairs,
                clients,
                requests,
                threads,
            } => print_json(&crate::bench::reward(
                task, members, pairs, clients, requests, threads,
            )?),
            BenchCommand::Pipeline {
                task,
                actors,
                rounds,
                out,
                reward: Some(ensemble),
                perturb,
                ..
            } => {
                anyhow::ensure!(
                    actors == 2,
                    "--reward times the transfer task's own 2 actors × 10 envs: leave --actors out"
                );
                print_json(&crate::bench::transfer_round(
                    task, &perturb, &ensemble, rounds, &out,
                )?)
            }
            BenchCommand::Pipeline {
                task,
                actors,
                rounds,
                out,
                reward: None,
                remote: true,
                link,
                ..
            } => print_json(&crate::bench::pipeline_remote(
                task, actors, rounds, &out, &link,
            )?),
            BenchCommand::Pipeline {
                task,
                actors,
                rounds,
                out,
                reward: None,
                ..
            } => print_json(&crate::bench::pipeline(task, actors, rounds, &out)?),
            BenchCommand::Sim {
                task,
                envs,
                steps,
                seed,
            } => print_json(&crate::bench::sim(task, envs, steps, seed)?),
        }
    }
}
