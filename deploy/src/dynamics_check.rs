//! `darl dynamics-check`: the paper's Fig. 4 (and its appendix extension). Policies
//! trained in a gravity-perturbed task (the checkpoints of a transfer run) act under
//! a grid of gravity scales; the episodes whose true return lies in a narrow band
//! around one target are kept, so the true return is held fixed while gravity
//! changes. Two rewards score them: DARL with its MI loss and DARL with η = 0. A
//! dynamics-agnostic reward gives those episodes the same derived return at every
//! gravity; one that has learned the dynamics does not.

use crate::plot::{Series, lines};
use crate::transfer::mean_se;
use anyhow::{Context, Result};
use darl_learner::checkpoint::{LearnerCheckpoint, learner_rounds};
use darl_learner::{Agent, Collector, Ppo, Rollout};
use darl_reward::Ensemble;
use darl_sim::{DynamicsParams, PERTURB_BASE, Task, VecEnv};
use serde::Serialize;
use std::path::{Path, PathBuf};

/// A check.
#[derive(Debug, Clone)]
pub struct Config {
    /// Robot task (robot and variant, e.g. `hopper`).
    pub task: Task,
    /// A run folder whose checkpoints hold the policies.
    pub run: PathBuf,
    /// The reward trained with the MI loss.
    pub with_mi: PathBuf,
    /// The same method with η = 0.
    pub without_mi: PathBuf,
    /// Gravity scales `1.5^u`, `u` evenly spaced over [-ξ, ξ].
    pub gravities: usize,
    /// ξ of the grid (the task's transfer ξ by default).
    pub xi: f32,
    /// Episodes of every policy at every gravity.
    pub episodes: usize,
    /// Kept episodes' true returns are within this fraction of the target.
    pub band: f64,
    /// Target true return (default: the median over all episodes).
    pub target: Option<f64>,
    /// Random seed (envs, networks, samples).
    pub seed: u64,
    /// Result folder.
    pub out: PathBuf,
}

/// One episode.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Episode {
    /// Gravity scale.
    pub gravity: f32,
    /// Checkpoint round of the policy.
    pub round: u32,
    /// Its return under the true reward.
    pub true_return: f64,
    /// Return under the reward with the MI loss.
    pub with_mi: f64,
    /// Return under the reward with η = 0.
    pub without_mi: f64,
}

/// The kept episodes at one gravity.
#[derive(Debug, Clone, Serialize)]
pub struct Bin {
    /// Gravity scale.
    pub gravity: f32,
    /// Kept episodes.
    pub episodes: usize,
    /// Their mean true return.
    pub true_return: f64,
    /// Mean derived return with the MI loss, and its standard error.
    pub with_mi: (f64, f64),
    /// The same without it.
    pub without_mi: (f64, f64),
}

/// `dynamics_check.json`.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    /// Robot task (robot and variant, e.g. `hopper`).
    pub task: String,
    /// Policies' run folder and rounds.
    pub run: String,
    /// The policies' checkpoint rounds.
    pub rounds: Vec<u32>,
    /// Reward files.
    pub with_mi: String,
    /// Reward files.
    pub without_mi: String,
    /// Target true return and band.
    pub target: f64,
    /// Relative half-width of the band.
    pub band: f64,
    /// Per gravity (only gravities with at least 2 kept episodes).
    pub bins: Vec<Bin>,
    /// (max − min) / mean over the bins of the derived return, with the MI loss.
    pub spread_with_mi: f64,
    /// The same without it.
    pub spread_without_mi: f64,
    /// Least-squares slope of the derived return over log2 gravity, relative to its
    /// mean, with the MI loss.
    pub slope_with_mi: f64,
    /// The same without it.
    pub slope_without_mi: f64,
    /// The same relative spread of the kept episodes' true return (the control).
    pub spread_true: f64,
    /// Every episode.
    pub all: Vec<Episode>,
}

