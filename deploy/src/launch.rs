//! `darl run <topology.toml>`: starts the recorder, the learner and N actors as
//! separate OS processes on an isolated bus, supervises them (a crashed or silent
//! actor is restarted; a crashed learner ends the run and names its last
//! checkpoint), gathers their logs into the run folder, shows progress, stops every
//! child on Ctrl-C, and audits the recorded `run.mcap` at the end.

use anyhow::{Context, Result, bail};
use darl_protocol::bus::{self, role};
use darl_sim::{Perturb, Task};
use iceoryx2::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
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
    /// Checkpoint every this many rounds (0: never).
    #[serde(default = "default_checkpoint_every")]
    pub checkpoint_every: u32,
    /// An actor silent for this many seconds is killed and restarted.
    #[serde(default = "default_heartbeat_timeout")]
    pub heartbeat_timeout_s: f64,
    /// Record every topic into `run.mcap` (and audit it at the end).
    #[serde(default = "default_true")]
    pub record: bool,
    /// Initial log-std of the policy (default: PPO's).
    #[serde(default)]
    pub init_log_std: Option<f32>,
    /// Learn a reward with this method (darl, gail, gail-b, gail-e, ...) instead of
    /// training on the true reward; needs `demos`.
    #[serde(default)]
    pub algo: Option<String>,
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
fn default_checkpoint_every() -> u32 {
    10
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
        iterations: u32,
    ) -> Self {
        Self {
            task,
            actors,
            envs_per_actor,
            steps,
            iterations,
            seed: 0,
            perturb: default_perturb(),
            max_restarts: default_restarts(),
            checkpoint_every: default_checkpoint_every(),
            heartbeat_timeout_s: default_heartbeat_timeout(),
            record: true,
            init_log_std: None,
            algo: None,
            demos: None,
            keep_snapshots: false,
            reward_options: Default::default(),
            reward_ensemble: None,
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
            self.envs_per_actor >= 1 && self.steps >= 1 && self.iterations >= 1,
            "envs_per_actor, steps and iterations must be positive"
        );
        anyhow::ensure!(
            self.heartbeat_timeout_s > 0.0,
            "heartbeat_timeout_s must be positive"
        );
        self.perturb.parse::<Perturb>()?;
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
        match (&self.algo, &self.demos) {
            (None, None) => {}
            (None, Some(_)) => bail!("demos are given but no algo to learn a reward with"),
            (Some(_), None) => bail!("algo {:?} needs demos", self.algo),
            (Some(a), Some(d)) => {
                let algo: darl_learner::Algo = a.parse().map_err(anyhow::Error::msg)?;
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
        Ok(())
    }

    /// Samples per round.
    pub fn samples_per_round(&self) -> usize {
        self.actors * self.envs_per_actor * self.steps
    }
}

/// How `run` behaves.
#[derive(Debug, Clone, Copy, Default)]
pub struct RunOptions {
    /// Show a progress bar.
    pub progress: bool,
    /// Continue from the newest complete checkpoint in the run folder.
    pub resume: bool,
}

/// The audit of the recorded file, as `run` reports it.
#[derive(Debug, Serialize)]
pub struct AuditBrief {
    /// The file.
    pub file: String,
    /// Every check passed.
    pub ok: bool,
    /// Messages recorded.
    pub messages: u64,
    /// Messages per topic.
    pub topics: std::collections::BTreeMap<String, u64>,
    /// The first violations, if any.
    pub violations: Vec<String>,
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
    /// Crashed or silent actors that were restarted.
    pub actor_restarts: u32,
    /// The checkpoint round this run resumed from.
    pub resumed_from: Option<u32>,
    /// The audit of the recording (None when not recorded).
    pub audit: Option<AuditBrief>,
    /// Wall-clock seconds.
    pub seconds: f64,
}

/// The role processes are this same binary (`darl learner`, `darl actor`, `darl
/// recorder`), so a run needs nothing but `darl` (the `darl-learner`, `darl-actor`
/// and `darl-recorder` binaries are the same entry points for operators).
fn this_binary() -> Result<PathBuf> {
    std::env::current_exe().context("locating the darl binary")
}

/// The run's iceoryx2 namespace: removed (root folder and /dev/shm segments) on drop.
struct Bus {
    prefix: String,
    root: PathBuf,
}

impl Bus {
    fn new() -> Self {
        let id = format!("{}{:x}", std::process::id(), rand_suffix());
        Self {
            prefix: format!("darl{id}"),
            root: std::env::temp_dir().join(format!("darl-{id}")),
        }
    }

    fn segments(&self) -> Vec<PathBuf> {
        let Ok(dir) = std::fs::read_dir("/dev/shm") else {
            return Vec::new();
        };
        let head = format!("{}_", self.prefix);
        dir.flatten()
            .filter(|e| e.file_name().to_string_lossy().starts_with(&head))
            .map(|e| e.path())
            .collect()
    }

    /// iceoryx2 makes its node-management segment readable and writable by every
    /// user (0666); all of a run's processes are ours, so owner-only is enough.
    fn restrict(&self) {
        #[cfg(unix)]
        for p in self.segments() {
            use std::os::unix::fs::PermissionsExt;
            if let Ok(m) = std::fs::metadata(&p)
                && m.permissions().mode() & 0o077 != 0
            {
                let _ = std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o600));
            }
        }
    }
}

