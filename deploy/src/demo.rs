//! `darl demo`: the main job on defaults, as far as the system goes today.
//!
//! Samples the task's 20-env gravity transfer task, measures how long a zero-torque
//! robot stays up in each env (a plot of fall time against gravity), renders the
//! robot and benchmarks the vector env. Then the whole story at tiny scale, every
//! stage through real learner, actor, recorder and reward-server processes on the
//! bus: learn a DARL reward from the shipped demonstrations, serve it, train a fresh
//! policy on it in the gravity transfer task next to one trained on the true reward,
//! and report the reward consistency. Everything goes to the run folder.
//!
//! A person at the terminal sees one line per stage on stderr as it starts and a
//! short summary at the end (the numbers, the files to open); the JSON goes to
//! `<out>/summary.json` (and to stdout instead of the summary with `--json`).

use crate::policy::PolicySpec;
use crate::transfer::{self, RewardSource, TransferConfig};
use crate::{bench, render, rollout};
use anyhow::{Context, Result, anyhow};
use darl_protocol::record::Payloads;
use darl_sim::{Perturb, Task, TransferTask};
use plotters::prelude::*;
use serde::Serialize;
use std::io::Write;
use std::path::{Path, PathBuf};

/// One env of the transfer task and how its zero-action episode went.
#[derive(Debug, Clone, Serialize)]
pub struct EnvResult {
    /// Index in the transfer task.
    pub env: usize,
    /// Gravity multiplier of the env.
    pub gravity_scale: f32,
    /// Mean length of its zero-action episodes.
    pub mean_length: f64,
    /// Their mean return.
    pub mean_return: f64,
}

/// Zero-action episodes per env (each from its own reset noise).
const EPISODES: usize = 5;

/// What `demo` prints last.
#[derive(Debug, Clone, Serialize)]
pub struct DemoSummary {
    /// Robot task (robot and variant, e.g. `hopper`).
    pub task: String,
    /// The run folder.
    pub out: String,
    /// Correlation between gravity scale and mean zero-action episode length over the 20 envs.
    pub gravity_length_correlation: f64,
    /// Vector-env throughput of the bench step.
    pub steps_per_sec: f64,
    /// Members of the DARL reward learned from the demonstrations.
    pub learned_members: usize,
    /// True return of the policy of that reward learning (original robot, deterministic).
    pub learned_policy_return: Option<f64>,
    /// Reward consistency (Eq. 12) of the fresh policy's training on the served reward.
    pub transfer_rc: Option<f64>,
    /// True return `J^r` of its first and last window.
    pub transfer_returns: (Option<f64>, Option<f64>),
    /// Its final deterministic true return in the 20 gravity-perturbed envs.
    pub transfer_final_return: f64,
    /// The same for a fresh policy trained on the true reward (the oracle).
    pub oracle_final_return: f64,
    /// The oracle's `J^r` of its first and last window.
    pub oracle_returns: (Option<f64>, Option<f64>),
    /// Files written.
    pub files: Vec<String>,
}

/// The stages, for the progress lines.
const STAGES: usize = 6;

fn stage(k: usize, what: &str) {
    crate::say!("[{k}/{STAGES}] {what}");
}

