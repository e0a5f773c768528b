//! `darl policy-dependency`: the paper's Section 6.2 observation, reproduced.
//!
//! 1. PPO on the true reward through the bus, recorded: the recording holds every
//!    iteration's data `B_i`.
//! 2. GAIL with every iteration's discriminator kept (`snapshots.ensemble`); DARL
//!    (`reward.ensemble`, one member per iteration). All three runs get the same
//!    env-step budget (DARL's iterations × its g_steps rounds), and the matrices
//!    compare them at the same env steps: the end of each DARL iteration.
//! 3. For every saved discriminator `D_k` (GAIL) or ensemble of the first `k` members
//!    (DARL) and every `B_i`: the classification precision `P = 1 − mean D` and the
//!    derived reward `R = mean −log(1 − D)` (for DARL, D is the ensemble's mean clipped
//!    normalized output, Eq. 10 averaged, and R its Eq. 11 reward), min-max normalized
//!    per discriminator as in the paper; heat maps and the JSON behind them.
//!
//! Each stage is skipped when its result is already in the output folder, so an
//! interrupted analysis resumes.

use crate::expert::Scale;
use crate::launch::{RunOptions, Topology};
use crate::plot::{Series, heat_map, lines};
use crate::recorded::Batches;
use anyhow::{Context, Result};
use darl_learner::Algo;
use darl_protocol::record::Payloads;
use darl_reward::Ensemble;
use darl_sim::Task;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// What to run.
#[derive(Debug, Clone)]
pub struct Config {
    /// Task (the paper uses halfcheetah: fixed-length episodes).
    pub task: Task,
    /// Iterations of DARL's Algorithm 2. Every run gets the same env-step budget:
    /// `iterations × g_steps(darl)` PPO rounds of 10,000 samples (true-reward PPO
    /// and GAIL, whose g_steps is 1, run that many rounds too).
    pub iterations: u32,
    /// Seed of all runs.
    pub seed: u64,
    /// Rows of `B_i` evaluated per iteration (evenly spaced over the batch).
    pub rows: usize,
    /// Demonstrations.
    pub demos: PathBuf,
    /// Folder of the three runs (large: recordings).
    pub out: PathBuf,
    /// Folder of the report and pictures (small: commit it).
    pub results: PathBuf,
}

/// One method's matrices: `[discriminator k][data iteration i]`.
#[derive(Debug, Serialize)]
pub struct Matrices {
    /// Raw precision `1 − mean D`.
    pub precision: Vec<Vec<f64>>,
    /// Raw derived reward `mean −log(1 − D)`.
    pub derived_reward: Vec<Vec<f64>>,
    /// Precision min-max normalized within each discriminator's row.
    pub precision_normalized: Vec<Vec<f64>>,
    /// Derived reward min-max normalized within each row.
    pub derived_reward_normalized: Vec<Vec<f64>>,
    /// Spearman rank correlation of the last discriminator's derived reward with the
    /// true return over the data iterations.
    pub final_rank_correlation: f64,
}

/// The JSON written next to the pictures.
#[derive(Debug, Serialize)]
pub struct Report {
    /// Robot task (robot and variant, e.g. `hopper`).
    pub task: String,
    /// DARL iterations (see [`Config::iterations`]).
    pub iterations: u32,
    /// PPO rounds of 10,000 samples of every run.
    pub rounds: u32,
    /// Env steps at which the data and the reward models are taken (columns and rows
    /// of the matrices): the end of every DARL iteration.
    pub env_steps: Vec<u64>,
    /// Rows evaluated per data iteration.
    pub rows_per_iteration: usize,
    /// True return of the data at each of `env_steps`, estimated as 1000 × the mean
    /// true reward per step of that round (the task's episodes last 1000 steps).
    pub true_return: Vec<f64>,
    /// GAIL's saved discriminators.
    pub gail: Matrices,
    /// DARL's ensemble, growing.
    pub darl: Matrices,
    /// Commands that produced the runs.
    pub commands: Vec<String>,
}

/// Whether `run` holds `file` and all `rounds` rounds (a stage to skip on resume).
fn done(run: &Path, file: &str, rounds: u32) -> bool {
    run.join(file).exists()
        && crate::launch::read_progress(&run.join("metrics.jsonl")).0 == rounds as usize
}

