//! The learner's command line, shared by `darl-learner` and `darl learner`.

use crate::worker::{WorkerConfig, run};
use crate::{PolicyFile, PpoConfig, Provenance};
use anyhow::{Context, Result};
use clap::Parser;
use darl_sim::Task;
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of the learner process.
#[derive(Parser)]
#[command(name = "darl-learner", about = "DARL-rs learner")]
pub struct LearnerArgs {
    #[arg(long)]
    /// Task.
    pub task: Task,
    #[arg(long)]
    /// Actors contributing to each round.
    pub actors: usize,
    #[arg(long, default_value_t = 20)]
    /// Envs per actor.
    pub envs_per_actor: usize,
    /// Steps per env per round.
    #[arg(long)]
    pub steps: usize,
    #[arg(long)]
    /// PPO rounds.
    pub iterations: u32,
    #[arg(long, default_value_t = 0)]
    /// Seed.
    pub seed: u64,
    #[arg(long)]
    /// Bus prefix of the run.
    pub prefix: String,
    #[arg(long)]
    /// Bus root folder of the run.
    pub root: PathBuf,
    /// Run folder for metrics.jsonl and policy.bin.
    #[arg(long)]
    pub out: PathBuf,
}

/// Runs the learner from its arguments inside a span; maps the outcome to an exit code.
pub fn main(a: LearnerArgs) -> ExitCode {
    let span = tracing::info_span!("learner");
    let _guard = span.enter();
    match run_main(a) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("darl-learner: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn run_main(a: LearnerArgs) -> Result<()> {
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    let metrics_path = a.out.join("metrics.jsonl");
    let mut metrics = std::fs::File::create(&metrics_path)
        .with_context(|| format!("creating {}", metrics_path.display()))?;
    let ppo_cfg = PpoConfig {
        samples_per_iter: a.actors * a.envs_per_actor * a.steps,
        ..PpoConfig::default()
    };
    let cfg = WorkerConfig {
        task: a.task,
        n_actors: a.actors,
        envs_per_actor: a.envs_per_actor,
        steps: a.steps,
        iterations: a.iterations,
        seed: a.seed,
        prefix: a.prefix,
        root: a.root,
        ppo: ppo_cfg,
    };
    let mut err = None;
    let ppo = run(&cfg, |log| {
        let line = serde_json::to_string(log)
            .map_err(anyhow::Error::from)
            .and_then(|l| Ok(writeln!(metrics, "{l}")?));
        if let Err(e) = line {
            err.get_or_insert(e);
        }
        tracing::info!(round = log.iteration, ret = log.train_return, "round done");
    })?;
    if let Some(e) = err {
        return Err(e.context("writing metrics.jsonl"));
    }
    let task = cfg.task;
    PolicyFile {
        task: task.name().into(),
        obs_dim: task.obs_dim(),
        act_dim: task.act_dim(),
        agent: ppo.agent,
        provenance: Provenance {
            command: std::env::args().collect::<Vec<_>>().join(" "),
            seed: cfg.seed,
            iterations: cfg.iterations,
            env_steps: 0,
            commit: String::new(),
        },
    }
    .save(&a.out.join("policy.bin"))?;
    Ok(())
}
