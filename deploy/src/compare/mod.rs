//! `darl compare`: for every method and seed, learn a reward from the demonstrations
//! in the original robot (`darl learn`), then train a fresh policy on it in a
//! perturbed 20-env transfer task (`darl transfer`); plus the oracle (the true
//! reward) and the transferred policy (GAIL's policy, evaluated as is). Writes
//! `summary.json`, `summary.md`, curves and the per-run JSON into the result folder.
//!
//! Budgets (`--budget`): `paper` gives every method the paper's 100 iterations of
//! Algorithm 2 with its own g_steps (DARL 500 PPO rounds, GAIL 100); `equal-steps`
//! gives every method the same env steps of reward learning (DARL 20 iterations at
//! small scale, GAIL 100). The transfer length `B` is separate (`--transfer-rounds`).
//!
//! Resumable: a run whose JSON is in the result folder is never redone, so a long
//! comparison spreads over sessions (the run folders themselves may be gone; a
//! learned reward that is still needed and missing is learned again). A run JSON made
//! under another budget or `B` is refused, never mixed in.
//!
//! Here: the config, the runs still missing and the loop that makes them;
//! [`learned`]: the learned rewards and the record of which one each result used;
//! [`summary`]: the per-method summary, its table and curves.

use crate::expert::Scale;
use crate::transfer::{
    RewardSource, TransferConfig, TransferReport, evaluate_in_transfer, mean_se,
};
use anyhow::{Context, Result};
use darl_learner::Algo;
use darl_protocol::record::Payloads;
use darl_sim::Task;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

pub mod learned;
pub mod summary;

use learned::ensure_learned;
pub use learned::{current_reward, learn_record, learn_record_of, learned_digest, set_aside};
pub use summary::{MethodSummary, Summary, write_summary};

/// Sizes of a comparison.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum CompareScale {
    /// For tests: 1,000-sample rounds, 10 rounds of reward learning, 8 of transfer.
    Tiny,
    /// Fits a session: 10,000-sample rounds, 1M env steps of reward learning and
    /// 500k of transfer training per run.
    Small,
    /// The paper's: 5M env steps of reward learning, 10M of transfer training.
    Paper,
}

impl CompareScale {
    /// PPO rounds of reward learning, the same env-step budget for every method.
    pub fn learn_rounds(self) -> u32 {
        match self {
            Self::Tiny => 10,
            Self::Small => 100,
            Self::Paper => 500,
        }
    }
    /// PPO rounds of transfer training (`B`).
    pub fn transfer_rounds(self) -> u32 {
        match self {
            Self::Tiny => 8,
            Self::Small => 50,
            Self::Paper => 1000,
        }
    }
    /// Samples per PPO round.
    pub fn samples_per_round(self) -> usize {
        match self {
            Self::Tiny => 1_000,
            _ => 10_000,
        }
    }
    fn learn_scale(self) -> Scale {
        match self {
            Self::Tiny => Scale::Tiny,
            _ => Scale::Paper,
        }
    }
}

/// How much reward learning each method gets.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Budget {
    /// The paper's protocol: every method runs the paper's iterations of Algorithm 2
    /// (100; 2 at tiny scale) with its own g_steps and d_steps.
    Paper,
    /// The same env steps of reward learning for every method (the scale's
    /// learn_rounds), so a method with larger g_steps gets fewer iterations.
    EqualSteps,
}

impl Budget {
    /// Iterations of Algorithm 2 for a method with `g_steps` on `task` at `scale`.
    pub fn iterations(self, task: Task, g_steps: usize, scale: CompareScale) -> u32 {
        match (self, scale) {
            (Self::Paper, CompareScale::Tiny) => 2,
            (Self::Paper, _) => darl_reward::paper::iterations(task.name()),
            (Self::EqualSteps, _) => (scale.learn_rounds() / g_steps.max(1) as u32).max(1),
        }
    }
}

impl std::fmt::Display for Budget {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::Paper => "paper",
            Self::EqualSteps => "equal-steps",
        })
    }
}

/// What one method's numbers stand on (recorded per method and per run).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct MethodBudget {
    /// The rule that set the learning budget.
    pub budget: Budget,
    /// Iterations of Algorithm 2 (0 for the oracle).
    pub iterations: u32,
    /// PPO rounds of reward learning (iterations × g_steps).
    pub ppo_rounds: u32,
    /// Env steps of reward learning.
    pub env_steps: u64,
    /// Ensemble members of the learned reward (None for the oracle).
    pub members: Option<usize>,
    /// PPO rounds `B` of the fresh policy in the transfer task (0 for the
    /// transferred policy, which is evaluated as it is).
    pub transfer_rounds: u32,
}