impl Drop for Bus {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.root);
        for p in self.segments() {
            let _ = std::fs::remove_file(p);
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

/// Like [`spawn`], at a lower CPU priority (through `nice` when it exists): the
/// recorder's compression must not take cores from the actors and the learner,
/// whose rounds wait on each other.
fn spawn_niced(bin: &Path, args: &[String], log: &Path) -> Result<Child> {
    let nice = ["/usr/bin/nice", "/bin/nice"]
        .into_iter()
        .map(Path::new)
        .find(|p| p.exists());
    match nice {
        Some(n) => {
            let mut a = vec!["-n".to_string(), "10".into(), bin.display().to_string()];
            a.extend_from_slice(args);
            spawn(n, &a, log)
        }
        None => spawn(bin, args, log),
    }
}

/// Whether `out` holds an interrupted run of exactly `topo` that `--resume` can
/// continue (same topology file, a complete checkpoint short of the end).
pub fn resumable(topo: &Topology, out: &Path) -> bool {
    let same = match (
        std::fs::read_to_string(out.join("topology.toml")),
        toml::to_string(topo),
    ) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    };
    same && darl_learner::checkpoint::latest_complete(
        &darl_learner::checkpoint::dir(out),
        topo.actors,
    )
    .is_some_and(|r| r < topo.iterations)
}

/// Runs the topology into `out`; returns when the learner has finished.
pub fn run(topo: &Topology, out: &Path, opts: RunOptions) -> Result<RunSummary> {
    let _lock = RunLock::acquire(out)?;
    run_locked(topo, out, opts)
}

/// The exclusive hold of one process on a run folder (`<out>/run.lock`, an advisory
/// file lock the OS releases when the process ends, however it ends): a second run
/// on the same folder is refused instead of mixing its files with the first's.
#[derive(Debug)]
pub struct RunLock {
    _file: std::fs::File,
}

impl RunLock {
    /// Takes the folder (creating it), or fails naming the process that holds it.
    pub fn acquire(out: &Path) -> Result<Self> {
        std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
        let path = out.join("run.lock");
        let mut file = std::fs::OpenOptions::new()
            .create(true)
            .truncate(false)
            .read(true)
            .write(true)
            .open(&path)
            .with_context(|| format!("opening {}", path.display()))?;
        match file.try_lock() {
            Ok(()) => {}
            Err(std::fs::TryLockError::WouldBlock) => {
                let holder = std::fs::read_to_string(&path).unwrap_or_default();
                bail!(
                    "{} is in use by another run ({}): wait for it, stop it, or give this run \
                     another folder",
                    out.display(),
                    holder.trim()
                );
            }
            Err(std::fs::TryLockError::Error(e)) => {
                return Err(e).with_context(|| format!("locking {}", path.display()));
            }
        }
        use std::io::Write;
        file.set_len(0)?;
        write!(file, "pid {}", std::process::id())
            .with_context(|| format!("writing {}", path.display()))?;
        Ok(Self { _file: file })
    }
}