/// Runs (or resumes) the analysis; returns the report (also written to
/// `<results>/report.json`, next to the heat maps).
pub fn run(cfg: &Config, progress: bool) -> Result<Report> {
    std::fs::create_dir_all(&cfg.out)?;
    let (envs, steps, _) = Scale::Paper.shape(2);
    let mut commands = Vec::new();
    let g_darl = darl_learner::RewardConfig::paper(Algo::Darl, cfg.task)?.g_steps as u32;
    let g_gail = darl_learner::RewardConfig::paper(Algo::Gail, cfg.task)?.g_steps as u32;
    let rounds = cfg.iterations * g_darl;
    // 1. True-reward PPO, recorded.
    let ppo_dir = cfg.out.join("true-reward");
    let mut topo = Topology::new(cfg.task, 2, envs, steps, rounds);
    topo.seed = cfg.seed;
    topo.checkpoint_every = 0;
    commands.push(format!(
        "true-reward PPO: {}",
        toml::to_string(&topo)?.replace('\n', "; ")
    ));
    if !done(&ppo_dir, "policy.bin", rounds) {
        crate::launch::run(
            &topo,
            &ppo_dir,
            RunOptions {
                progress,
                ..RunOptions::default()
            },
        )?;
    }
    // 2. GAIL with every discriminator kept, and DARL.
    let gail_dir = cfg.out.join("gail");
    let mut gail = crate::learn::topology(
        cfg.task,
        Algo::Gail,
        Scale::Paper,
        Some(rounds / g_gail),
        cfg.seed,
        cfg.demos.clone(),
        Default::default(),
    )?;
    gail.keep_snapshots = true;
    commands.push(format!(
        "gail: {}",
        toml::to_string(&gail)?.replace('\n', "; ")
    ));
    if !done(&gail_dir, "snapshots.ensemble", rounds) {
        crate::learn::run(&gail, &gail_dir, progress, Payloads::Full)?;
    }
    let darl_dir = cfg.out.join("darl");
    let darl = crate::learn::topology(
        cfg.task,
        Algo::Darl,
        Scale::Paper,
        Some(cfg.iterations),
        cfg.seed,
        cfg.demos.clone(),
        Default::default(),
    )?;
    commands.push(format!(
        "darl: {}",
        toml::to_string(&darl)?.replace('\n', "; ")
    ));
    if !done(&darl_dir, "reward.ensemble", rounds) {
        crate::learn::run(&darl, &darl_dir, progress, Payloads::Full)?;
    }
    // 3. The data at the end of every DARL iteration (every g_darl-th round).
    let versions: Vec<u64> = (1..=cfg.iterations).map(|t| (t * g_darl) as u64).collect();
    let data = Batches::read(&ppo_dir.join("run.mcap"), cfg.task, &versions, cfg.rows)?;
    let (od, ad) = (cfg.task.obs_dim(), cfg.task.act_dim());
    let load = |p: PathBuf| {
        Ensemble::load_for(&p, cfg.task.name(), od, ad)
            .with_context(|| format!("reading {}", p.display()))
    };
    let gail_snaps = load(gail_dir.join("snapshots.ensemble"))?;
    let darl_ens = load(darl_dir.join("reward.ensemble"))?;
    anyhow::ensure!(
        gail_snaps.len() == rounds as usize && darl_ens.len() == cfg.iterations as usize,
        "expected {rounds} GAIL snapshots and {} DARL members, found {} and {}",
        cfg.iterations,
        gail_snaps.len(),
        darl_ens.len()
    );
    // At the same env steps: GAIL's discriminator of that round alone; DARL's
    // ensemble of the members up to that iteration.
    let per = (g_darl / g_gail) as usize;
    let gail_m = matrices(&data, cfg.iterations as usize, |k| {
        window(&gail_snaps, k * per - 1..k * per)
    })?;
    let darl_m = matrices(&data, cfg.iterations as usize, |k| window(&darl_ens, 0..k))?;
    let report = Report {
        task: cfg.task.name().into(),
        iterations: cfg.iterations,
        rounds,
        env_steps: versions
            .iter()
            .map(|&v| v * (envs * steps * 2) as u64)
            .collect(),
        rows_per_iteration: cfg.rows,
        true_return: data.true_return.clone(),
        gail: gail_m,
        darl: darl_m,
        commands,
    };
    std::fs::create_dir_all(&cfg.results)?;
    write_pictures(&cfg.results, &report)?;
    std::fs::write(
        cfg.results.join("report.json"),
        serde_json::to_string_pretty(&report)?,
    )?;
    Ok(report)
}