/// A comparison.
#[derive(Debug, Clone)]
pub struct CompareConfig {
    /// Robot task (robot and variant, e.g. `hopper`).
    pub task: Task,
    /// Perturbation of the transfer task.
    pub perturb: String,
    /// Methods whose rewards are compared (GAIL is learned too, for the transferred policy).
    pub algos: Vec<Algo>,
    /// Seeds 0..seeds.
    pub seeds: u64,
    /// Size.
    pub scale: CompareScale,
    /// Learning budget rule.
    pub budget: Budget,
    /// PPO rounds `B` of every transfer run.
    pub transfer_rounds: u32,
    /// Departures from the paper's reward-learning settings, for every method.
    pub overrides: darl_learner::RewardOverrides,
    /// Demonstrations.
    pub demos: PathBuf,
    /// Result folder (summary, table, curves, per-run JSON).
    pub out: PathBuf,
    /// Folder of the reward-learning runs (shared by the comparisons of one task).
    pub learn_dir: PathBuf,
    /// Folder of the transfer runs.
    pub runs_dir: PathBuf,
    /// The command line, stored in the summary.
    pub command: String,
    /// Delete a finished run's checkpoints, and its run.mcap once its audit passed:
    /// a campaign then keeps megabytes per run instead of up to 2 GB (a Humanoid
    /// reward-learning run's whole recording: 42 GB). Off, the run folders stay whole
    /// (`darl dynamics-check` and `darl ensemble members` read them). On, the runs
    /// record digests of their trajectories ([`Payloads::Digest`]), all that the
    /// audit before the deletion reads (a run that fails it keeps its digests).
    pub prune: bool,
    /// Only this machine's share of the runs (a campaign spread over machines).
    pub share: Option<Share>,
}

/// Machine `k` of `n` (written `k/n`, `1 <= k <= n`): the runs whose key hashes to
/// it. The key is (robot, the method whose reward the run needs, seed), so one
/// machine learns a reward and makes every transfer run that uses it, and the
/// machines' result folders merge without a conflict.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Share {
    /// This machine, 1-based.
    pub k: u32,
    /// Machines in all.
    pub n: u32,
}

impl std::str::FromStr for Share {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        let bad = || format!("share '{s}' must be k/n with 1 <= k <= n, e.g. 2/3");
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let (k, n): (u32, u32) = (
            k.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        if k == 0 || n == 0 || k > n {
            return Err(bad());
        }
        Ok(Self { k, n })
    }
}

impl std::fmt::Display for Share {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.k, self.n)
    }
}

impl Share {
    /// Whether the run of `method` (its reward's method: GAIL's for the transferred
    /// policy and for GAIL-E, whose reward is made from GAIL's run) on `task` with
    /// `seed` is this machine's.
    pub fn takes(&self, task: Task, method: &str, seed: u64) -> bool {
        let method = if method == TRANSFERRED || method == Algo::GailE.name() {
            Algo::Gail.name()
        } else {
            method
        };
        let key = format!("{}/{method}/{seed}", task.name());
        crc32fast::hash(key.as_bytes()) % self.n == self.k - 1
    }
}

/// The transferred-policy baseline's per-seed JSON.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct TransferredPolicy {
    /// GAIL's policy from the original robot.
    pub policy: String,
    /// Seed of the transfer task.
    pub seed: u64,
    /// Mean deterministic return over the 20 envs.
    pub final_return: f64,
    /// Its standard error.
    pub final_return_se: f64,
    /// Per-episode returns.
    pub final_returns: Vec<f64>,
    /// The budget of the GAIL run it comes from.
    #[serde(default)]
    pub budget: Option<MethodBudget>,
    /// The digest of that run's reward, which names the run (None in files written
    /// before it was recorded).
    #[serde(default)]
    pub reward_digest: Option<String>,
}

/// A transfer run's per-seed JSON: the report and the budget behind it.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct CompareRun {
    /// The learning and transfer budget (None in files written before it was recorded).
    #[serde(default)]
    pub budget: Option<MethodBudget>,
    /// The transfer run.
    #[serde(flatten)]
    pub report: TransferReport,
}

