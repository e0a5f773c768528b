//! The learner's command line, shared by `darl-learner` and `darl learner`.

use crate::worker::{WorkerConfig, run};
use crate::{PolicyFile, PpoConfig, Provenance};
use anyhow::{Context, Result};
use clap::Parser;
use darl_protocol::Argv;
use darl_sim::Task;
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of the learner process.
#[derive(Debug, Clone, PartialEq, Parser)]
#[command(name = "darl-learner", about = "DARL-rs learner")]
pub struct LearnerArgs {
    #[arg(long)]
    /// Robot task (robot and variant, e.g. `hopper`).
    pub task: Task,
    #[arg(long)]
    /// Actors contributing to each round.
    pub actors: usize,
    #[arg(long, default_value_t = 20)]
    /// Envs each actor steps (its share of the run's envs).
    pub envs_per_actor: usize,
    /// Steps per env per round.
    #[arg(long)]
    pub steps: usize,
    /// PPO rounds (`--iterations` is its old name).
    #[arg(long, alias = "iterations")]
    pub rounds: u32,
    #[arg(long, default_value_t = 0)]
    /// Random seed (envs, networks, samples).
    pub seed: u64,
    #[arg(long)]
    /// Bus prefix of the run.
    pub prefix: String,
    #[arg(long)]
    /// Bus root folder of the run.
    pub root: PathBuf,
    /// Run folder for metrics.jsonl, policy.bin and checkpoints/.
    #[arg(long)]
    pub out: PathBuf,
    /// Checkpoint every this many rounds (0: never).
    #[arg(long, default_value_t = 0)]
    pub checkpoint_every: u32,
    /// Keep only the newest this many checkpoint files (0: all).
    #[arg(long, default_value_t = 0)]
    pub keep_checkpoints: u32,
    /// Initial log-std of the policy (default: PPO's).
    #[arg(long, allow_hyphen_values = true)]
    pub init_log_std: Option<f32>,
    /// PPO passes over each rollout (default: the paper's 10).
    #[arg(long)]
    pub ppo_epochs: Option<usize>,
    /// PPO minibatches per pass (default: the paper's 5).
    #[arg(long)]
    pub ppo_minibatches: Option<usize>,
    /// Learn a reward with this method (darl, gail, ...) from --demos; without it PPO
    /// trains on the true reward.
    #[arg(long)]
    pub algo: Option<crate::Algo>,
    /// Expert demonstrations for reward learning.
    #[arg(long)]
    pub demos: Option<PathBuf>,
    /// Keep every discriminator snapshot of a single-discriminator method in
    /// `<out>/snapshots.ensemble` (for the policy-dependency analysis).
    #[arg(long)]
    pub keep_snapshots: bool,
    /// Departures from the default reward-learning settings (need --algo).
    #[command(flatten)]
    pub overrides: crate::RewardOverrides,
    /// Train on the rewards of this reward-server service on the run's bus.
    #[arg(long, conflicts_with = "algo")]
    pub reward_service: Option<String>,
    /// Resume from the checkpoint of this round in `<out>/checkpoints`.
    #[arg(long)]
    pub resume_round: Option<u32>,
}

impl LearnerArgs {
    /// The command line that parses back to these arguments (for launchers).
    pub fn argv(&self) -> Argv {
        let mut v = Argv::default();
        v.flag("task", self.task)
            .flag("actors", self.actors)
            .flag("envs-per-actor", self.envs_per_actor)
            .flag("steps", self.steps)
            .flag("rounds", self.rounds)
            .flag("seed", self.seed)
            .flag("prefix", &self.prefix)
            .path("root", &self.root)
            .path("out", &self.out)
            .flag("checkpoint-every", self.checkpoint_every)
            .flag("keep-checkpoints", self.keep_checkpoints)
            .opt("init-log-std", self.init_log_std)
            .opt("ppo-epochs", self.ppo_epochs)
            .opt("ppo-minibatches", self.ppo_minibatches)
            .opt("algo", self.algo)
            .opt_path("demos", self.demos.as_deref())
            .switch("keep-snapshots", self.keep_snapshots)
            .extend(self.overrides.argv())
            .opt("reward-service", self.reward_service.as_ref())
            .opt("resume-round", self.resume_round);
        v
    }
}

