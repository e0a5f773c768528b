//! How each role process is started: its command line, built from the role's own
//! argument struct (so a flag the role does not parse cannot be sent), and its log.

use super::Topology;
use super::bus_dir::BusDir;
use anyhow::{Context, Result};
use darl_actor::cli::{ActorArgs, DEFAULT_SEND_TIMEOUT_S};
use darl_learner::cli::LearnerArgs;
use darl_protocol::record::Payloads;
use darl_protocol::{Argv, bus};
use darl_recorder::cli::RecorderArgs;
use darl_reward_server::cli::ServeArgs;
use std::path::Path;
use std::process::Stdio;
use tokio::process::{Child, Command};

/// The command lines of one run's roles.
pub(super) struct Roles<'a> {
    pub topo: &'a Topology,
    pub out: &'a Path,
    pub bus: &'a BusDir,
    /// The checkpoint round a resumed run starts from.
    pub resume: Option<u32>,
    /// The binary every role is a subcommand of (this `darl`).
    pub exe: &'a Path,
    /// What the recorder keeps of the large payloads.
    pub payloads: Payloads,
}

impl Roles<'_> {
    pub fn learner(&self) -> Argv {
        let t = self.topo;
        // Reward learning needs both (Topology::validate); its options only with it.
        let learns = t.algo.is_some() && t.demos.is_some();
        let args = LearnerArgs {
            task: t.task,
            actors: t.actors,
            envs_per_actor: t.envs_per_actor,
            steps: t.steps,
            rounds: t.rounds,
            seed: t.seed,
            prefix: self.bus.prefix.clone(),
            root: self.bus.root.clone(),
            out: self.out.to_path_buf(),
            checkpoint_every: t.checkpoint_every,
            keep_checkpoints: t.keep_checkpoints,
            init_log_std: t.init_log_std,
            ppo_epochs: t.ppo_epochs,
            ppo_minibatches: t.ppo_minibatches,
            algo: t.algo.filter(|_| learns),
            demos: t.demos.clone().filter(|_| learns),
            keep_snapshots: learns && t.keep_snapshots,
            overrides: if learns {
                t.reward_options.clone()
            } else {
                Default::default()
            },
            reward_service: t
                .reward_ensemble
                .as_ref()
                .map(|_| bus::service::REWARD.into()),
            resume_round: self.resume,
        };
        subcommand("learner", args.argv())
    }

    /// Actor `i`; `restart` (after a crash) ignores the resume round and takes the
    /// learner's current policy.
    pub fn actor(&self, i: usize, restart: bool) -> Argv {
        let t = self.topo;
        let args = ActorArgs {
            actor_id: i as u32,
            task: t.task,
            envs: t.envs_per_actor,
            steps: t.steps,
            seed: t.seed,
            prefix: self.bus.prefix.clone(),
            root: self.bus.root.clone(),
            perturb: t.perturb,
            send_timeout: DEFAULT_SEND_TIMEOUT_S,
            checkpoint_every: t.checkpoint_every,
            keep_checkpoints: t.keep_checkpoints,
            checkpoint_dir: darl_learner::checkpoint::dir(self.out),
            resume_round: self.resume.filter(|_| !restart),
            restart,
        };
        subcommand("actor", args.argv())
    }

    pub fn reward_server(&self, ensemble: &Path, ready: &Path) -> Argv {
        let args = ServeArgs {
            prefix: Some(self.bus.prefix.clone()),
            root: Some(self.bus.root.clone()),
            ready_file: Some(ready.to_path_buf()),
            ..ServeArgs::new(ensemble.to_path_buf())
        };
        subcommand("serve", args.argv())
    }

    pub fn recorder(&self, mcap: &Path, ready: &Path) -> Argv {
        let args = RecorderArgs {
            prefix: Some(self.bus.prefix.clone()),
            root: Some(self.bus.root.clone()),
            out: mcap.to_path_buf(),
            config: Some(self.out.join("topology.toml")),
            ready_file: Some(ready.to_path_buf()),
            reward_service: self
                .topo
                .reward_ensemble
                .iter()
                .map(|_| bus::service::REWARD.into())
                .collect(),
            payloads: self.payloads,
        };
        subcommand("recorder", args.argv())
    }
}