/// The true-reward baseline's method name.
pub const ORACLE: &str = "oracle";
/// The transferred-policy baseline's method name.
pub const TRANSFERRED: &str = "transferred_policy";

#[cfg(test)]
impl CompareConfig {
    /// Hopper under gravity: DARL, one seed, the paper's settings, B = 200, results in
    /// `out` and the runs below it. The base that tests vary, each setting what it tests.
    pub(crate) fn hopper_gravity_for_test(out: &Path) -> Self {
        Self {
            task: Task::new(darl_sim::Robot::Hopper),
            perturb: "gravity".into(),
            algos: vec![Algo::Darl],
            seeds: 1,
            scale: CompareScale::Paper,
            budget: Budget::Paper,
            transfer_rounds: 200,
            overrides: darl_learner::RewardOverrides::default(),
            demos: PathBuf::from("demos.bin"),
            out: out.to_path_buf(),
            learn_dir: out.join("learn"),
            runs_dir: out.join("transfer"),
            command: String::new(),
            prune: false,
            share: None,
        }
    }
}

impl CompareConfig {
    /// What the runs' recordings keep: digests of the large payloads where the
    /// recordings are deleted once audited ([`prune`](Self::prune)), else every float.
    pub fn payloads(&self) -> Payloads {
        if self.prune {
            Payloads::Digest
        } else {
            Payloads::Full
        }
    }
    /// The per-run JSON of `method` and `seed` in the result folder.
    pub fn run_json(&self, method: &str, seed: u64) -> PathBuf {
        self.out.join("runs").join(format!("{method}-s{seed}.json"))
    }
    /// `<algo>-i<iterations><departures>-s<seed>`: settings that differ from the
    /// paper's are in the name (e.g. `darl-i100-eta0-s0`), so runs of other settings
    /// are never taken for this one.
    pub fn learn_run(&self, algo: Algo, seed: u64) -> Result<PathBuf> {
        Ok(self.learn_dir.join(format!(
            "{algo}-i{}{}-s{seed}",
            self.learn_iterations(algo)?,
            self.reward_config(algo)?.departures(self.task)?
        )))
    }
    /// The overrides that apply to `algo`: η is DARL's alone.
    fn overrides_for(&self, algo: Algo) -> darl_learner::RewardOverrides {
        let mut o = self.overrides.clone();
        if algo != Algo::Darl {
            o.eta = None;
        }
        o
    }
    fn reward_config(&self, algo: Algo) -> Result<darl_learner::RewardConfig> {
        let mut rc = darl_learner::RewardConfig::defaults(algo, self.task)?;
        self.overrides_for(algo).apply(&mut rc)?;
        Ok(rc)
    }
    fn learn_iterations(&self, algo: Algo) -> Result<u32> {
        let g = self.reward_config(algo)?.g_steps;
        Ok(self.budget.iterations(self.task, g, self.scale))
    }
    /// The budget of `method` (an algo name, the oracle or the transferred policy),
    /// with `members` of its learned reward when known.
    fn method_budget(&self, method: &str, members: Option<usize>) -> Result<MethodBudget> {
        let spr = self.scale.samples_per_round() as u64;
        if method == ORACLE {
            return Ok(MethodBudget {
                budget: self.budget,
                iterations: 0,
                ppo_rounds: 0,
                env_steps: 0,
                members: None,
                transfer_rounds: self.transfer_rounds,
            });
        }
        let algo = if method == TRANSFERRED {
            Algo::Gail
        } else {
            method.parse::<Algo>().map_err(anyhow::Error::msg)?
        };
        let iterations = self.learn_iterations(algo)?;
        let ppo_rounds = iterations * self.reward_config(algo)?.g_steps as u32;
        Ok(MethodBudget {
            budget: self.budget,
            iterations,
            ppo_rounds,
            env_steps: ppo_rounds as u64 * spr,
            members,
            transfer_rounds: if method == TRANSFERRED {
                0
            } else {
                self.transfer_rounds
            },
        })
    }
    /// Whether the run JSON of `method` and `seed` is there; refuses one made under
    /// another budget (old files without one count as `equal-steps`) or another `B`.
    fn have_run(&self, method: &str, seed: u64) -> Result<bool> {
        let p = self.run_json(method, seed);
        if !p.exists() {
            return Ok(false);
        }
        let (budget, rounds) = if method == TRANSFERRED {
            (read::<TransferredPolicy>(&p)?.budget, None)
        } else {
            let r: CompareRun = read(&p)?;
            // A reward learned under other settings (η, g_steps, ...: they are in its
            // folder's name) is another method's run, whatever its budget. Folders
            // named before the settings were (`<algo>-s<seed>`) are taken as before.
            if let Ok(algo) = method.parse::<Algo>() {
                let want = self.learn_run(algo, seed)?;
                let made = Path::new(&r.report.reward);
                let name = made.parent().and_then(Path::file_name);
                let legacy = format!("{algo}-s{seed}");
                anyhow::ensure!(
                    name == want.file_name() || name == Some(std::ffi::OsStr::new(&legacy)),
                    "{} was made with the reward {}, this comparison's is {}: its learning \
                     settings differ; delete the file to redo the run, or give it its own --out",
                    p.display(),
                    made.display(),
                    want.join("reward.ensemble").display()
                );
            }
            (r.budget, Some(r.report.rounds))
        };
        let want = self.method_budget(method, None)?;
        let found_rule = budget.map_or(Budget::EqualSteps, |b| b.budget);
        let same_learning = match budget {
            Some(b) => (b.budget, b.iterations) == (want.budget, want.iterations),
            None => found_rule == want.budget,
        };
        anyhow::ensure!(
            same_learning && rounds.is_none_or(|r| r == self.transfer_rounds),
            "{} was made under budget {found_rule}{} with B = {}, this comparison asks for {} \
             ({} iterations) with B = {}: give it its own --out",
            p.display(),
            budget.map_or(String::new(), |b| format!(" ({} iterations)", b.iterations)),
            rounds.map_or("-".into(), |r| r.to_string()),
            want.budget,
            want.iterations,
            self.transfer_rounds
        );
        Ok(true)
    }
    /// The methods of the summary: the learned rewards, the oracle, the transferred policy.
    pub fn methods(&self) -> Vec<String> {
        self.algos
            .iter()
            .map(|a| a.name().to_string())
            .chain([ORACLE.into(), TRANSFERRED.into()])
            .collect()
    }
    /// The reward the result of `method` (a learned method, or the transferred
    /// policy: GAIL's) and `seed` was made on.
    pub fn reward_used(&self, method: &str, seed: u64) -> Result<RewardUsed> {
        let p = self.run_json(method, seed);
        if !p.exists() {
            return Ok(RewardUsed::Missing);
        }
        let digest = if method == TRANSFERRED {
            read::<TransferredPolicy>(&p)?.reward_digest
        } else {
            read::<CompareRun>(&p)?.report.reward_digest
        };
        Ok(digest.map_or(RewardUsed::Unrecorded, RewardUsed::Recorded))
    }
    /// GAIL always takes part: its policy is the transferred-policy baseline.
    fn learned(&self) -> Vec<Algo> {
        let mut a = self.algos.clone();
        if !a.contains(&Algo::Gail) {
            a.push(Algo::Gail);
        }
        a
    }
}

