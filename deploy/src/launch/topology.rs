//! A run's processes as a topology file (`deploy/topologies/*.toml`) describes
//! them, checked before anything starts.

use anyhow::{Context, Result, bail};
use darl_learner::Algo;
use darl_protocol::bus;
use darl_sim::{Perturb, Task};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// A run's processes, as written in `deploy/topologies/*.toml`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Topology {
    /// Task every actor runs.
    pub task: Task,
    /// Number of actor processes.
    pub actors: usize,
    /// Envs each actor steps (its share of the run's envs).
    #[serde(default = "default_envs")]
    pub envs_per_actor: usize,
    /// Steps per env per round (samples per round = actors × envs × steps).
    pub steps: usize,
    /// PPO rounds (`iterations` is its old name).
    #[serde(alias = "iterations")]
    pub rounds: u32,
    /// Random seed (envs, networks, samples).
    #[serde(default)]
    pub seed: u64,
    /// Perturbation of the actors' envs: none, gravity, dof_damping, ...
    #[serde(default, with = "by_name")]
    pub perturb: Perturb,
    /// Most restarts of crashed actors before the run gives up.
    #[serde(default = "default_restarts")]
    pub max_restarts: u32,
    /// Checkpoint every this many rounds (0: never).
    #[serde(default = "default_checkpoint_every")]
    pub checkpoint_every: u32,
    /// Checkpoint files each process keeps, its newest (0: all; `darl expert` keeps
    /// all to pick its best policy). Two always hold the newest complete round.
    #[serde(
        default = "default_keep_checkpoints",
        skip_serializing_if = "is_default_keep_checkpoints"
    )]
    pub keep_checkpoints: u32,
    /// An actor silent for this many seconds is killed and restarted.
    #[serde(default = "default_heartbeat_timeout")]
    pub heartbeat_timeout_s: f64,
    /// Record every topic into `run.mcap` (and audit it at the end).
    #[serde(default = "default_true")]
    pub record: bool,
    /// Initial log-std of the policy (default: PPO's).
    #[serde(default)]
    pub init_log_std: Option<f32>,
    /// PPO passes over each round's samples (default: the paper's 10).
    #[serde(default)]
    pub ppo_epochs: Option<usize>,
    /// PPO minibatches per pass (default: the paper's 5; at most the round's samples).
    #[serde(default)]
    pub ppo_minibatches: Option<usize>,
    /// Learn a reward with this method (darl, gail, gail-b, gail-e, ...) instead of
    /// training on the true reward; needs `demos`.
    #[serde(default, with = "by_name::optional")]
    pub algo: Option<Algo>,
    /// Expert demonstrations for reward learning.
    #[serde(default)]
    pub demos: Option<PathBuf>,
    /// Keep every discriminator of a single-discriminator method (snapshots.ensemble).
    #[serde(default)]
    pub keep_snapshots: bool,
    /// Departures from the default reward-learning settings (`[reward_options]`:
    /// eta, g_steps, d_steps, ensemble_space, d_learner, disc_data).
    #[serde(default)]
    pub reward_options: darl_learner::RewardOverrides,
    /// Train a fresh policy on this frozen reward: the launcher starts a reward server
    /// with it on the run's bus and the learner queries it each round.
    #[serde(default)]
    pub reward_ensemble: Option<PathBuf>,
    /// The machines of a run across hosts (`[[hosts]]`: name, endpoint); none: every
    /// role on this host, over iceoryx2 alone.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub hosts: Vec<Host>,
    /// Which host runs the learner and how many actors each host runs (with `hosts`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub placement: Option<Placement>,
    /// A file holding the run's `user:password` (mode 0600, the same file on every
    /// host); a run across hosts needs it, or `DARL_CLUSTER_CREDENTIALS` naming one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub credentials: Option<PathBuf>,
}

/// One machine of a run across hosts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Host {
    /// Its name, as `darl run --host <name>` and the placement use it.
    pub name: String,
    /// The zenoh endpoint its bridge listens on, reachable from the other hosts
    /// (`tcp/<address>:<port>`).
    pub endpoint: String,
}

/// Where the roles of a run across hosts run. The recorder and a reward server run
/// on the learner's host: every host's traffic arrives there.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Placement {
    /// The learner's host.
    pub learner: String,
    /// Actor groups in actor-id order (their counts add up to `actors`).
    pub actors: Vec<ActorGroup>,
}

/// Some actors on one host.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ActorGroup {
    /// The host.
    pub host: String,
    /// How many actors.
    pub count: usize,
}