/// Precision and derived reward of `window(k)` for k = 1..=m on every iteration's data.
fn matrices(
    data: &Batches,
    m: usize,
    window: impl Fn(usize) -> Result<Ensemble, darl_reward::RewardError>,
) -> Result<Matrices> {
    let rows = data.ranges.last().map_or(0, |r| r.end);
    let (mut prec, mut rew) = (Vec::new(), Vec::new());
    let mut out = vec![0.0f32; rows];
    let mut mean = vec![0.0f32; rows];
    let mut scratch = darl_reward::EnsembleScratch::default();
    for k in 1..=m {
        let e = window(k)?;
        let mut per_member = vec![0.0f32; rows * e.len()];
        e.evaluate(
            &data.obs,
            &data.act,
            &mut out,
            Some(&mut per_member),
            &mut scratch,
        )?;
        // The value inside the reward's log: mean D (one discriminator) or the mean
        // clipped normalized output of Eq. 10 (ensemble).
        for (m, row) in mean.iter_mut().zip(per_member.chunks_exact(e.len())) {
            *m = row.iter().sum::<f32>() / e.len() as f32;
        }
        let (mut p_row, mut r_row) = (Vec::new(), Vec::new());
        for r in &data.ranges {
            let len = r.len() as f64;
            p_row.push(1.0 - mean[r.clone()].iter().map(|&v| v as f64).sum::<f64>() / len);
            r_row.push(out[r.clone()].iter().map(|&v| v as f64).sum::<f64>() / len);
        }
        prec.push(p_row);
        rew.push(r_row);
    }
    let final_rank_correlation =
        spearman(rew.last().map_or(&[][..], |v| &v[..]), &data.true_return);
    Ok(Matrices {
        precision_normalized: prec.iter().map(|r| min_max(r)).collect(),
        derived_reward_normalized: rew.iter().map(|r| min_max(r)).collect(),
        precision: prec,
        derived_reward: rew,
        final_rank_correlation,
    })
}

/// The ensemble of members `range` of `e`, as it would have been exported then (Eq. 8's
/// D^min and D^max over those members only).
fn window(
    e: &Ensemble,
    range: std::ops::Range<usize>,
) -> Result<Ensemble, darl_reward::RewardError> {
    Ensemble::new(
        e.task(),
        e.algo(),
        e.obs_norm().clone(),
        e.members()[range].to_vec(),
        e.form(),
    )
}

fn min_max(v: &[f64]) -> Vec<f64> {
    let (lo, hi) = v
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), &x| (a.min(x), b.max(x)));
    let span = hi - lo;
    v.iter()
        .map(|&x| if span > 0.0 { (x - lo) / span } else { 0.5 })
        .collect()
}

fn ranks(v: &[f64]) -> Vec<f64> {
    let mut idx: Vec<usize> = (0..v.len()).collect();
    idx.sort_by(|&a, &b| v[a].total_cmp(&v[b]));
    let mut r = vec![0.0; v.len()];
    for (rank, &i) in idx.iter().enumerate() {
        r[i] = rank as f64;
    }
    r
}

/// Spearman rank correlation (no tie correction; returns are continuous).
fn spearman(a: &[f64], b: &[f64]) -> f64 {
    if a.len() != b.len() || a.len() < 2 {
        return f64::NAN;
    }
    let (ra, rb) = (ranks(a), ranks(b));
    let m = (a.len() as f64 - 1.0) / 2.0;
    let (mut num, mut da, mut db) = (0.0, 0.0, 0.0);
    for (x, y) in ra.iter().zip(&rb) {
        num += (x - m) * (y - m);
        da += (x - m).powi(2);
        db += (y - m).powi(2);
    }
    num / (da * db).sqrt()
}

fn write_pictures(out: &Path, r: &Report) -> Result<()> {
    for (name, m) in [("gail", &r.gail), ("darl", &r.darl)] {
        let who = if name == "gail" {
            "GAIL discriminator at iteration k"
        } else {
            "DARL ensemble at iteration k"
        };
        heat_map(
            &out.join(format!("{name}_precision.png")),
            &format!(
                "{}: classification precision of the {who} (min-max per row)",
                r.task
            ),
            "data of the true-reward PPO run at iteration i (x 50,000 env steps)",
            "reward model at iteration k (x 50,000 env steps)",
            &m.precision_normalized,
        )?;
        heat_map(
            &out.join(format!("{name}_derived_reward.png")),
            &format!("{}: derived reward of the {who} (min-max per row)", r.task),
            "data of the true-reward PPO run at iteration i (x 50,000 env steps)",
            "reward model at iteration k (x 50,000 env steps)",
            &m.derived_reward_normalized,
        )?;
    }
    let last = |m: &Matrices| -> Vec<(f64, f64)> {
        m.derived_reward_normalized
            .last()
            .map(|row| {
                r.true_return
                    .iter()
                    .copied()
                    .zip(row.iter().copied())
                    .collect()
            })
            .unwrap_or_default()
    };
    lines(
        &out.join("derived_vs_true_return.png"),
        &format!(
            "{}: derived reward of the final reward vs true return",
            r.task
        ),
        "true return of the data (1000 x mean reward per step)",
        "derived reward (min-max normalized)",
        &[
            Series {
                label: "GAIL, last discriminator",
                points: sorted(last(&r.gail)),
            },
            Series {
                label: "DARL, whole ensemble",
                points: sorted(last(&r.darl)),
            },
        ],
    )?;
    Ok(())
}

fn sorted(mut v: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
    v.sort_by(|a, b| a.0.total_cmp(&b.0));
    v
}