/// The reward a result was made on ([`CompareConfig::reward_used`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum RewardUsed {
    /// No result yet.
    Missing,
    /// The reward of this digest.
    Recorded(String),
    /// A result written before digests were recorded: its reward is unknown.
    Unrecorded,
}

/// The algorithm whose reward the result of `method` was made on: GAIL's for the
/// transferred policy; None for the oracle.
pub fn reward_algo(method: &str) -> Option<Algo> {
    match method {
        TRANSFERRED => Some(Algo::Gail),
        ORACLE => None,
        m => m.parse().ok(),
    }
}

/// One run a comparison still lacks, in the order [`run`] makes them.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Missing {
    /// What the run is.
    pub kind: RunKind,
    /// Method name (`darl`, ..., `oracle`, `transferred_policy`).
    pub method: String,
    /// Seed.
    pub seed: u64,
    /// Its run folder (the reward-learning run for `learn` and `policy`).
    pub dir: PathBuf,
}

/// The kinds of run in a comparison.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RunKind {
    /// Reward learning from the demonstrations (`darl learn`).
    Learn,
    /// A fresh policy trained on a reward in the transfer task (`darl transfer`).
    Transfer,
    /// GAIL's policy evaluated as it is in the transfer task (seconds).
    Policy,
}

/// The runs still missing, in the order [`run`] makes them: per seed, each method's
/// reward learning (where its reward is not there yet) and transfer run, GAIL's
/// transferred policy, then the oracle.
pub fn missing(cfg: &CompareConfig) -> Result<Vec<Missing>> {
    let mut out = Vec::new();
    for seed in 0..cfg.seeds {
        for algo in cfg.learned() {
            let needs_transfer = cfg.algos.contains(&algo) && !cfg.have_run(algo.name(), seed)?;
            let needs_policy = algo == Algo::Gail && !cfg.have_run(TRANSFERRED, seed)?;
            if !(needs_transfer || needs_policy) {
                continue;
            }
            let learn_dir = cfg.learn_run(algo, seed)?;
            let job = |kind, method: &str, dir: &Path| Missing {
                kind,
                method: method.to_string(),
                seed,
                dir: dir.to_path_buf(),
            };
            if let Some(learn) = learn_job(cfg, algo, seed)?
                && !out
                    .iter()
                    .any(|m: &Missing| m.kind == RunKind::Learn && m.dir == learn.dir)
            {
                out.push(learn);
            }
            if needs_transfer {
                let dir = cfg.runs_dir.join(format!("{algo}-s{seed}"));
                out.push(job(RunKind::Transfer, algo.name(), &dir));
            }
            if needs_policy {
                out.push(job(RunKind::Policy, TRANSFERRED, &learn_dir));
            }
        }
        if !cfg.have_run(ORACLE, seed)? {
            out.push(Missing {
                kind: RunKind::Transfer,
                method: ORACLE.into(),
                seed,
                dir: cfg.runs_dir.join(format!("{ORACLE}-s{seed}")),
            });
        }
    }
    if let Some(sh) = cfg.share {
        out.retain(|m| sh.takes(cfg.task, &m.method, m.seed));
    }
    Ok(out)
}