/// [`run`] in a run folder whose [`RunLock`] the caller holds.
pub fn run_locked(topo: &Topology, out: &Path, opts: RunOptions) -> Result<RunSummary> {
    topo.validate()?;
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let resume_round = if opts.resume {
        let dir = darl_learner::checkpoint::dir(out);
        let r =
            darl_learner::checkpoint::latest_complete(&dir, topo.actors).with_context(|| {
                format!(
                    "--resume: no complete checkpoint (learner and all {} actors) in {}",
                    topo.actors,
                    dir.display()
                )
            })?;
        anyhow::ensure!(
            r < topo.iterations,
            "the checkpoint is at round {r}, the topology ends at {}: nothing to resume",
            topo.iterations
        );
        Some(r)
    } else {
        None
    };
    std::fs::write(out.join("topology.toml"), toml::to_string(topo)?)?;
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()?;
    rt.block_on(supervise(topo, out, opts, resume_round))
}

/// Why a role's failure was probably the disk's, if it was: a probe write into the
/// run folder runs out of space. Its log may be cut short for the same reason, so the
/// launcher says it here.
fn disk_full(out: &Path) -> Option<String> {
    let probe = out.join(".space-probe");
    let r = std::fs::write(&probe, vec![0u8; 64 * 1024]);
    let _ = std::fs::remove_file(&probe);
    match r {
        Err(e) if e.kind() == std::io::ErrorKind::StorageFull => Some(format!(
            "the disk under {} is full (its logs may be cut short too); free space there \
             or give the run another folder",
            out.display()
        )),
        _ => None,
    }
}

/// The command lines of the roles.
struct Roles<'a> {
    topo: &'a Topology,
    out: &'a Path,
    bus: &'a Bus,
    resume: Option<u32>,
}

impl Roles<'_> {
    fn bus_args(&self, v: &mut Vec<String>) {
        v.extend([
            "--prefix".into(),
            self.bus.prefix.clone(),
            "--root".into(),
            self.bus.root.display().to_string(),
        ]);
    }

    fn common(&self, v: &mut Vec<String>) {
        let t = self.topo;
        v.extend([
            "--task".into(),
            t.task.name().into(),
            "--steps".into(),
            t.steps.to_string(),
            "--seed".into(),
            t.seed.to_string(),
            "--checkpoint-every".into(),
            t.checkpoint_every.to_string(),
        ]);
        self.bus_args(v);
    }

    fn learner(&self) -> Vec<String> {
        let t = self.topo;
        let mut v: Vec<String> = vec![
            "learner".into(),
            "--actors".into(),
            t.actors.to_string(),
            "--envs-per-actor".into(),
            t.envs_per_actor.to_string(),
            "--iterations".into(),
            t.iterations.to_string(),
            "--out".into(),
            self.out.display().to_string(),
        ];
        if let Some(s) = t.init_log_std {
            v.extend(["--init-log-std".into(), s.to_string()]);
        }
        if let Some(r) = self.resume {
            v.extend(["--resume-round".into(), r.to_string()]);
        }
        if let (Some(algo), Some(demos)) = (&t.algo, &t.demos) {
            v.extend([
                "--algo".into(),
                algo.clone(),
                "--demos".into(),
                demos.display().to_string(),
            ]);
            if t.keep_snapshots {
                v.push("--keep-snapshots".into());
            }
            v.extend(t.reward_options.argv());
        }
        if t.reward_ensemble.is_some() {
            v.extend(["--reward-service".into(), bus::service::REWARD.into()]);
        }
        self.common(&mut v);
        v
    }

    /// Actor `i`; `fresh` (a restart after a crash) ignores the resume round.
    fn actor(&self, i: usize, fresh: bool) -> Vec<String> {
        let t = self.topo;
        let mut v: Vec<String> = vec![
            "actor".into(),
            "--actor-id".into(),
            i.to_string(),
            "--envs".into(),
            t.envs_per_actor.to_string(),
            "--perturb".into(),
            t.perturb.clone(),
            "--checkpoint-dir".into(),
            darl_learner::checkpoint::dir(self.out)
                .display()
                .to_string(),
        ];
        if let (Some(r), false) = (self.resume, fresh) {
            v.extend(["--resume-round".into(), r.to_string()]);
        }
        self.common(&mut v);
        v
    }

    fn reward_server(&self, ensemble: &Path, ready: &Path) -> Vec<String> {
        let mut v: Vec<String> = vec![
            "serve".into(),
            "--ensemble".into(),
            ensemble.display().to_string(),
            "--ready-file".into(),
            ready.display().to_string(),
        ];
        self.bus_args(&mut v);
        v
    }

    fn recorder(&self, mcap: &Path, ready: &Path) -> Vec<String> {
        let mut v: Vec<String> = vec![
            "recorder".into(),
            "--out".into(),
            mcap.display().to_string(),
            "--config".into(),
            self.out.join("topology.toml").display().to_string(),
            "--ready-file".into(),
            ready.display().to_string(),
        ];
        if self.topo.reward_ensemble.is_some() {
            v.extend(["--reward-service".into(), bus::service::REWARD.into()]);
        }
        self.bus_args(&mut v);
        v
    }
}