/// Runs the demo for `task` into `out`; writes `summary.json` there.
pub fn run(task: Task, seed: u64, out: &Path) -> Result<DemoSummary> {
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    stage(
        1,
        &format!(
            "{task}: the 20-env gravity transfer task of seed {seed}, zero-torque episodes in each env"
        ),
    );
    let transfer = TransferTask::new(
        task,
        Perturb {
            gravity: true,
            ..Perturb::NONE
        },
        seed,
    );
    let params = transfer.sample()?;
    let mut results = Vec::new();
    let bar = indicatif::ProgressBar::new(params.len() as u64).with_message("zero-action episodes");
    for (i, p) in params.iter().enumerate() {
        let s = rollout::run(&rollout::RolloutConfig {
            task,
            policy: PolicySpec::Zero,
            episodes: EPISODES,
            seed,
            dynamics: p.clone(),
            reset_noise: 1.0,
            trace: None,
        })?;
        results.push(EnvResult {
            env: i,
            gravity_scale: p.gravity_scale,
            mean_length: s.mean_length,
            mean_return: s.mean_return,
        });
        bar.inc(1);
    }
    bar.finish_and_clear();
    let mut files = Vec::new();
    let mut push = |p: PathBuf| files.push(p.display().to_string());

    let jsonl = out.join("transfer_zero_action.jsonl");
    let mut f =
        std::fs::File::create(&jsonl).with_context(|| format!("creating {}", jsonl.display()))?;
    for r in &results {
        writeln!(f, "{}", serde_json::to_string(r)?)?;
    }
    push(jsonl);
    let plot = out.join("fall_length_vs_gravity.png");
    plot_lengths(task, &results, &plot)?;
    push(plot);
    stage(2, "drawing the robot and timing the vector env");
    let picture = out.join("robot.png");
    render::render(task, seed, 120, &PolicySpec::Random, &picture)?;
    push(picture);
    let b = bench::sim(task, 20, 100_000, seed)?;
    let bench_file = out.join("bench_sim.json");
    std::fs::write(&bench_file, serde_json::to_string(&b)?)?;
    push(bench_file);

    // Learn -> serve -> transfer at tiny scale (1,000-sample rounds).
    let demos = crate::demos::shipped(task);
    anyhow::ensure!(
        demos.exists(),
        "{} is missing: run the demo from the repository root",
        demos.display()
    );
    let learn_topo = crate::learn::topology(
        task,
        darl_learner::Algo::Darl,
        crate::expert::Scale::Tiny,
        Some(4),
        seed,
        demos,
        Default::default(),
    )?;
    let learn_dir = out.join("learn");
    stage(
        3,
        "learning a DARL reward from the shipped demonstrations (recorder, learner, 2 actors on the bus)",
    );
    let learned = crate::learn::run(&learn_topo, &learn_dir, false, Payloads::Full)?;
    push(learn_dir.join("learning_curve.png"));
    let tiny = |reward| {
        let mut c = TransferConfig::new(task, "gravity", reward, 12, seed);
        c.samples_per_round = 1_000;
        c.window_steps = 1_000;
        c
    };
    let ens = RewardSource::Ensemble(learn_dir.join("reward.ensemble"));
    stage(
        4,
        &format!(
            "serving it ({} members) and training a fresh policy on it in the 20 gravity envs",
            learned.members
        ),
    );
    let darl = transfer::run(
        &tiny(ens),
        &out.join("transfer-darl"),
        false,
        Payloads::Full,
    )?;
    stage(5, "the same fresh policy on the true reward (the oracle)");
    let oracle = transfer::run(
        &tiny(RewardSource::True),
        &out.join("transfer-oracle"),
        false,
        Payloads::Full,
    )?;
    push(out.join("transfer-darl/learning_curve.png"));
    push(out.join("transfer-darl/transfer.json"));
    push(out.join("transfer-oracle/transfer.json"));
    let ends = |r: &transfer::TransferReport| {
        (
            r.windows.first().map(|w| w.true_return),
            r.windows.last().map(|w| w.true_return),
        )
    };
    let xs: Vec<f64> = results.iter().map(|r| r.gravity_scale as f64).collect();
    let ys: Vec<f64> = results.iter().map(|r| r.mean_length).collect();
    stage(6, "writing the summary");
    let summary_file = out.join("summary.json");
    push(summary_file.clone());
    let s = DemoSummary {
        task: task.name().into(),
        out: out.display().to_string(),
        gravity_length_correlation: correlation(&xs, &ys),
        steps_per_sec: b.steps_per_sec,
        learned_members: learned.members,
        learned_policy_return: learned.eval_true_return,
        transfer_rc: darl.rc,
        transfer_returns: ends(&darl),
        transfer_final_return: darl.final_return,
        oracle_final_return: oracle.final_return,
        oracle_returns: ends(&oracle),
        files,
    };
    crate::write_json(&summary_file, &s)?;
    Ok(s)
}