/// The reward-learning run that makes the reward of `algo` and `seed`, None where
/// that reward is there: its own run, or for GAIL-E made from GAIL's run
/// (`gail_e_from_gail` in `learned`), GAIL's (listed as GAIL's).
pub fn learn_job(cfg: &CompareConfig, algo: Algo, seed: u64) -> Result<Option<Missing>> {
    let own = cfg.learn_run(algo, seed)?;
    if is_learned(&own) {
        return Ok(None);
    }
    let (algo, dir) = if algo == Algo::GailE && learned::gail_e_from_gail(cfg, seed)? {
        (Algo::Gail, cfg.learn_run(Algo::Gail, seed)?)
    } else {
        (algo, own)
    };
    Ok((!is_learned(&dir)).then(|| Missing {
        kind: RunKind::Learn,
        method: algo.name().into(),
        seed,
        dir,
    }))
}

/// Learns every reward of the comparison that is not there yet, whether or not a
/// transfer run still needs it, and makes no transfer run; returns the
/// reward-learning run folders, in order (those of `only_seed` alone when given). A
/// fresh checkout has the committed transfer runs but not the rewards they used
/// (`runs/` is not committed), and users of those rewards other than [`run`] (the
/// cross-engine runs, `darl serve`) need them back.
/// Learning is seeded: the same binary on the same CPU learns the same reward again
/// (on another CPU, another: its record then moves to `learn/replaced/`).
pub fn learn_all(
    cfg: &CompareConfig,
    only_seed: Option<u64>,
    progress: bool,
) -> Result<Vec<PathBuf>> {
    if let Some(s) = only_seed {
        anyhow::ensure!(
            s < cfg.seeds,
            "seed {s} is not one of the comparison's 0..{}",
            cfg.seeds
        );
    }
    let mut dirs = Vec::new();
    for seed in (0..cfg.seeds).filter(|s| only_seed.is_none_or(|o| o == *s)) {
        for &algo in &cfg.algos {
            if cfg
                .share
                .is_some_and(|sh| !sh.takes(cfg.task, algo.name(), seed))
            {
                continue;
            }
            dirs.push(ensure_learned(cfg, algo, seed, progress)?.0);
        }
    }
    Ok(dirs)
}

/// Whether a reward-learning run folder holds a finished run.
pub fn is_learned(dir: &Path) -> bool {
    dir.join("learn.json").exists() && dir.join("reward.ensemble").exists()
}