fn default_envs() -> usize {
    20
}
fn default_restarts() -> u32 {
    10
}
fn default_checkpoint_every() -> u32 {
    10
}
fn default_keep_checkpoints() -> u32 {
    darl_learner::checkpoint::SAFE_KEEP
}
// Left out of a written topology at its default, so that runs begun before the field
// existed still match their topology.toml and resume.
fn is_default_keep_checkpoints(k: &u32) -> bool {
    *k == default_keep_checkpoints()
}
fn default_heartbeat_timeout() -> f64 {
    60.0
}
fn default_true() -> bool {
    true
}

impl Topology {
    /// A topology with the defaults of the optional fields.
    pub fn new(
        task: Task,
        actors: usize,
        envs_per_actor: usize,
        steps: usize,
        rounds: u32,
    ) -> Self {
        Self {
            task,
            actors,
            envs_per_actor,
            steps,
            rounds,
            seed: 0,
            perturb: Perturb::NONE,
            max_restarts: default_restarts(),
            checkpoint_every: default_checkpoint_every(),
            keep_checkpoints: default_keep_checkpoints(),
            heartbeat_timeout_s: default_heartbeat_timeout(),
            record: true,
            init_log_std: None,
            ppo_epochs: None,
            ppo_minibatches: None,
            algo: None,
            demos: None,
            keep_snapshots: false,
            reward_options: Default::default(),
            reward_ensemble: None,
            hosts: Vec::new(),
            placement: None,
            credentials: None,
        }
    }

    /// Reads and checks a topology file.
    pub fn load(path: &Path) -> Result<Self> {
        let text =
            std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
        let t: Self =
            toml::from_str(&text).with_context(|| format!("parsing {}", path.display()))?;
        t.validate()?;
        Ok(t)
    }

    /// Checks the numbers make a run.
    pub fn validate(&self) -> Result<()> {
        anyhow::ensure!(
            self.actors >= 1 && self.actors <= bus::MAX_PORTS,
            "actors must be 1..={}",
            bus::MAX_PORTS
        );
        anyhow::ensure!(
            self.envs_per_actor >= 1 && self.steps >= 1 && self.rounds >= 1,
            "envs_per_actor, steps and rounds must be positive"
        );
        anyhow::ensure!(
            self.heartbeat_timeout_s > 0.0
                && self.heartbeat_timeout_s <= darl_protocol::argv::MAX_SECONDS,
            "heartbeat_timeout_s must be positive and at most {:e}, not {}",
            darl_protocol::argv::MAX_SECONDS,
            self.heartbeat_timeout_s
        );
        let samples = self.actors * self.envs_per_actor * self.steps;
        anyhow::ensure!(self.ppo_epochs != Some(0), "ppo_epochs must be at least 1");
        if let Some(s) = self.init_log_std {
            anyhow::ensure!(
                s.is_finite() && (-20.0..=2.0).contains(&s),
                "init_log_std must be in -20..=2 (σ = e^init_log_std), not {s}"
            );
        }
        if let Some(m) = self.ppo_minibatches {
            anyhow::ensure!(
                (1..=samples).contains(&m),
                "ppo_minibatches must be 1..={samples} (the round's samples), not {m}"
            );
        }
        if let Some(e) = &self.reward_ensemble {
            anyhow::ensure!(
                self.algo.is_none(),
                "a topology either learns a reward (algo) or uses one (reward_ensemble)"
            );
            darl_reward::Ensemble::load_for(
                e,
                self.task.name(),
                self.task.obs_dim(),
                self.task.act_dim(),
            )
            .with_context(|| format!("reward_ensemble {}", e.display()))?;
        }
        match (self.algo, &self.demos) {
            (None, None) => anyhow::ensure!(
                self.reward_options.is_empty() && !self.keep_snapshots,
                "reward_options and keep_snapshots need an algo to learn a reward with"
            ),
            (None, Some(_)) => bail!("demos are given but no algo to learn a reward with"),
            (Some(algo), None) => bail!("algo {algo} needs demos"),
            (Some(algo), Some(d)) => {
                let mut rc = darl_learner::RewardConfig::defaults(algo, self.task)?;
                self.reward_options.apply(&mut rc)?;
                let demos = darl_learner::expert::Demos::load(d)
                    .with_context(|| format!("loading demos {}", d.display()))?;
                let (od, ad) = (self.task.obs_dim(), self.task.act_dim());
                anyhow::ensure!(
                    demos.task == self.task.name() && demos.obs_dim == od && demos.act_dim == ad,
                    "{} holds demos of {} ({} obs, {} actions), the topology runs {} ({od} obs, {ad} actions)",
                    d.display(),
                    demos.task,
                    demos.obs_dim,
                    demos.act_dim,
                    self.task
                );
            }
        }
        self.validate_hosts()
    }