/// Runs the check; writes `dynamics_check.json` and `dynamics_check.png` into `out`.
pub fn run(cfg: &Config) -> Result<Report> {
    anyhow::ensure!(cfg.gravities >= 2, "--gravities must be at least 2");
    anyhow::ensure!(cfg.episodes >= 1, "--episodes must be at least 1");
    anyhow::ensure!(cfg.band > 0.0, "--band must be positive");
    let (od, ad) = (cfg.task.obs_dim(), cfg.task.act_dim());
    let load = |p: &Path| {
        Ensemble::load_for(p, cfg.task.name(), od, ad)
            .with_context(|| format!("reading {}", p.display()))
    };
    let (with_mi, without_mi) = (load(&cfg.with_mi)?, load(&cfg.without_mi)?);
    let dir = darl_learner::checkpoint::dir(&cfg.run);
    let rounds = learner_rounds(&dir);
    anyhow::ensure!(
        !rounds.is_empty(),
        "no learner checkpoints in {}",
        dir.display()
    );
    let gravities: Vec<f32> = (0..cfg.gravities)
        .map(|k| {
            let u = -cfg.xi + 2.0 * cfg.xi * k as f32 / (cfg.gravities - 1) as f32;
            PERTURB_BASE.powf(u)
        })
        .collect();
    // One env per (gravity, repeat): every policy runs all of them at once.
    let params: Vec<DynamicsParams> = gravities
        .iter()
        .flat_map(|&g| {
            (0..cfg.episodes).map(move |_| DynamicsParams {
                gravity_scale: g,
                ..Default::default()
            })
        })
        .collect();
    let mut all = Vec::new();
    let mut ro = Rollout::default();
    let (mut r1, mut r2) = (Vec::new(), Vec::new());
    for (pi, &round) in rounds.iter().enumerate() {
        let c = LearnerCheckpoint::load(&dir, round)?;
        anyhow::ensure!(
            c.task == cfg.task.name(),
            "the checkpoints are of {}, not {}",
            c.task,
            cfg.task
        );
        c.ppo.check(cfg.task.obs_dim(), cfg.task.act_dim())?;
        let agent: Agent = Ppo::from_state(c.ppo).agent;
        let venv = VecEnv::from_params(cfg.task, &params)?;
        let mut col = Collector::new(venv, cfg.seed.wrapping_add(pi as u64 * 7919))?;
        let steps = darl_sim::MAX_EPISODE_STEPS as usize;
        col.collect(&agent.policy, &agent.obs_norm, steps, &mut ro)?;
        r1.resize(ro.len(), 0.0);
        r2.resize(ro.len(), 0.0);
        with_mi.rewards(&ro.obs, &ro.actions, &mut r1)?;
        without_mi.rewards(&ro.obs, &ro.actions, &mut r2)?;
        // The first whole episode of each env.
        let n = ro.n_envs;
        for (i, p) in params.iter().enumerate() {
            let (mut t, mut a, mut b) = (0.0f64, 0.0f64, 0.0f64);
            for s in 0..ro.steps {
                let k = s * n + i;
                t += ro.rewards[k] as f64;
                a += r1[k] as f64;
                b += r2[k] as f64;
                if ro.done[k] {
                    all.push(Episode {
                        gravity: p.gravity_scale,
                        round,
                        true_return: t,
                        with_mi: a,
                        without_mi: b,
                    });
                    break;
                }
            }
        }
    }
    let target = cfg.target.unwrap_or_else(|| {
        let mut r: Vec<f64> = all.iter().map(|e| e.true_return).collect();
        r.sort_by(f64::total_cmp);
        r.get(r.len() / 2).copied().unwrap_or(0.0)
    });
    let half = cfg.band * target.abs().max(1.0);
    let bins: Vec<Bin> = gravities
        .iter()
        .filter_map(|&g| {
            let kept: Vec<&Episode> = all
                .iter()
                .filter(|e| e.gravity == g && (e.true_return - target).abs() <= half)
                .collect();
            (kept.len() >= 2).then(|| {
                let col = |f: fn(&Episode) -> f64| {
                    mean_se(&kept.iter().map(|e| f(e)).collect::<Vec<_>>())
                };
                Bin {
                    gravity: g,
                    episodes: kept.len(),
                    true_return: col(|e| e.true_return).0,
                    with_mi: col(|e| e.with_mi),
                    without_mi: col(|e| e.without_mi),
                }
            })
        })
        .collect();
    anyhow::ensure!(
        bins.len() >= 2,
        "fewer than 2 gravities have 2 episodes within {:.0} % of the target return {target:.1}: widen --band or add --episodes",
        cfg.band * 100.0
    );
    let stat = |f: fn(&Bin) -> f64| {
        let ys: Vec<f64> = bins.iter().map(f).collect();
        let xs: Vec<f64> = bins.iter().map(|b| (b.gravity as f64).log2()).collect();
        (spread(&ys), relative_slope(&xs, &ys))
    };
    let (spread_with_mi, slope_with_mi) = stat(|b| b.with_mi.0);
    let (spread_without_mi, slope_without_mi) = stat(|b| b.without_mi.0);
    let report = Report {
        task: cfg.task.name().into(),
        run: cfg.run.display().to_string(),
        rounds,
        with_mi: cfg.with_mi.display().to_string(),
        without_mi: cfg.without_mi.display().to_string(),
        target,
        band: cfg.band,
        spread_true: stat(|b| b.true_return).0,
        spread_with_mi,
        spread_without_mi,
        slope_with_mi,
        slope_without_mi,
        bins,
        all,
    };
    std::fs::create_dir_all(&cfg.out)?;
    crate::write_json(&cfg.out.join("dynamics_check.json"), &report)?;
    plot(&report, &cfg.out.join("dynamics_check.png"))?;
    Ok(report)
}