/// Makes what [`missing`] lists, rewriting the summary after each transfer run;
/// returns the summary.
pub fn run(cfg: &CompareConfig, progress: bool) -> Result<Summary> {
    anyhow::ensure!(cfg.seeds >= 1, "--seeds must be at least 1");
    anyhow::ensure!(!cfg.algos.is_empty(), "--algos names no method");
    anyhow::ensure!(
        cfg.transfer_rounds >= 1,
        "--transfer-rounds must be at least 1"
    );
    std::fs::create_dir_all(cfg.out.join("runs"))
        .with_context(|| format!("creating {}", cfg.out.display()))?;
    let methods = cfg.methods();
    let todo = missing(cfg)?;
    for (i, job) in todo.iter().enumerate() {
        let (seed, step) = (job.seed, (i + 1, todo.len()));
        match job.kind {
            RunKind::Learn => {
                let algo: Algo = job.method.parse().map_err(anyhow::Error::msg)?;
                ensure_learned(cfg, algo, seed, progress)?;
            }
            RunKind::Transfer if job.method == ORACLE => {
                let budget = cfg.method_budget(ORACLE, None)?;
                let report = transfer(cfg, RewardSource::True, ORACLE, seed, budget, progress)?;
                note(step, ORACLE, seed, &report);
            }
            RunKind::Transfer => {
                let algo: Algo = job.method.parse().map_err(anyhow::Error::msg)?;
                let (learn_dir, members) = ensure_learned(cfg, algo, seed, progress)?;
                let report = transfer(
                    cfg,
                    RewardSource::Ensemble(learn_dir.join("reward.ensemble")),
                    algo.name(),
                    seed,
                    cfg.method_budget(algo.name(), Some(members))?,
                    progress,
                )?;
                note(step, algo.name(), seed, &report);
            }
            RunKind::Policy => {
                let (learn_dir, members) = ensure_learned(cfg, Algo::Gail, seed, progress)?;
                transferred_policy(cfg, &learn_dir, seed, members)?;
            }
        }
        if job.kind != RunKind::Learn {
            write_summary(cfg, &methods)?;
        }
    }
    write_summary(cfg, &methods)
}

fn note((done, total): (usize, usize), method: &str, seed: u64, r: &TransferReport) {
    crate::say!(
        "[{done}/{total}] {method} seed {seed}: RC {}, final return {:.1} ({:.0} s)",
        r.rc.map_or("n/a".into(), |v| format!("{v:.3}")),
        r.final_return,
        r.seconds
    );
}

fn transfer(
    cfg: &CompareConfig,
    reward: RewardSource,
    method: &str,
    seed: u64,
    budget: MethodBudget,
    progress: bool,
) -> Result<TransferReport> {
    let mut tc = TransferConfig::new(cfg.task, &cfg.perturb, reward, cfg.transfer_rounds, seed);
    tc.samples_per_round = cfg.scale.samples_per_round();
    tc.window_steps = tc.samples_per_round as u64;
    let dir = cfg.runs_dir.join(format!("{method}-s{seed}"));
    let report =
        afresh_on_stale_checkpoint(&dir, &format!("transfer run {method}, seed {seed}"), || {
            crate::transfer::run(&tc, &dir, progress, cfg.payloads())
        })?;
    if cfg.prune {
        prune_run_files(&dir, report.audit_ok)?;
    }
    let run = CompareRun {
        budget: Some(budget),
        report,
    };
    crate::write_json(&cfg.run_json(method, seed), &run)?;
    Ok(run.report)
}

/// `run()` of the run folder `dir`, which goes on from its checkpoints if it has
/// any. A checkpoint that no longer loads (say, made by an older binary) must not
/// stop a campaign: where the run failed without finishing a round past its newest
/// checkpoint, it starts over, and says so. A run that failed later (a full disk, a
/// crash) keeps its checkpoints, which are good: the error ends the campaign, and the
/// next one goes on from them. An interruption keeps them too.
fn afresh_on_stale_checkpoint<T>(
    dir: &Path,
    what: &str,
    mut run: impl FnMut() -> Result<T>,
) -> Result<T> {
    let ckpt = dir.join("checkpoints");
    let from = darl_learner::checkpoint::learner_rounds(&ckpt)
        .last()
        .copied();
    let metrics = dir.join("metrics.jsonl");
    let modified = || std::fs::metadata(&metrics).and_then(|m| m.modified()).ok();
    let before = modified();
    match run() {
        Ok(r) => Ok(r),
        // A resume that fails to load leaves the metrics as they were; one that went
        // on rewrote them, and logged the rounds it made.
        Err(e)
            if !crate::launch::Interrupted::is_in(&e)
                && from
                    .is_some_and(|r| modified() == before || rounds_done(dir) <= u64::from(r)) =>
        {
            crate::say!("{what}: could not go on from its checkpoint ({e:#}); starting it afresh");
            std::fs::remove_dir_all(&ckpt)
                .with_context(|| format!("deleting {}", ckpt.display()))?;
            run().with_context(|| what.to_string())
        }
        Err(e) => Err(e.context(what.to_string())),
    }
}