/// The launcher's own bus ports: control (to stop everyone) and heartbeats.
struct Watch {
    _node: Node<ipc::Service>,
    control: bus::ControlPublisher,
    heartbeats: iceoryx2::port::subscriber::Subscriber<
        ipc::Service,
        [f32],
        darl_protocol::bus::HeartbeatHeader,
    >,
    last_beat: HashMap<u32, Instant>,
}

impl Watch {
    fn new(bus: &Bus) -> Result<Self> {
        let node = bus::node(&bus.prefix, &bus.root)?;
        let control = bus::open_control(&node)?
            .publisher_builder()
            .create()
            .map_err(bus::ipc("control publisher"))?;
        let heartbeats = bus::open_heartbeat(&node)?
            .subscriber_builder()
            .create()
            .map_err(bus::ipc("heartbeat subscriber"))?;
        Ok(Self {
            _node: node,
            control,
            heartbeats,
            last_beat: HashMap::new(),
        })
    }

    fn stop_everyone(&self) {
        // Best effort: the children are killed after a grace period anyway.
        let _ = bus::send_stop(&self.control);
    }

    fn drain(&mut self) {
        while let Ok(Some(s)) = self.heartbeats.receive() {
            self.last_beat.insert(s.user_header().role, Instant::now());
        }
    }
}

