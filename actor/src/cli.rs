//! The actor's command line, shared by `darl-actor` and `darl actor`.

use crate::{ActorConfig, ActorError, EXIT_OUT_OF_STEP, run};
use clap::Parser;
use darl_protocol::Argv;
use darl_sim::{Perturb, Task};
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

/// Seconds a publish waits for the learner unless `--send-timeout` says otherwise.
pub const DEFAULT_SEND_TIMEOUT_S: f64 = 30.0;

/// Arguments of an actor process.
#[derive(Debug, Clone, PartialEq, Parser)]
#[command(name = "darl-actor", about = "DARL-rs rollout actor")]
pub struct ActorArgs {
    /// This actor's id (0-based).
    #[arg(long)]
    pub actor_id: u32,
    /// Task of its envs.
    #[arg(long)]
    pub task: Task,
    /// Envs in its vector env.
    #[arg(long, default_value_t = 20)]
    pub envs: usize,
    /// Steps per env per round.
    #[arg(long)]
    pub steps: usize,
    /// Seed of the run.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Bus prefix of the run.
    #[arg(long)]
    pub prefix: String,
    /// Bus root folder of the run.
    #[arg(long)]
    pub root: PathBuf,
    /// none, gravity, dof_damping, ...
    #[arg(long, default_value = "none")]
    pub perturb: Perturb,
    /// Seconds a publish may wait for the learner.
    #[arg(long, default_value_t = DEFAULT_SEND_TIMEOUT_S, value_parser = darl_protocol::argv::seconds)]
    pub send_timeout: f64,
    /// Write checkpoints after every round divisible by this (0: never).
    #[arg(long, default_value_t = 0)]
    pub checkpoint_every: u32,
    /// Keep only the newest this many checkpoint files of this actor (0: all).
    #[arg(long, default_value_t = 0)]
    pub keep_checkpoints: u32,
    /// Checkpoint folder (the run folder's checkpoints/).
    #[arg(long, default_value = "checkpoints")]
    pub checkpoint_dir: PathBuf,
    /// Resume from this actor's checkpoint of that round.
    #[arg(long)]
    pub resume_round: Option<u32>,
    /// A restart after a crash: take the learner's current policy, whatever its
    /// version (otherwise the first policy must follow the starting round).
    #[arg(long)]
    pub restart: bool,
}

impl ActorArgs {
    /// The command line that parses back to these arguments (for launchers).
    pub fn argv(&self) -> Argv {
        let mut v = Argv::default();
        v.flag("actor-id", self.actor_id)
            .flag("task", self.task)
            .flag("envs", self.envs)
            .flag("steps", self.steps)
            .flag("seed", self.seed)
            .flag("prefix", &self.prefix)
            .path("root", &self.root)
            .flag("perturb", self.perturb)
            .flag("send-timeout", self.send_timeout)
            .flag("checkpoint-every", self.checkpoint_every)
            .flag("keep-checkpoints", self.keep_checkpoints)
            .path("checkpoint-dir", &self.checkpoint_dir)
            .opt("resume-round", self.resume_round)
            .switch("restart", self.restart);
        v
    }
}

/// Runs an actor from its arguments inside a span; maps the outcome to an exit code.
pub fn main(a: ActorArgs) -> ExitCode {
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
        send_timeout: Duration::from_secs_f64(a.send_timeout),
        checkpoint_every: a.checkpoint_every,
        keep_checkpoints: a.keep_checkpoints,
        checkpoint_dir: a.checkpoint_dir,
        resume_round: a.resume_round,
        restart: a.restart,
    };
    match run(&cfg) {
        Ok(exit) => {
            tracing::info!(?exit, "actor exits");
            ExitCode::SUCCESS
        }
        Err(e) => {
            let code = darl_protocol::failure(&format!("darl-actor {}", cfg.actor_id), &e);
            match e {
                ActorError::OutOfStep { .. } => ExitCode::from(EXIT_OUT_OF_STEP),
                _ => code,
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use darl_sim::Robot;

    #[test]
    fn argv_parses_back_to_the_same_arguments() {
        // Every field away from its default, so that a flag argv() forgot shows up.
        let a = ActorArgs {
            actor_id: 3,
            task: Task::new(Robot::Walker2d),
            envs: 7,
            steps: 11,
            seed: 5,
            prefix: "run_1".into(),
            root: "/tmp/bus root".into(),
            perturb: "gravity".parse().expect("perturb"),
            send_timeout: 2.5,
            checkpoint_every: 4,
            keep_checkpoints: 3,
            checkpoint_dir: "/tmp/ck".into(),
            resume_round: Some(8),
            restart: true,
        };
        assert_eq!(
            ActorArgs::try_parse_from(a.argv().with_program("darl-actor")).expect("parses"),
            a
        );
    }
}