/// The PPO rounds that the run in `dir` has logged (`iteration` of its
/// `metrics.jsonl`; 0 without one).
fn rounds_done(dir: &Path) -> u64 {
    std::fs::read_to_string(dir.join("metrics.jsonl"))
        .unwrap_or_default()
        .lines()
        .filter_map(|l| serde_json::from_str::<serde_json::Value>(l).ok()?["iteration"].as_u64())
        .max()
        .unwrap_or(0)
}

fn transferred_policy(
    cfg: &CompareConfig,
    learn_dir: &Path,
    seed: u64,
    members: usize,
) -> Result<()> {
    let path = learn_dir.join("policy.bin");
    let policy = crate::policy::load_for(cfg.task, &path)?;
    let e = evaluate_in_transfer(&policy.agent, cfg.task, &cfg.perturb, seed, 1)?;
    let (m, se) = mean_se(&e.returns);
    crate::say!("{TRANSFERRED} seed {seed}: final return {m:.1}");
    crate::write_json(
        &cfg.run_json(TRANSFERRED, seed),
        &TransferredPolicy {
            policy: path.display().to_string(),
            seed,
            final_return: m,
            final_return_se: se,
            final_returns: e.returns,
            budget: Some(cfg.method_budget(TRANSFERRED, Some(members))?),
            reward_digest: Some(learned_digest(learn_dir)?),
        },
    )
}

/// Deletes a finished run's `checkpoints/` and, when its audit passed, its
/// recordings (`run.mcap`, and `run-from-<round>.mcap` of a resumed run); what the
/// comparison reads (JSON, policy, ensemble, metrics) stays.
pub fn prune_run_files(dir: &Path, audit_ok: Option<bool>) -> Result<()> {
    let ckpt = dir.join("checkpoints");
    if ckpt.exists() {
        std::fs::remove_dir_all(&ckpt).with_context(|| format!("deleting {}", ckpt.display()))?;
    }
    if audit_ok != Some(true) {
        return Ok(());
    }
    // run.mcap, and run-from-<round>.mcap of each resumed part.
    for e in std::fs::read_dir(dir).with_context(|| format!("listing {}", dir.display()))? {
        let path = e?.path();
        let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
        if name.starts_with("run") && name.ends_with(".mcap") {
            std::fs::remove_file(&path).with_context(|| format!("deleting {}", path.display()))?;
        }
    }
    Ok(())
}

