//! `darl run <topology.toml>`: starts the learner and N actors as separate OS
//! processes on an isolated bus, supervises them (a crashed actor is restarted; a
//! crashed learner ends the run), gathers their logs into the run folder, shows
//! progress from the learner's metrics, and stops every child on Ctrl-C.

use anyhow::{Context, Result, bail};
use darl_sim::{Perturb, Task};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::process::Stdio;
use std::time::{Duration, Instant};
use tokio::process::{Child, Command};

/// A run's processes, as written in `deploy/topologies/*.toml`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Topology {
    /// Task every actor runs.
    pub task: Task,
    /// Number of actor processes.
    pub actors: usize,
    /// Envs per actor.
    #[serde(default = "default_envs")]
    pub envs_per_actor: usize,
    /// Steps per env per round (samples per round = actors × envs × steps).
    pub steps: usize,
    /// PPO rounds.
    pub iterations: u32,
    /// Seed.
    #[serde(default)]
    pub seed: u64,
    /// Perturbation of the actors' envs: none, gravity, dof_damping, ...
    #[serde(default = "default_perturb")]
    pub perturb: String,
    /// Most restarts of crashed actors before the run gives up.
    #[serde(default = "default_restarts")]
    pub max_restarts: u32,
}

fn default_envs() -> usize {
    20
}
fn default_perturb() -> String {
    "none".into()
}
fn default_restarts() -> u32 {
    10
}

impl Topology {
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
            self.actors >= 1 && self.actors <= darl_protocol::bus::MAX_PORTS,
            "actors must be 1..={}",
            darl_protocol::bus::MAX_PORTS
        );
        anyhow::ensure!(
            self.envs_per_actor >= 1 && self.steps >= 1 && self.iterations >= 1,
            "envs_per_actor, steps and iterations must be positive"
        );
        self.perturb.parse::<Perturb>()?;
        Ok(())
    }
}

/// What `run` prints last.
#[derive(Debug, Serialize)]
pub struct RunSummary {
    /// Run folder.
    pub out: String,
    /// Rounds completed (lines of metrics.jsonl).
    pub iterations: usize,
    /// Mean training return of the last round with finished episodes.
    pub last_return: Option<f64>,
    /// Crashed actors that were restarted.
    pub actor_restarts: u32,
    /// Wall-clock seconds.
    pub seconds: f64,
}

/// The role processes are this same binary (`darl learner`, `darl actor`), so a
/// run needs nothing but `darl` (the `darl-learner` / `darl-actor` binaries are
/// the same entry points for operators who start roles by hand).
fn this_binary() -> Result<PathBuf> {
    std::env::current_exe().context("locating the darl binary")
}

struct Bus {
    prefix: String,
    root: PathBuf,
}

impl Drop for Bus {
    /// Removes the run's iceoryx2 files: its root folder and its /dev/shm segments.
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.root);
        if let Ok(dir) = std::fs::read_dir("/dev/shm") {
            for e in dir.flatten() {
                if e.file_name()
                    .to_string_lossy()
                    .starts_with(&format!("{}_", self.prefix))
                {
                    let _ = std::fs::remove_file(e.path());
                }
            }
        }
    }
}