/// `darl <name> <args>`: every role is a subcommand of this same binary.
fn subcommand(name: &str, args: Argv) -> Argv {
    let mut v = Argv::new(&[name]);
    v.extend(args);
    v
}

/// Starts `bin args`, its stdout and stderr appended to `log`.
pub(super) fn spawn(bin: &Path, args: Argv, log: &Path) -> Result<Child> {
    let file = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(log)
        .with_context(|| format!("opening {}", log.display()))?;
    let err = file.try_clone()?;
    Command::new(bin)
        .args(args.into_vec())
        .env(
            "RUST_LOG",
            std::env::var("RUST_LOG").unwrap_or_else(|_| "info".into()),
        )
        .stdout(Stdio::from(file))
        .stderr(Stdio::from(err))
        .kill_on_drop(true)
        .spawn()
        .with_context(|| format!("starting {}", bin.display()))
}

/// Like [`spawn`], at a lower CPU priority (through `nice` when it exists): the
/// recorder's compression must not take cores from the actors and the learner,
/// whose rounds wait on each other.
pub(super) fn spawn_niced(bin: &Path, args: Argv, log: &Path) -> Result<Child> {
    let nice = ["/usr/bin/nice", "/bin/nice"]
        .into_iter()
        .map(Path::new)
        .find(|p| p.exists());
    match nice {
        Some(n) => {
            let mut a = Argv::new(&["-n", "10"]);
            a.arg(bin.as_os_str());
            a.extend(args);
            spawn(n, a, log)
        }
        None => spawn(bin, args, log),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;
    use darl_sim::{Robot, Task};

    /// The role's arguments from its command line, which starts with its subcommand.
    fn parse<A: Parser>(argv: Argv, subcommand: &str) -> A {
        let v = argv.into_vec();
        assert_eq!(v[0], subcommand);
        A::try_parse_from(std::iter::once("darl".into()).chain(v.into_iter().skip(1)))
            .expect("the role parses its command line")
    }

    fn roles_of(topo: &Topology, f: impl FnOnce(&Roles)) {
        let bus = BusDir::new();
        let out = Path::new("/tmp/darl-roles-test");
        f(&Roles {
            topo,
            out,
            bus: &bus,
            resume: Some(4),
            exe: Path::new("darl"),
            payloads: Payloads::Digest,
        });
    }

    #[test]
    fn every_role_parses_its_command_line() {
        let mut t = Topology::new(Task::new(Robot::Hopper), 2, 3, 10, 6);
        t.perturb = "gravity".parse().expect("perturb");
        t.algo = Some(darl_learner::Algo::Darl);
        t.demos = Some("demos.bin".into());
        t.reward_options.eta = Some(0.5);
        t.ppo_minibatches = Some(20);
        roles_of(&t, |r| {
            let l: LearnerArgs = parse(r.learner(), "learner");
            assert_eq!(
                (l.rounds, l.algo, l.overrides.eta, l.resume_round),
                (6, t.algo, Some(0.5), Some(4))
            );
            assert_eq!((l.ppo_epochs, l.ppo_minibatches), (None, Some(20)));
            let a: ActorArgs = parse(r.actor(1, true), "actor");
            assert_eq!(
                (a.actor_id, a.perturb, a.resume_round, a.restart),
                (1, t.perturb, None, true)
            );
            let a: ActorArgs = parse(r.actor(0, false), "actor");
            assert_eq!((a.resume_round, a.restart), (Some(4), false));
            let s: ServeArgs = parse(
                r.reward_server(Path::new("r.ensemble"), Path::new("ready")),
                "serve",
            );
            assert_eq!(s.prefix.as_deref(), Some(r.bus.prefix.as_str()));
            let c: RecorderArgs = parse(
                r.recorder(Path::new("run.mcap"), Path::new("ready")),
                "recorder",
            );
            assert!(c.reward_service.is_empty());
            assert_eq!(c.payloads, Payloads::Digest);
        });
    }
}