/// (max − min) / mean.
fn spread(ys: &[f64]) -> f64 {
    let (lo, hi) = crate::transfer::range(ys.iter().copied());
    let m = ys.iter().sum::<f64>() / ys.len() as f64;
    (hi - lo) / m.abs()
}

/// Least-squares slope of `ys` over `xs`, divided by the mean of `ys`.
fn relative_slope(xs: &[f64], ys: &[f64]) -> f64 {
    let n = xs.len() as f64;
    let (mx, my) = (xs.iter().sum::<f64>() / n, ys.iter().sum::<f64>() / n);
    let sxy: f64 = xs.iter().zip(ys).map(|(x, y)| (x - mx) * (y - my)).sum();
    let sxx: f64 = xs.iter().map(|x| (x - mx).powi(2)).sum();
    sxy / sxx / my.abs()
}

fn plot(r: &Report, path: &Path) -> Result<()> {
    let rel = |f: fn(&Bin) -> f64| -> Vec<(f64, f64)> {
        let m = r.bins.iter().map(f).sum::<f64>() / r.bins.len() as f64;
        r.bins
            .iter()
            .map(|b| (b.gravity as f64, f(b) / m))
            .collect()
    };
    lines(
        path,
        &format!(
            "{}: episodes of true return {:.0} ± {:.0} %, returns / their mean over gravity",
            r.task,
            r.target,
            r.band * 100.0
        ),
        "gravity scale",
        "return relative to its mean",
        &[
            Series {
                label: "true return",
                points: rel(|b| b.true_return),
            },
            Series {
                label: "DARL reward, with MI loss",
                points: rel(|b| b.with_mi.0),
            },
            Series {
                label: "DARL reward, eta = 0",
                points: rel(|b| b.without_mi.0),
            },
        ],
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spread_and_slope_of_known_lines() {
        assert!((spread(&[1.0, 2.0, 3.0]) - 1.0).abs() < 1e-12);
        // y = 2 + x over x = -1, 0, 1: slope 1, mean 2.
        assert!((relative_slope(&[-1.0, 0.0, 1.0], &[1.0, 2.0, 3.0]) - 0.5).abs() < 1e-12);
        assert_eq!(relative_slope(&[-1.0, 0.0, 1.0], &[5.0, 5.0, 5.0]), 0.0);
    }
}