fn spawn(bin: &Path, args: &[String], log: &Path) -> Result<Child> {
    let file = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(log)
        .with_context(|| format!("opening {}", log.display()))?;
    let err = file.try_clone()?;
    Command::new(bin)
        .args(args)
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

/// Runs the topology into `out`; returns when the learner has finished.
pub fn run(topo: &Topology, out: &Path, progress: bool) -> Result<RunSummary> {
    topo.validate()?;
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    std::fs::write(out.join("topology.toml"), toml::to_string(topo)?)?;
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()?;
    rt.block_on(supervise(topo, out, progress))
}

async fn supervise(topo: &Topology, out: &Path, progress: bool) -> Result<RunSummary> {
    let t0 = Instant::now();
    let id = format!(
        "{}{:x}",
        std::process::id(),
        t0.elapsed().as_nanos() as u32 ^ rand_suffix()
    );
    let bus = Bus {
        prefix: format!("darl{id}"),
        root: std::env::temp_dir().join(format!("darl-{id}")),
    };
    let exe = this_binary()?;
    let common = |v: &mut Vec<String>| {
        v.extend([
            "--task".into(),
            topo.task.name().into(),
            "--steps".into(),
            topo.steps.to_string(),
            "--seed".into(),
            topo.seed.to_string(),
        ]);
        v.extend([
            "--prefix".into(),
            bus.prefix.clone(),
            "--root".into(),
            bus.root.display().to_string(),
        ]);
    };
    let mut largs = vec![
        "learner".into(),
        "--actors".into(),
        topo.actors.to_string(),
        "--envs-per-actor".into(),
        topo.envs_per_actor.to_string(),
    ];
    largs.extend([
        "--iterations".into(),
        topo.iterations.to_string(),
        "--out".into(),
        out.display().to_string(),
    ]);
    common(&mut largs);
    let actor_args = |i: usize| {
        let mut a = vec![
            "actor".into(),
            "--actor-id".into(),
            i.to_string(),
            "--envs".into(),
            topo.envs_per_actor.to_string(),
            "--perturb".into(),
            topo.perturb.clone(),
        ];
        common(&mut a);
        a
    };
    let mut learner = spawn(&exe, &largs, &out.join("learner.log"))?;
    let mut actors = Vec::new();
    for i in 0..topo.actors {
        actors.push(spawn(
            &exe,
            &actor_args(i),
            &out.join(format!("actor-{i}.log")),
        )?);
    }
    write_pids(out, &learner, &actors)?;
    let bar = progress.then(|| {
        let b = indicatif::ProgressBar::new(topo.iterations as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{elapsed_precise} [{bar:30}] {pos}/{len} it  {msg}",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        b
    });
    let metrics = out.join("metrics.jsonl");
    let mut restarts = 0u32;
    let mut tick = tokio::time::interval(Duration::from_millis(200));
    let ctrl_c = tokio::signal::ctrl_c();
    tokio::pin!(ctrl_c);
    let status = loop {
        tokio::select! {
            _ = &mut ctrl_c => {
                tracing::warn!("Ctrl-C: stopping every process");
                for a in actors.iter_mut() { let _ = a.kill().await; }
                let _ = learner.kill().await;
                bail!("interrupted; partial results are in {}", out.display());
            }
            _ = tick.tick() => {}
        }
        if let Some(st) = learner.try_wait()? {
            break st;
        }
        let mut restarted = false;
        for (i, a) in actors.iter_mut().enumerate() {
            if let Some(st) = a.try_wait()? {
                if !st.success() {
                    restarts += 1;
                    if restarts > topo.max_restarts {
                        let _ = learner.kill().await;
                        bail!(
                            "actors crashed {restarts} times (see {}/actor-*.log); giving up",
                            out.display()
                        );
                    }
                    tracing::warn!(actor = i, %st, "actor crashed; restarting");
                    *a = spawn(&exe, &actor_args(i), &out.join(format!("actor-{i}.log")))?;
                    restarted = true;
                }
            }
        }
        if restarted {
            write_pids(out, &learner, &actors)?;
        }
        if let Some(b) = &bar {
            let (n, ret) = read_progress(&metrics);
            b.set_position(n as u64);
            let sps = (n * topo.actors * topo.envs_per_actor * topo.steps) as f64
                / t0.elapsed().as_secs_f64();
            b.set_message(format!(
                "return {}  {sps:.0} samples/s",
                ret.map_or("-".into(), |r| format!("{r:.0}"))
            ));
        }
    };
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    // Actors got the learner's stop command; give them a moment, then make sure.
    let deadline = Instant::now() + Duration::from_secs(5);
    for a in actors.iter_mut() {
        while a.try_wait()?.is_none() && Instant::now() < deadline {
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
        let _ = a.kill().await;
    }
    if !status.success() {
        bail!(
            "the learner failed ({status}); see {}/learner.log (metrics so far in {})",
            out.display(),
            metrics.display()
        );
    }
    let (n, last) = read_progress(&metrics);
    drop(bus);
    Ok(RunSummary {
        out: out.display().to_string(),
        iterations: n,
        last_return: last,
        actor_restarts: restarts,
        seconds: t0.elapsed().as_secs_f64(),
    })
}

/// `processes.json` in the run folder: the pids of the live children (for operators and tests).
fn write_pids(out: &Path, learner: &Child, actors: &[Child]) -> Result<()> {
    let v = serde_json::json!({ "learner": learner.id(), "actors": actors.iter().map(|a| a.id()).collect::<Vec<_>>() });
    std::fs::write(out.join("processes.json"), v.to_string()).context("writing processes.json")
}

fn rand_suffix() -> u32 {
    use std::hash::{BuildHasher, Hasher};
    let mut h = std::collections::hash_map::RandomState::new().build_hasher();
    h.write_u32(std::process::id());
    h.finish() as u32
}

/// Rounds done and the newest training return, from the learner's metrics file.
fn read_progress(path: &Path) -> (usize, Option<f64>) {
    let Ok(text) = std::fs::read_to_string(path) else {
        return (0, None);
    };
    let mut n = 0;
    let mut last = None;
    for line in text.lines() {
        if let Ok(v) = serde_json::from_str::<serde_json::Value>(line) {
            n += 1;
            if let Some(r) = v["train_return"].as_f64() {
                last = Some(r);
            }
        }
    }
    (n, last)
}