/// Waits until `child` touches its `ready` file (then removes it); an exit or a
/// timeout first is an error naming `who` and its `log`.
async fn wait_ready(
    child: &mut Child,
    ready: &Path,
    who: &str,
    log: &Path,
    within: Duration,
) -> Result<()> {
    let deadline = Instant::now() + within;
    while !ready.exists() {
        if let Some(st) = child.try_wait()? {
            bail!(
                "{who} exited ({st}) before it was ready; see {}",
                log.display()
            );
        }
        if Instant::now() > deadline {
            let _ = child.kill().await;
            bail!(
                "{who} was not ready within {within:?}; see {}",
                log.display()
            );
        }
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    let _ = std::fs::remove_file(ready);
    Ok(())
}

/// Ends a run early: the stop command to everyone, then the actors and the learner
/// killed; the recorder gets a moment to close its file.
async fn abort(
    watch: &Watch,
    actors: &mut [Child],
    learner: &mut Child,
    recorder: Option<&mut Child>,
) {
    watch.stop_everyone();
    for a in actors.iter_mut() {
        let _ = a.kill().await;
    }
    let _ = learner.kill().await;
    if let Some(r) = recorder {
        wait_or_kill(r, Duration::from_secs(3)).await;
    }
}

async fn wait_or_kill(child: &mut Child, within: Duration) {
    let deadline = Instant::now() + within;
    while matches!(child.try_wait(), Ok(None)) && Instant::now() < deadline {
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    let _ = child.kill().await;
}

async fn supervise(
    topo: &Topology,
    out: &Path,
    opts: RunOptions,
    resume: Option<u32>,
) -> Result<RunSummary> {
    let t0 = Instant::now();
    let bus = Bus::new();
    let exe = this_binary()?;
    let roles = Roles {
        topo,
        out,
        bus: &bus,
        resume,
    };
    let mut watch = Watch::new(&bus)?;
    bus.restrict();

    // The recorder subscribes before anyone publishes, so it misses nothing.
    let mcap_path = out.join(match resume {
        Some(r) => format!("run-from-{r}.mcap"),
        None => "run.mcap".into(),
    });
    let mut recorder = None;
    if topo.record {
        let (ready, log) = (out.join(".recorder.ready"), out.join("recorder.log"));
        let _ = std::fs::remove_file(&ready);
        let mut child = spawn_niced(&exe, &roles.recorder(&mcap_path, &ready), &log)?;
        wait_ready(
            &mut child,
            &ready,
            "the recorder",
            &log,
            Duration::from_secs(20),
        )
        .await?;
        recorder = Some(child);
    }

    // The reward server (a frozen learned reward), before the learner needs it.
    let mut reward_server = None;
    if let Some(ens) = &topo.reward_ensemble {
        let (ready, log) = (
            out.join(".reward-server.ready"),
            out.join("reward-server.log"),
        );
        let _ = std::fs::remove_file(&ready);
        let mut child = spawn(&exe, &roles.reward_server(ens, &ready), &log)?;
        wait_ready(
            &mut child,
            &ready,
            "the reward server",
            &log,
            Duration::from_secs(30),
        )
        .await?;
        reward_server = Some(child);
    }
    let metrics = out.join("metrics.jsonl");
    if resume.is_none() {
        // A fresh run must not show a previous run's rounds.
        let _ = std::fs::remove_file(&metrics);
    }
    let mut learner = spawn(&exe, &roles.learner(), &out.join("learner.log"))?;
    let mut actors = Vec::new();
    let mut started = Vec::new();
    for i in 0..topo.actors {
        actors.push(spawn(
            &exe,
            &roles.actor(i, false),
            &out.join(format!("actor-{i}.log")),
        )?);
        started.push(Instant::now());
    }
    write_pids(
        out,
        &bus,
        &learner,
        &actors,
        recorder.as_ref(),
        reward_server.as_ref(),
    )?;
    let bar = opts.progress.then(|| {
        let b = indicatif::ProgressBar::new(topo.iterations as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{elapsed_precise} [{bar:30}] {pos}/{len} it  {msg}",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        b
    });
    let first_round = resume.unwrap_or(0) as usize;
    let silence = Duration::from_secs_f64(topo.heartbeat_timeout_s);
    let mut restarts = 0u32;
    let mut tick = tokio::time::interval(Duration::from_millis(200));
    let ctrl_c = tokio::signal::ctrl_c();
    tokio::pin!(ctrl_c);
    // SIGTERM too: a killed launcher must not leave its role processes running.
    let mut term = tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate())
        .context("installing the SIGTERM handler")?;
    let status = loop {
        let signal = tokio::select! {
            _ = &mut ctrl_c => Some("Ctrl-C"),
            _ = term.recv() => Some("SIGTERM"),
            _ = tick.tick() => None,
        };
        if let Some(why) = signal {
            tracing::warn!("{why}: stopping every process");
            abort(&watch, &mut actors, &mut learner, recorder.as_mut()).await;
            bail!(
                "interrupted ({why}); partial results are in {}",
                out.display()
            );
        }
        bus.restrict();
        watch.drain();
        if let Some(st) = learner.try_wait()? {
            break st;
        }
        let mut restarted = false;
        for (i, a) in actors.iter_mut().enumerate() {
            let role = role::ACTOR_BASE + i as u32;
            let last = watch.last_beat.get(&role).copied().unwrap_or(started[i]);
            if last.elapsed() > silence && matches!(a.try_wait(), Ok(None)) {
                tracing::warn!(actor = i, "no heartbeat for {silence:?}: killing it");
                let _ = a.kill().await;
            }
            if let Some(st) = a.try_wait()?
                && !st.success()
            {
                restarts += 1;
                if restarts > topo.max_restarts {
                    let _ = learner.kill().await;
                    bail!(
                        "actors crashed {restarts} times (see {}/actor-*.log); giving up",
                        out.display()
                    );
                }
                tracing::warn!(actor = i, %st, "actor crashed; restarting");
                *a = spawn(
                    &exe,
                    &roles.actor(i, true),
                    &out.join(format!("actor-{i}.log")),
                )?;
                started[i] = Instant::now();
                watch.last_beat.remove(&role);
                restarted = true;
            }
        }
        if let Some(r) = recorder.as_mut()
            && let Some(st) = r.try_wait()?
        {
            // A clean exit is the learner's stop arriving before this tick saw the
            // learner end; anything else cut the recording short.
            if st.success() {
                tracing::debug!("the recorder finished on the learner's stop");
            } else {
                tracing::error!(%st, "the recorder died; {} is cut short (darl audit --repair)", mcap_path.display());
            }
            recorder = None;
        }
        // The learner would wait out its query timeout (minutes) on a dead server.
        if let Some(r) = reward_server.as_mut()
            && let Some(st) = r.try_wait()?
        {
            abort(&watch, &mut actors, &mut learner, recorder.as_mut()).await;
            bail!(
                "the reward server died ({st}); see {}",
                out.join("reward-server.log").display()
            );
        }
        if restarted {
            write_pids(
                out,
                &bus,
                &learner,
                &actors,
                recorder.as_ref(),
                reward_server.as_ref(),
            )?;
        }
        if let Some(b) = &bar {
            let (n, ret) = read_progress(&metrics);
            b.set_position(n as u64);
            let done = n.saturating_sub(first_round);
            let sps = (done * topo.samples_per_round()) as f64 / t0.elapsed().as_secs_f64();
            b.set_message(format!(
                "return {}  {sps:.0} samples/s",
                ret.map_or("-".into(), |r| format!("{r:.0}"))
            ));
        }
    };
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    // The learner's stop command reaches actors and recorder; make sure, then wait.
    watch.stop_everyone();
    for a in actors.iter_mut() {
        wait_or_kill(a, Duration::from_secs(5)).await;
    }
    if let Some(r) = recorder.as_mut() {
        wait_or_kill(r, Duration::from_secs(15)).await;
    }
    if let Some(mut r) = reward_server {
        // SIGINT: the server finishes and prints its stats into its log.
        if let Some(pid) = r.id() {
            let _ = Command::new("kill")
                .args(["-INT", &pid.to_string()])
                .status()
                .await;
        }
        wait_or_kill(&mut r, Duration::from_secs(5)).await;
    }
    if !status.success() {
        let dir = darl_learner::checkpoint::dir(out);
        let hint = match darl_learner::checkpoint::latest_complete(&dir, topo.actors) {
            Some(r) => format!(
                "its last checkpoint is round {r} in {}; continue with `darl run <topology> --out {} --resume`",
                dir.display(),
                out.display()
            ),
            None => "it left no complete checkpoint".into(),
        };
        if let Some(full) = disk_full(out) {
            bail!("the learner failed ({status}): {full}; {hint}");
        }
        let log = out.join("learner.log");
        let said = std::fs::read_to_string(&log)
            .ok()
            .and_then(|t| {
                t.lines()
                    .rev()
                    .find(|l| l.contains("error"))
                    .map(|l| format!(": {}", l.trim()))
            })
            .unwrap_or_default();
        bail!(
            "the learner failed ({status}){said}; see {}; {hint}",
            log.display()
        );
    }
    let (n, last) = read_progress(&metrics);
    drop(watch);
    drop(bus);
    let audit = if topo.record {
        let rep = darl_recorder::audit(&mcap_path)
            .with_context(|| format!("auditing {}", mcap_path.display()))?;
        Some(AuditBrief {
            file: rep.file,
            ok: rep.ok,
            messages: rep.messages,
            topics: rep.topics,
            violations: rep.violations,
        })
    } else {
        None
    };
    Ok(RunSummary {
        out: out.display().to_string(),
        iterations: n,
        last_return: last,
        actor_restarts: restarts,
        resumed_from: resume,
        audit,
        seconds: t0.elapsed().as_secs_f64(),
    })
}

/// `processes.json` in the run folder: the pids of the live children (for operators and tests).
fn write_pids(
    out: &Path,
    bus: &Bus,
    learner: &Child,
    actors: &[Child],
    recorder: Option<&Child>,
    reward_server: Option<&Child>,
) -> Result<()> {
    let v = serde_json::json!({
        "bus_prefix": bus.prefix,
        "learner": learner.id(),
        "actors": actors.iter().map(|a| a.id()).collect::<Vec<_>>(),
        "recorder": recorder.and_then(|r| r.id()),
        "reward_server": reward_server.and_then(|r| r.id()),
    });
    std::fs::write(out.join("processes.json"), v.to_string()).context("writing processes.json")
}

fn rand_suffix() -> u32 {
    use std::hash::{BuildHasher, Hasher};
    let mut h = std::collections::hash_map::RandomState::new().build_hasher();
    h.write_u32(std::process::id());
    h.finish() as u32
}

/// Rounds done and the newest training return, from the learner's metrics file.
pub fn read_progress(path: &Path) -> (usize, Option<f64>) {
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