/// A JSON file as `T`, its path in the error.
pub(crate) fn read<T: for<'de> Deserialize<'de>>(path: &Path) -> Result<T> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    serde_json::from_str(&text).with_context(|| format!("parsing {}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_a_run_that_could_not_go_on_from_its_checkpoint_starts_afresh() {
        let dir = std::env::temp_dir().join(format!("darl-afresh-{}", std::process::id()));
        let ckpt = dir.join("checkpoints");
        let log = |rounds: u64| {
            let lines: String = (1..=rounds)
                .map(|i| format!("{{\"iteration\":{i}}}\n"))
                .collect();
            std::fs::write(dir.join("metrics.jsonl"), lines).expect("metrics");
        };
        let setup = || {
            std::fs::create_dir_all(&ckpt).expect("dir");
            std::fs::write(ckpt.join("learner-000010.ckpt"), b"x").expect("ckpt");
            log(16);
            // Coarse file clocks: the run's rewrite must be seen as one.
            std::thread::sleep(std::time::Duration::from_millis(20));
        };
        // The first call fails after logging `logged` rounds (None: before touching
        // the metrics, as a checkpoint that does not load), the second succeeds.
        let failing_once = |calls: &mut u32, logged: Option<u64>| {
            *calls += 1;
            if *calls == 1 {
                if let Some(n) = logged {
                    log(n);
                }
                anyhow::bail!("No space left on device")
            }
            Ok(*calls)
        };
        // Went on from round 10 and failed at round 13 (a full disk): the
        // checkpoint stays, and the error ends it.
        setup();
        let mut calls = 0;
        let err = afresh_on_stale_checkpoint(&dir, "run", || failing_once(&mut calls, Some(12)))
            .expect_err("the error ends it");
        assert!(err.to_string().contains("run"), "{err}");
        assert_eq!(calls, 1);
        assert!(ckpt.join("learner-000010.ckpt").exists());
        // Its checkpoint did not load (the metrics of the run before untouched), or
        // it failed before a round past it: a stale checkpoint, the run starts afresh.
        for logged in [None, Some(10)] {
            setup();
            let mut calls = 0;
            let r = afresh_on_stale_checkpoint(&dir, "run", || failing_once(&mut calls, logged));
            assert_eq!(r.expect("afresh"), 2, "{logged:?}");
            assert!(!ckpt.exists());
        }
        // No checkpoint: the error, once.
        let mut calls = 0;
        assert!(
            afresh_on_stale_checkpoint(&dir, "run", || failing_once(&mut calls, None)).is_err()
        );
        assert_eq!(calls, 1);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn shares_split_the_runs_without_overlap_and_keep_a_reward_with_its_users() {
        let task = Task::new(darl_sim::Robot::Hopper);
        let shares: Vec<Share> = (1..=3).map(|k| Share { k, n: 3 }).collect();
        let mut per = [0usize; 3];
        for seed in 0..3 {
            for m in ["darl", "gail", "gail-e", "vail", "oracle", TRANSFERRED] {
                let takers: Vec<usize> =
                    (0..3).filter(|&i| shares[i].takes(task, m, seed)).collect();
                assert_eq!(takers.len(), 1, "{m} s{seed}: exactly one machine");
                per[takers[0]] += 1;
            }
            // GAIL's transferred policy and GAIL-E (made from GAIL's run) go where
            // GAIL's reward is learned.
            let gail = (0..3).find(|&i| shares[i].takes(task, "gail", seed));
            for m in [TRANSFERRED, "gail-e"] {
                assert_eq!(
                    (0..3).find(|&i| shares[i].takes(task, m, seed)),
                    gail,
                    "{m}"
                );
            }
        }
        assert!(
            per.iter().all(|&n| n > 0),
            "every machine gets work: {per:?}"
        );
        assert_eq!("2/3".parse::<Share>(), Ok(Share { k: 2, n: 3 }));
        for bad in ["0/3", "4/3", "3", "a/b", "1/0"] {
            assert!(bad.parse::<Share>().is_err(), "{bad}");
        }
    }

    #[test]
    fn a_run_made_with_a_reward_of_other_settings_is_refused_with_the_file_to_delete() {
        let root = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/.."));
        let made = root.join("results/transfer/table1/hopper-gravity/runs/darl-s0.json");
        let tmp = std::env::temp_dir().join(format!("darl-have-run-{}", std::process::id()));
        std::fs::create_dir_all(tmp.join("runs")).expect("tmp");
        std::fs::copy(&made, tmp.join("runs/darl-s0.json")).expect("copy");
        let mut cfg = CompareConfig::hopper_gravity_for_test(&tmp);
        // The committed run: DARL, the default η, 100 iterations, B = 200.
        assert!(cfg.have_run("darl", 0).expect("the same settings"));
        cfg.overrides.eta = Some(0.005);
        let e = cfg.have_run("darl", 0).expect_err("another η").to_string();
        assert!(
            e.contains("darl-i100-s0/reward.ensemble") && e.contains("darl-i100-eta0.005-s0"),
            "{e}"
        );
        assert!(e.contains("delete the file"), "{e}");
        // A reward folder of the older naming (no settings in it) is taken as before.
        let old = root.join("results/transfer/equal-steps/hopper-gravity/runs/darl-s0.json");
        std::fs::copy(&old, tmp.join("runs/darl-s0.json")).expect("copy");
        cfg.budget = Budget::EqualSteps;
        cfg.scale = CompareScale::Small;
        let b: CompareRun = read(&old).expect("json");
        cfg.transfer_rounds = b.report.rounds;
        cfg.overrides.eta = None;
        assert!(cfg.have_run("darl", 0).expect("the older naming"));
        let _ = std::fs::remove_dir_all(&tmp);
    }
}
