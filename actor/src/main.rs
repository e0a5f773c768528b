//! `darl-actor`: one rollout actor process (normally started by `darl run`).

use anyhow::Result;
use clap::Parser;
use darl_actor::{ActorConfig, run};
use darl_sim::{Perturb, Task};
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

#[derive(Parser)]
#[command(name = "darl-actor", about = "DARL-rs rollout actor")]
struct Args {
    #[arg(long)]
    actor_id: u32,
    #[arg(long)]
    task: Task,
    #[arg(long, default_value_t = 20)]
    envs: usize,
    /// Steps per env per round.
    #[arg(long)]
    steps: usize,
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Bus prefix of the run.
    #[arg(long)]
    prefix: String,
    /// Bus root folder of the run.
    #[arg(long)]
    root: PathBuf,
    /// none, gravity, dof_damping, ...
    #[arg(long, default_value = "none")]
    perturb: Perturb,
    /// Seconds a publish may wait for the learner.
    #[arg(long, default_value_t = 30.0)]
    send_timeout: f64,
}

fn main() -> ExitCode {
    tracing_subscriber::fmt()
        .with_env_filter(tracing_subscriber::EnvFilter::from_default_env())
        .with_writer(std::io::stderr)
        .init();
    let a = Args::parse();
    let span = tracing::info_span!("actor", id = a.actor_id);
    let _guard = span.enter();
    let cfg = ActorConfig {
        actor_id: a.actor_id,
        task: a.task,
        n_envs: a.envs,
        steps: a.steps,
        seed: a.seed,
        prefix: a.prefix,
        root: a.root,
        perturb: a.perturb,
        send_timeout: Duration::from_secs_f64(a.send_timeout.max(0.0)),
    };
    let result: Result<_> = run(&cfg).map_err(Into::into);
    match result {
        Ok(exit) => {
            tracing::info!(?exit, "actor exits");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("darl-actor {}: error: {e:#}", cfg.actor_id);
            ExitCode::FAILURE
        }
    }
}