/// Runs the learner from its arguments inside a span; maps the outcome to an exit code.
pub fn main(a: LearnerArgs) -> ExitCode {
    let span = tracing::info_span!("learner");
    let _guard = span.enter();
    match run_main(a) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => darl_protocol::failure("darl-learner", &*e),
    }
}

fn run_main(a: LearnerArgs) -> Result<()> {
    // As `--eta` did (clap's `requires = "algo"`) before it joined the overrides.
    anyhow::ensure!(
        a.algo.is_some() || a.overrides.is_empty(),
        "--eta, --g-steps, --d-steps, --ensemble-space, --d-learner, --disc-data and --grad-penalty need --algo"
    );
    anyhow::ensure!(
        a.actors >= 1 && a.envs_per_actor >= 1 && a.steps >= 1 && a.rounds >= 1,
        "--actors, --envs-per-actor, --steps and --rounds must be at least 1"
    );
    let mut ppo_cfg = PpoConfig {
        samples_per_iter: a.actors * a.envs_per_actor * a.steps,
        ..PpoConfig::default()
    };
    if let Some(s) = a.init_log_std {
        ppo_cfg.init_log_std = s;
    }
    if let Some(e) = a.ppo_epochs {
        ppo_cfg.epochs = e;
    }
    if let Some(m) = a.ppo_minibatches {
        ppo_cfg.minibatches = m;
    }
    ppo_cfg
        .validate()
        .context("--ppo-epochs, --ppo-minibatches")?;
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    let metrics_path = a.out.join("metrics.jsonl");
    let ckpt_dir = crate::checkpoint::dir(&a.out);
    let mut resume = match a.resume_round {
        Some(r) => Some(
            crate::checkpoint::LearnerCheckpoint::load(&ckpt_dir, r)
                .with_context(|| format!("loading the round-{r} checkpoint"))?,
        ),
        None => None,
    };
    // Moved out, not cloned: the checkpoint lives as long as the run, and a copy of
    // the reward learner's memory buffer (the Humanoid's 7.9 GB) with it.
    let resumed_reward = resume.as_mut().map(|c| c.reward.take());
    // A resumed run keeps the metrics of the rounds up to its checkpoint.
    let kept = match a.resume_round {
        Some(r) => keep_rounds_up_to(&metrics_path, r)?,
        None => String::new(),
    };
    let mut metrics = std::fs::File::create(&metrics_path)
        .with_context(|| format!("creating {}", metrics_path.display()))?;
    metrics.write_all(kept.as_bytes())?;
    let cfg = WorkerConfig {
        task: a.task,
        n_actors: a.actors,
        envs_per_actor: a.envs_per_actor,
        steps: a.steps,
        rounds: a.rounds,
        seed: a.seed,
        prefix: a.prefix,
        root: a.root,
        ppo: ppo_cfg,
        checkpoint_every: a.checkpoint_every,
        keep_checkpoints: a.keep_checkpoints,
        checkpoint_dir: ckpt_dir,
        resume,
        reward_service: a.reward_service.clone(),
    };
    let mut reward = match (&a.algo, resumed_reward) {
        (None, _) => None,
        (Some(_), Some(r)) => Some(
            r.context("the checkpoint has no reward learner: it is from a run without --algo")?,
        ),
        (Some(algo), None) => {
            let path = a.demos.as_ref().context("--algo needs --demos")?;
            let demos = crate::expert::Demos::load(path)
                .with_context(|| format!("loading demos {}", path.display()))?;
            let mut rc = crate::RewardConfig::defaults(*algo, a.task)?;
            rc.keep_snapshots = a.keep_snapshots;
            a.overrides.apply(&mut rc)?;
            Some(crate::RewardLearner::new(rc, a.task, &demos, a.seed)?)
        }
    };
    let mut err = None;
    let ppo = run(&cfg, reward.as_mut(), |log| {
        let line = serde_json::to_string(log)
            .map_err(anyhow::Error::from)
            .and_then(|l| Ok(writeln!(metrics, "{l}")?));
        if let Err(e) = line {
            err.get_or_insert(e);
        }
        tracing::info!(round = log.round, ret = log.train_return, "round done");
    })?;
    if let Some(e) = err {
        return Err(e.context("writing metrics.jsonl"));
    }
    let task = cfg.task;
    if let Some(r) = reward.as_mut() {
        let provenance = vec![
            format!(
                "command: {}",
                std::env::args().collect::<Vec<_>>().join(" ")
            ),
            format!("seed: {}", cfg.seed),
            format!(
                "rounds: {} of {} samples; iterations: {}",
                cfg.rounds,
                cfg.ppo.samples_per_iter,
                r.iteration()
            ),
            format!("reward config: {}", serde_json::to_string(r.config())?),
            format!(
                "demos: {}",
                a.demos
                    .as_ref()
                    .map_or("(from checkpoint)".into(), |p| p.display().to_string())
            ),
        ];
        if !r.config().algo.uses_ensemble()
            && let Some(snaps) = r.snapshots()?
        {
            let p = a.out.join("snapshots.ensemble");
            snaps
                .with_provenance(provenance.clone())
                .save(&p)
                .with_context(|| format!("writing {}", p.display()))?;
        }
        let ens = r.export(provenance)?;
        let path = a.out.join("reward.ensemble");
        ens.save(&path)
            .with_context(|| format!("writing {}", path.display()))?;
        tracing::info!(members = ens.len(), path = %path.display(), "reward ensemble written");
    }
    PolicyFile {
        task: task.name().into(),
        obs_dim: task.obs_dim(),
        act_dim: task.act_dim(),
        agent: ppo.agent,
        provenance: Provenance {
            command: std::env::args().collect::<Vec<_>>().join(" "),
            seed: cfg.seed,
            iterations: cfg.rounds,
            env_steps: 0,
            commit: String::new(),
        },
    }
    .save(&a.out.join("policy.bin"))?;
    Ok(())
}