    fn validate_hosts(&self) -> Result<()> {
        let Some(p) = &self.placement else {
            anyhow::ensure!(
                self.hosts.is_empty(),
                "[[hosts]] need a [placement] (learner = \"<host>\", actors = [{{ host = \"<host>\", count = <n> }}, ...])"
            );
            return Ok(());
        };
        anyhow::ensure!(
            !self.hosts.is_empty(),
            "[placement] needs the [[hosts]] it names"
        );
        let mut names = std::collections::BTreeSet::new();
        for h in &self.hosts {
            anyhow::ensure!(
                !h.name.is_empty()
                    && h.name.len() <= 32
                    && h.name
                        .bytes()
                        .all(|b| b.is_ascii_alphanumeric() || b == b'-' || b == b'_'),
                "host name '{}' must be 1-32 letters, digits, '-' or '_'",
                h.name
            );
            anyhow::ensure!(
                names.insert(h.name.as_str()),
                "host '{}' is listed twice",
                h.name
            );
            anyhow::ensure!(
                h.endpoint.starts_with("tcp/") && h.endpoint[4..].rsplit_once(':').is_some(),
                "host '{}': endpoint '{}' must be tcp/<address>:<port> (the build speaks TCP only)",
                h.name,
                h.endpoint
            );
        }
        let known = |h: &str, what: &str| {
            anyhow::ensure!(
                names.contains(h),
                "{what} host '{h}' is not among [[hosts]] ({})",
                names.iter().copied().collect::<Vec<_>>().join(", ")
            );
            Ok(())
        };
        known(&p.learner, "the learner's")?;
        let mut total = 0;
        for g in &p.actors {
            known(&g.host, "an actor group's")?;
            anyhow::ensure!(g.count >= 1, "actor group on '{}' has no actors", g.host);
            total += g.count;
        }
        anyhow::ensure!(
            total == self.actors,
            "the placement's actor groups hold {total} actors, the topology has actors = {}",
            self.actors
        );
        // The learner's host's bridge is one more publisher of chunks there.
        anyhow::ensure!(
            self.actors < bus::MAX_PORTS,
            "a run across hosts has at most {} actors",
            bus::MAX_PORTS - 1
        );
        // With one file each, hosts stopped a checkpoint apart share no round.
        anyhow::ensure!(
            self.keep_checkpoints != 1,
            "a run across hosts keeps at least 2 checkpoint files per process \
             (keep_checkpoints = 0 or >= 2, not 1): hosts stopped a checkpoint apart must \
             share a round to resume from"
        );
        Ok(())
    }

    /// Whether the roles are spread over several hosts.
    pub fn is_cluster(&self) -> bool {
        self.placement.is_some()
    }

    /// The host of each actor id (all `None` on one host).
    pub fn actor_hosts(&self) -> Vec<Option<&str>> {
        match &self.placement {
            None => vec![None; self.actors],
            Some(p) => p
                .actors
                .iter()
                .flat_map(|g| std::iter::repeat_n(Some(g.host.as_str()), g.count))
                .collect(),
        }
    }

    /// The actor ids `host` runs (every actor for `None` on one host).
    pub fn actors_on(&self, host: Option<&str>) -> Vec<usize> {
        self.actor_hosts()
            .into_iter()
            .enumerate()
            .filter(|(_, h)| h.is_none() || *h == host)
            .map(|(i, _)| i)
            .collect()
    }

    /// The host named `name`.
    pub fn host(&self, name: &str) -> Result<&Host> {
        self.hosts.iter().find(|h| h.name == name).with_context(|| {
            let all: Vec<&str> = self.hosts.iter().map(|h| h.name.as_str()).collect();
            format!(
                "no host '{name}' in the topology (hosts: {})",
                all.join(", ")
            )
        })
    }

    /// Samples per round.
    pub fn samples_per_round(&self) -> usize {
        self.actors * self.envs_per_actor * self.steps
    }
}

/// Fields written by name (`perturb = "gravity"`, `algo = "gail-e"`), as their
/// `Display` prints them and their `FromStr` reads them.
mod by_name {
    use serde::{Deserialize, Deserializer, Serializer, de::Error};
    use std::fmt::Display;
    use std::str::FromStr;

    pub fn serialize<T: Display, S: Serializer>(v: &T, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(v)
    }

    pub fn deserialize<'de, T, D>(d: D) -> Result<T, D::Error>
    where
        T: FromStr<Err: Display>,
        D: Deserializer<'de>,
    {
        String::deserialize(d)?.parse().map_err(D::Error::custom)
    }