impl DemoSummary {
    /// A few lines for a person: what ran, the numbers, the files to open.
    pub fn human(&self) -> String {
        let f = |x: Option<f64>| x.map_or("n/a".into(), |v| format!("{v:.0}"));
        let rc = self.transfer_rc.map_or("n/a".into(), |v| format!("{v:.2}"));
        format!(
            "DARL-rs demo on {task} (tiny scale: 1,000-sample rounds, a few rounds per stage):\n\
             - zero-torque robots fall sooner under stronger gravity: correlation {corr:.2} over the 20 envs\n\
             - vector env: {sps:.0} env steps/s\n\
             - learned a DARL reward with {m} members; its learning policy's true return {lp}\n\
             - fresh policy on the served reward: true return {t0} -> {t1}, final {tf:.0}, reward consistency {rc}\n\
             - fresh policy on the true reward: {o0} -> {o1}, final {of:.0}\n\
             Open: {out}/fall_length_vs_gravity.png, {out}/robot.png, {out}/transfer-darl/learning_curve.png\n\
             All numbers: {out}/summary.json. Full size: darl learn, darl transfer, darl compare (README).",
            task = self.task,
            corr = self.gravity_length_correlation,
            sps = self.steps_per_sec,
            m = self.learned_members,
            lp = f(self.learned_policy_return),
            t0 = f(self.transfer_returns.0),
            t1 = f(self.transfer_returns.1),
            tf = self.transfer_final_return,
            o0 = f(self.oracle_returns.0),
            o1 = f(self.oracle_returns.1),
            of = self.oracle_final_return,
            out = self.out,
        )
    }
}

/// Pearson correlation (0 when either side is constant).
pub fn correlation(xs: &[f64], ys: &[f64]) -> f64 {
    let n = xs.len() as f64;
    let (mx, my) = (xs.iter().sum::<f64>() / n, ys.iter().sum::<f64>() / n);
    let cov: f64 = xs.iter().zip(ys).map(|(x, y)| (x - mx) * (y - my)).sum();
    let vx: f64 = xs.iter().map(|x| (x - mx).powi(2)).sum();
    let vy: f64 = ys.iter().map(|y| (y - my).powi(2)).sum();
    if vx == 0.0 || vy == 0.0 {
        0.0
    } else {
        cov / (vx * vy).sqrt()
    }
}

fn plot_lengths(task: Task, results: &[EnvResult], path: &Path) -> Result<()> {
    crate::fonts::register()?;
    let e = |err: DrawingAreaErrorKind<_>| anyhow!("drawing {}: {err:?}", path.display());
    crate::plot::png(path, (640, 420), |root| {
        root.fill(&WHITE).map_err(e)?;
        let gmax = results
            .iter()
            .map(|r| r.gravity_scale)
            .fold(1.0f32, f32::max)
            * 1.05;
        let gmin = results
            .iter()
            .map(|r| r.gravity_scale)
            .fold(1.0f32, f32::min)
            * 0.95;
        let lmax = results
            .iter()
            .map(|r| r.mean_length as f32)
            .fold(1.0, f32::max)
            * 1.1;
        let mut chart = ChartBuilder::on(&root)
            .caption(
                format!("{task}: zero-torque episode length (mean of 5) in 20 gravity envs"),
                ("sans-serif", 18),
            )
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(56)
            .build_cartesian_2d(gmin..gmax, 0f32..lmax)
            .map_err(e)?;
        chart
            .configure_mesh()
            .x_desc("gravity scale")
            .y_desc("steps until termination")
            .draw()
            .map_err(e)?;
        chart
            .draw_series(
                results.iter().map(|r| {
                    Circle::new((r.gravity_scale, r.mean_length as f32), 5, BLUE.filled())
                }),
            )
            .map_err(e)?;
        root.present().map_err(e)?;
        Ok(())
    })
}
