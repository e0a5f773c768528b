//! `darl`: the DARL-rs command line.

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use darl_deploy::{bench, demo, policy::BuiltinPolicy, render, rollout};
use darl_sim::{DampingScale, DynamicsParams, Task};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "darl",
    version,
    about = "Transferable reward learning (DARL) on rapier robots"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// The main job on defaults: today, the robots in a 20-env gravity transfer task
    /// (fall-time plot, picture, throughput) written to a run folder.
    Demo {
        #[arg(long, default_value = "hopper")]
        task: Task,
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Run folder.
        #[arg(long, default_value = "runs/demo")]
        out: PathBuf,
    },
    /// Run episodes of a built-in policy; the last line is a JSON summary.
    Rollout {
        #[arg(long, default_value = "hopper")]
        task: Task,
        /// zero or random.
        #[arg(long, default_value = "random")]
        policy: BuiltinPolicy,
        #[arg(long, default_value_t = 10)]
        episodes: usize,
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Multiplier on gravity.
        #[arg(long, default_value_t = 1.0)]
        gravity_scale: f32,
        /// Multiplier on every hinge's damping.
        #[arg(long, default_value_t = 1.0)]
        damping_scale: f32,
    },
    /// Benchmarks; each prints JSON lines, the last a summary.
    Bench {
        #[command(subcommand)]
        what: BenchCommand,
    },
    /// Draw frames of one episode into a PNG.
    Render {
        #[arg(long, default_value = "hopper")]
        task: Task,
        #[arg(long, default_value_t = 0)]
        seed: u64,
        #[arg(long, default_value_t = 100)]
        steps: u32,
        /// zero or random.
        #[arg(long, default_value = "random")]
        policy: BuiltinPolicy,
        #[arg(long)]
        out: PathBuf,
    },
}

#[derive(Subcommand)]
enum BenchCommand {
    /// Single-threaded vector-env steps/s with random actions, resets included.
    Sim {
        #[arg(long, default_value = "hopper")]
        task: Task,
        #[arg(long, default_value_t = 20)]
        envs: usize,
        /// Total env steps (over all envs).
        #[arg(long, default_value_t = 200_000)]
        steps: u64,
        #[arg(long, default_value_t = 0)]
        seed: u64,
    },
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Demo { task, seed, out } => {
            let s = demo::run(task, seed, &out)?;
            println!("{}", serde_json::to_string(&s)?);
        }
        Command::Rollout {
            task,
            policy,
            episodes,
            seed,
            gravity_scale,
            damping_scale,
        } => {
            let dynamics = DynamicsParams {
                gravity_scale,
                damping_scale: DampingScale::Scalar(damping_scale),
                ..Default::default()
            };
            let summary = rollout::run(&rollout::RolloutConfig {
                task,
                policy,
                episodes,
                seed,
                dynamics,
            })?;
            println!("{}", serde_json::to_string(&summary)?);
        }
        Command::Bench {
            what:
                BenchCommand::Sim {
                    task,
                    envs,
                    steps,
                    seed,
                },
        } => {
            let b = bench::sim(task, envs, steps, seed)?;
            println!("{}", serde_json::to_string(&b)?);
        }
        Command::Render {
            task,
            seed,
            steps,
            policy,
            out,
        } => {
            if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
                std::fs::create_dir_all(dir)
                    .with_context(|| format!("creating {}", dir.display()))?;
            }
            let s = render::render(task, seed, steps, policy, &out)?;
            println!("{}", serde_json::to_string(&s)?);
        }
    }
    Ok(())
}

fn main() -> ExitCode {
    tracing_subscriber::fmt()
        .with_env_filter(tracing_subscriber::EnvFilter::from_default_env())
        .with_writer(std::io::stderr)
        .init();
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("darl: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