    pub mod optional {
        use super::*;

        pub fn serialize<T: Display, S: Serializer>(
            v: &Option<T>,
            s: S,
        ) -> Result<S::Ok, S::Error> {
            match v {
                Some(v) => s.collect_str(v),
                None => s.serialize_none(),
            }
        }

        pub fn deserialize<'de, T, D>(d: D) -> Result<Option<T>, D::Error>
        where
            T: FromStr<Err: Display>,
            D: Deserializer<'de>,
        {
            Option::<String>::deserialize(d)?
                .map(|t| t.parse().map_err(D::Error::custom))
                .transpose()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use darl_sim::Robot;

    #[test]
    fn a_topology_writes_its_names_and_reads_back_the_same() {
        let mut t = Topology::new(Task::new(Robot::Hopper), 2, 4, 8, 3);
        t.perturb = "gravity+dof_damping".parse().expect("perturb");
        t.algo = Some(Algo::GailE);
        t.demos = Some("demos.bin".into());
        let text = toml::to_string(&t).expect("toml");
        assert!(text.contains("perturb = \"gravity+dof_damping\""), "{text}");
        assert!(text.contains("algo = \"gail-e\""), "{text}");
        assert!(text.contains("rounds = 3"), "{text}");
        let back: Topology = toml::from_str(&text).expect("parse");
        assert_eq!(
            (back.perturb, back.algo, back.rounds),
            (t.perturb, t.algo, 3)
        );
    }

    #[test]
    fn old_files_still_read_and_bad_names_are_refused_with_the_choices() {
        let old = "task = \"hopper\"\nactors = 1\nsteps = 10\niterations = 4\n";
        let t: Topology = toml::from_str(old).expect("old name");
        assert_eq!((t.rounds, t.perturb, t.algo), (4, Perturb::NONE, None));
        let bad = format!("{old}perturb = \"gravty\"\n");
        let e = toml::from_str::<Topology>(&bad)
            .expect_err("typo")
            .to_string();
        assert!(e.contains("gravty") && e.contains("dof_damping"), "{e}");
        let bad = format!("{old}algo = \"gial\"\n");
        let e = toml::from_str::<Topology>(&bad)
            .expect_err("typo")
            .to_string();
        assert!(e.contains("gial"), "{e}");
    }

    #[test]
    fn a_run_across_hosts_keeping_one_checkpoint_file_is_refused() {
        let text = "task = \"hopper\"\nactors = 1\nsteps = 10\nrounds = 4\n\
                    [[hosts]]\nname = \"a\"\nendpoint = \"tcp/10.0.0.1:7447\"\n\
                    [[hosts]]\nname = \"b\"\nendpoint = \"tcp/10.0.0.2:7447\"\n\
                    [placement]\nlearner = \"a\"\nactors = [{ host = \"b\", count = 1 }]\n";
        let mut t: Topology = toml::from_str(text).expect("topology");
        t.validate().expect("the default keeps 2");
        t.keep_checkpoints = 1;
        let e = t.validate().expect_err("one file").to_string();
        assert!(e.contains("keep_checkpoints = 0 or >= 2"), "{e}");
        t.keep_checkpoints = 0;
        t.validate().expect("all kept");
    }

    #[test]
    fn reward_options_without_an_algo_are_refused() {
        let mut t = Topology::new(Task::new(Robot::Hopper), 1, 1, 10, 1);
        t.reward_options.eta = Some(0.0);
        let e = t.validate().expect_err("no algo").to_string();
        assert!(e.contains("reward_options"), "{e}");
    }

    #[test]
    fn ppo_options_outside_the_round_are_refused() {
        // 1 actor × 1 env × 10 steps: 10 samples a round.
        let mut t = Topology::new(Task::new(Robot::Hopper), 1, 1, 10, 1);
        t.ppo_minibatches = Some(10);
        t.ppo_epochs = Some(3);
        t.validate().expect("10 minibatches of one sample");
        t.ppo_minibatches = Some(11);
        let e = t
            .validate()
            .expect_err("more minibatches than samples")
            .to_string();
        assert!(e.contains("ppo_minibatches must be 1..=10"), "{e}");
        t.ppo_minibatches = None;
        t.init_log_std = Some(f32::NAN);
        let e = t.validate().expect_err("NaN σ").to_string();
        assert!(e.contains("init_log_std must be in"), "{e}");
        t.init_log_std = Some(-1.6);
        t.validate().expect("σ 0.2");
        t.ppo_epochs = Some(0);
        let e = t.validate().expect_err("no epoch").to_string();
        assert!(e.contains("ppo_epochs"), "{e}");
    }
}