/// The lines of a metrics file whose `iteration` is at most `round`.
fn keep_rounds_up_to(path: &std::path::Path, round: u32) -> Result<String> {
    let text = std::fs::read_to_string(path).unwrap_or_default();
    let mut kept = String::new();
    for line in text.lines() {
        let v: serde_json::Value = match serde_json::from_str(line) {
            Ok(v) => v,
            Err(_) => continue, // a line cut by the crash
        };
        if v["iteration"].as_u64().is_some_and(|i| i <= round as u64) {
            kept.push_str(line);
            kept.push('\n');
        }
    }
    Ok(kept)
}

#[cfg(test)]
mod tests {
    use super::*;
    use darl_sim::Robot;

    #[test]
    fn argv_parses_back_to_the_same_arguments() {
        // Every field away from its default, so that a flag argv() forgot shows up.
        let a = LearnerArgs {
            task: Task::new(Robot::Ant),
            actors: 3,
            envs_per_actor: 7,
            steps: 11,
            rounds: 13,
            seed: 5,
            prefix: "run_1".into(),
            root: "/tmp/bus root".into(),
            out: "/tmp/out".into(),
            checkpoint_every: 4,
            keep_checkpoints: 3,
            init_log_std: Some(-0.5),
            ppo_epochs: Some(4),
            ppo_minibatches: Some(50),
            algo: Some(crate::Algo::GailE),
            demos: Some("/tmp/demos.bin".into()),
            keep_snapshots: true,
            overrides: crate::RewardOverrides {
                eta: Some(0.25),
                ..Default::default()
            },
            reward_service: None,
            resume_round: Some(8),
        };
        assert_eq!(
            LearnerArgs::try_parse_from(a.argv().with_program("darl-learner")).expect("parses"),
            a
        );
        // A fresh policy on a served reward (which excludes --algo).
        let served = LearnerArgs {
            algo: None,
            demos: None,
            keep_snapshots: false,
            overrides: Default::default(),
            reward_service: Some("darl/other".into()),
            ..a
        };
        let back = LearnerArgs::try_parse_from(served.argv().with_program("darl-learner"));
        assert_eq!(back.expect("parses"), served);
        // The old flag name still reads.
        let old = ["x", "--task", "hopper", "--actors", "1", "--steps", "2"];
        let old = old
            .iter()
            .chain(&["--iterations", "9", "--prefix", "p", "--root", "r"]);
        let b = LearnerArgs::try_parse_from(old.chain(&["--out", "o"])).expect("parses");
        assert_eq!(b.rounds, 9);
    }
}
