//! `darl ensemble members`: per-member diagnostics of a learned reward, at no env-step
//! cost. For each member: its anchors `D_expert_i`, `D_learner_i` (in the form's
//! space, and on both kinds of learner data) and their gap. On the batches a fresh
//! policy collected in some rounds of a transfer run (read back from its `run.mcap`):
//! how often each member's Eq. 10 output sits at the floor (Eq. 9 clipped at 0, so
//! the member gives `D^min` whatever the pair) or at `c`, and the spread of the reward.
//! A member at the floor on almost every pair tells the policy nothing.

use crate::plot::{Series, lines};
use crate::recorded::Batches;
use anyhow::{Context, Result};
use darl_reward::{Ensemble, EnsembleScratch, LearnerData, NormSpace, RewardForm};
use darl_sim::Task;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// What to diagnose.
#[derive(Debug, Clone)]
pub struct MembersConfig {
    /// The ensemble file.
    pub ensemble: PathBuf,
    /// A transfer run folder with `run.mcap` (its fresh policy's batches); none: the
    /// anchors only.
    pub run: Option<PathBuf>,
    /// PPO rounds of that run whose batches are evaluated (1 = the first).
    pub rounds: Vec<u64>,
    /// Rows read per round.
    pub rows: usize,
    /// Expert demonstrations to score as a reference (None: the task's shipped ones
    /// when they exist).
    pub demos: Option<PathBuf>,
    /// Where `members.json` and `members.png` go (default: beside the ensemble).
    pub out: Option<PathBuf>,
}

/// One member's constants.
#[derive(Debug, Clone, Serialize)]
pub struct MemberAnchors {
    /// Snapshot iteration.
    pub iteration: u32,
    /// `D_expert_i` in the form's space.
    pub expert: f32,
    /// `D_learner_i` in the form's space, on the form's learner data.
    pub learner: f32,
    /// `expert − learner`.
    pub gap: f32,
    /// Mean probability on its own batch (the paper's `D_learner_i` as we read it).
    pub d_learner_batch: f32,
    /// Mean probability on a sample of the memory buffer `R` (None for ensembles
    /// learned before it was measured).
    pub d_learner_buffer: Option<f32>,
}

/// The members on one round's batch.
#[derive(Debug, Clone, Serialize)]
pub struct RoundDiagnosis {
    /// PPO round of the transfer run.
    pub round: u64,
    /// True reward per 1,000 steps of the round's whole batch.
    pub true_return_per_1000_steps: f64,
    /// The members on its pairs.
    #[serde(flatten)]
    pub on: Diagnosis,
}

/// The members on a set of pairs.
#[derive(Debug, Clone, Serialize)]
pub struct Diagnosis {
    /// Pairs evaluated.
    pub rows: usize,
    /// Mean and standard deviation of the served reward over them.
    pub reward_mean: f64,
    /// Its standard deviation.
    pub reward_std: f64,
    /// Share of all member outputs at the floor.
    pub floor_share: f64,
    /// Share of all member outputs at `c`.
    pub at_c_share: f64,
    /// Members at the floor on at least 90 % of the pairs.
    pub members_floor_90: usize,
    /// Per member, the share of pairs at the floor.
    pub floor_share_per_member: Vec<f64>,
}

/// `members.json`.
#[derive(Debug, Clone, Serialize)]
pub struct MembersReport {
    /// The ensemble file.
    pub ensemble: String,
    /// Its method.
    pub algo: String,
    /// Its reward form.
    pub form: String,
    /// `D^min`, `D^max` (Eq. 8) in the form's space.
    pub d_min: f32,
    /// See `d_min`.
    pub d_max: f32,
    /// The lowest Eq. 10 output (`D^min`, or its sigmoid in logit space).
    pub floor: Option<f32>,
    /// Clip threshold `c`.
    pub c: Option<f32>,
    /// Per member.
    pub members: Vec<MemberAnchors>,
    /// The transfer run whose batches were read.
    pub run: Option<String>,
    /// Per round read.
    pub rounds: Vec<RoundDiagnosis>,
    /// The same on the expert demonstrations, for reference.
    pub expert: Option<Diagnosis>,
}

/// An ensemble and the task it names, refused where its widths are not the task's
/// (the rows read for it are the task's width).
fn load_with_task(path: &Path) -> Result<(Ensemble, Task)> {
    let e = Ensemble::load(path).with_context(|| format!("reading {}", path.display()))?;
    let task: Task = e.task().parse().map_err(anyhow::Error::msg)?;
    anyhow::ensure!(
        (e.obs_dim(), e.act_dim()) == (task.obs_dim(), task.act_dim()),
        "{}: an ensemble of obs {} / act {}, but its task {task} has {} / {}",
        path.display(),
        e.obs_dim(),
        e.act_dim(),
        task.obs_dim(),
        task.act_dim()
    );
    Ok((e, task))
}

/// Runs it; writes `members.json` (and `members.png` with rounds) into the output folder.
pub fn run(cfg: &MembersConfig) -> Result<MembersReport> {
    let (e, task) = load_with_task(&cfg.ensemble)?;
    let pairs = e.anchor_pairs();
    let members = e
        .members()
        .iter()
        .zip(&pairs)
        .map(|(m, &(lo, hi))| MemberAnchors {
            iteration: m.iteration(),
            expert: hi,
            learner: lo,
            gap: hi - lo,
            d_learner_batch: m.d_learner(),
            d_learner_buffer: m
                .anchor_pair(NormSpace::Probability, LearnerData::Buffer)
                .map(|p| p.0),
        })
        .collect();
    let c = match e.form() {
        RewardForm::Normalized { c, .. } => Some(c),
        _ => None,
    };
    let mut rounds = Vec::new();
    if let Some(run) = &cfg.run {
        anyhow::ensure!(cfg.rounds.iter().all(|&r| r >= 1), "--rounds counts from 1");
        // The learner publishes the policy of round r as version r.
        let b = Batches::read(&run.join("run.mcap"), task, &cfg.rounds, cfg.rows)?;
        let (od, ad) = (e.obs_dim(), e.act_dim());
        for (i, r) in b.ranges.iter().enumerate() {
            rounds.push(RoundDiagnosis {
                round: cfg.rounds[i],
                true_return_per_1000_steps: b.true_return[i],
                on: diagnose(
                    &e,
                    &b.obs[r.start * od..r.end * od],
                    &b.act[r.start * ad..r.end * ad],
                    c,
                )?,
            });
        }
    }
    let demos = cfg
        .demos
        .clone()
        .or_else(|| Some(crate::demos::shipped(task)).filter(|p| p.exists()));
    let expert = match &demos {
        Some(p) => {
            let d = darl_learner::expert::Demos::load(p)
                .with_context(|| format!("loading demos {}", p.display()))?;
            anyhow::ensure!(
                d.task == e.task(),
                "{} holds demos of {}, the ensemble is for {}",
                p.display(),
                d.task,
                e.task()
            );
            // Evenly spaced rows, as many as a round's.
            let n = d.acts.len() / d.act_dim;
            let stride = (n / cfg.rows.max(1)).max(1);
            let (mut obs, mut act) = (Vec::new(), Vec::new());
            for k in (0..n).step_by(stride).take(cfg.rows) {
                obs.extend_from_slice(&d.obs[k * d.obs_dim..(k + 1) * d.obs_dim]);
                act.extend_from_slice(&d.acts[k * d.act_dim..(k + 1) * d.act_dim]);
            }
            Some(diagnose(&e, &obs, &act, c)?)
        }
        None => None,
    };
    let report = MembersReport {
        ensemble: cfg.ensemble.display().to_string(),
        algo: e.algo().into(),
        form: e.form().to_string(),
        d_min: e.d_min(),
        d_max: e.d_max(),
        floor: e.floor(),
        c,
        members,
        run: cfg.run.as_ref().map(|p| p.display().to_string()),
        rounds,
        expert,
    };
    let out = match &cfg.out {
        Some(o) => o.clone(),
        None => cfg
            .ensemble
            .parent()
            .map_or_else(|| PathBuf::from("."), Path::to_path_buf),
    };
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    crate::write_json(&out.join("members.json"), &report)?;
    if !report.rounds.is_empty() || report.expert.is_some() {
        plot(&report, &out.join("members.png"))?;
    }
    Ok(report)
}

/// The members of `e` on raw pairs `obs` (`[n, obs_dim]`), `act` (`[n, act_dim]`).
fn diagnose(e: &Ensemble, obs: &[f32], act: &[f32], c: Option<f32>) -> Result<Diagnosis> {
    let m = e.len();
    let n = act.len() / e.act_dim();
    anyhow::ensure!(n > 0, "no pairs to diagnose the members on");
    let mut reward = vec![0.0f32; n];
    let mut per = vec![0.0f32; n * m];
    e.evaluate(
        obs,
        act,
        &mut reward,
        Some(&mut per),
        &mut EnsembleScratch::default(),
    )?;
    let (mean, std) = mean_std(&reward);
    let floor = e.floor();
    let at = |v: f32, target: Option<f32>| target.is_some_and(|t| (v - t).abs() <= 1e-6);
    let mut per_member = vec![0usize; m];
    let (mut at_floor, mut at_c) = (0usize, 0usize);
    for row in per.chunks_exact(m) {
        for (j, &v) in row.iter().enumerate() {
            if at(v, floor) {
                per_member[j] += 1;
                at_floor += 1;
            } else if at(v, c) {
                at_c += 1;
            }
        }
    }
    let share: Vec<f64> = per_member
        .iter()
        .map(|&k| k as f64 / n.max(1) as f64)
        .collect();
    let total = (n * m).max(1) as f64;
    Ok(Diagnosis {
        rows: n,
        reward_mean: mean,
        reward_std: std,
        floor_share: at_floor as f64 / total,
        at_c_share: at_c as f64 / total,
        members_floor_90: share.iter().filter(|&&s| s >= 0.9).count(),
        floor_share_per_member: share,
    })
}

/// `darl ensemble score`: the reward of every pair read from a run's recorded rounds,
/// as CSV (`round, reward, obs_0.., act_0..`), for analyses outside (e.g. the reward
/// against one observation feature). Returns the rows written.
pub fn score_csv(
    ensemble: &Path,
    run: &Path,
    rounds: &[u64],
    rows: usize,
    out: &Path,
) -> Result<usize> {
    use std::io::Write;
    let (e, task) = load_with_task(ensemble)?;
    let b = Batches::read(&run.join("run.mcap"), task, rounds, rows)?;
    let (od, ad) = (e.obs_dim(), e.act_dim());
    let n = b.act.len() / ad;
    let mut reward = vec![0.0f32; n];
    e.rewards(&b.obs, &b.act, &mut reward)?;
    let file = std::fs::File::create(out).with_context(|| format!("creating {}", out.display()))?;
    let mut w = std::io::BufWriter::new(file);
    let head: Vec<String> = ["round".to_string(), "reward".to_string()]
        .into_iter()
        .chain((0..od).map(|i| format!("obs_{i}")))
        .chain((0..ad).map(|i| format!("act_{i}")))
        .collect();
    writeln!(w, "{}", head.join(","))?;
    for (k, r) in b.ranges.iter().enumerate() {
        for i in r.clone() {
            let mut line = format!("{},{}", rounds[k], reward[i]);
            for x in b.obs[i * od..(i + 1) * od]
                .iter()
                .chain(&b.act[i * ad..(i + 1) * ad])
            {
                line.push(',');
                line.push_str(&x.to_string());
            }
            writeln!(w, "{line}")?;
        }
    }
    w.flush()
        .with_context(|| format!("writing {}", out.display()))?;
    Ok(n)
}

/// `darl ensemble by-feature`: several rewards on the same recorded pairs, each
/// pair's reward averaged per bin of one observation feature (e.g. HalfCheetah's
/// forward velocity, feature 8): does a learned reward order what the true one
/// orders? Writes `<out>.json` and `<out>.png`.
#[derive(Debug, Clone)]
pub struct ByFeatureConfig {
    /// The rewards, with their labels.
    pub ensembles: Vec<(String, PathBuf)>,
    /// Run folders with the rounds to read from each (`run.mcap` inside).
    pub data: Vec<(PathBuf, Vec<u64>)>,
    /// Pairs read per round.
    pub rows: usize,
    /// The observation feature.
    pub feature: usize,
    /// Its name on the plot (default `observation <feature>`).
    pub feature_name: Option<String>,
    /// Bin width in the feature's raw units.
    pub bin_width: f64,
    /// Fewest pairs a bin needs to be shown.
    pub min_pairs: usize,
    /// Output path without extension.
    pub out: PathBuf,
}

/// One reward's mean per bin.
#[derive(Debug, Clone, Serialize)]
pub struct FeatureCurve {
    /// Its label.
    pub label: String,
    /// `(bin centre, mean reward, pairs)`.
    pub bins: Vec<(f64, f64, usize)>,
}

/// Runs it.
pub fn by_feature(cfg: &ByFeatureConfig) -> Result<Vec<FeatureCurve>> {
    anyhow::ensure!(!cfg.ensembles.is_empty(), "name at least one ensemble");
    anyhow::ensure!(cfg.bin_width > 0.0, "--bin-width must be positive");
    let (first, task) = load_with_task(&cfg.ensembles[0].1)?;
    let (od, ad) = (task.obs_dim(), task.act_dim());
    // All of them, each read once, before the pairs: a wrong file fails at once.
    let mut ensembles = vec![(cfg.ensembles[0].0.clone(), first)];
    for (label, path) in &cfg.ensembles[1..] {
        let e = Ensemble::load_for(path, task.name(), od, ad)
            .with_context(|| format!("reading {}", path.display()))?;
        ensembles.push((label.clone(), e));
    }
    anyhow::ensure!(cfg.feature < od, "{task} has {od} observation features");
    let (mut obs, mut act) = (Vec::new(), Vec::new());
    for (run, rounds) in &cfg.data {
        let b = Batches::read(&run.join("run.mcap"), task, rounds, cfg.rows)?;
        obs.extend(b.obs);
        act.extend(b.act);
    }
    let n = act.len() / ad;
    let bin = |i: usize| (obs[i * od + cfg.feature] as f64 / cfg.bin_width).round() as i64;
    let mut curves = Vec::new();
    for (label, e) in &ensembles {
        let mut r = vec![0.0f32; n];
        e.rewards(&obs, &act, &mut r)?;
        let mut sums: std::collections::BTreeMap<i64, (f64, usize)> = Default::default();
        for (i, &v) in r.iter().enumerate() {
            let s = sums.entry(bin(i)).or_default();
            s.0 += v as f64;
            s.1 += 1;
        }
        curves.push(FeatureCurve {
            label: label.clone(),
            bins: sums
                .into_iter()
                .filter(|(_, (_, k))| *k >= cfg.min_pairs)
                .map(|(b, (s, k))| (b as f64 * cfg.bin_width, s / k as f64, k))
                .collect(),
        });
    }
    crate::write_json(&cfg.out.with_extension("json"), &curves)?;
    let series: Vec<Series> = curves
        .iter()
        .map(|c| Series {
            label: &c.label,
            points: c.bins.iter().map(|b| (b.0, b.1)).collect(),
        })
        .collect();
    let name = cfg
        .feature_name
        .clone()
        .unwrap_or_else(|| format!("observation {}", cfg.feature));
    lines(
        &cfg.out.with_extension("png"),
        &format!("{task}: learned reward per step against {name}"),
        &format!("{name} (bins of {})", cfg.bin_width),
        "mean learned reward per step",
        &series,
    )?;
    Ok(curves)
}

fn mean_std(xs: &[f32]) -> (f64, f64) {
    let n = xs.len().max(1) as f64;
    let m = xs.iter().map(|&x| x as f64).sum::<f64>() / n;
    let v = xs.iter().map(|&x| (x as f64 - m).powi(2)).sum::<f64>() / n;
    (m, v.sqrt())
}

fn plot(r: &MembersReport, path: &Path) -> Result<()> {
    let labels: Vec<String> = r
        .rounds
        .iter()
        .map(|d| format!("round {} (floor share {:.2})", d.round, d.on.floor_share))
        .chain(
            r.expert
                .iter()
                .map(|d| format!("expert demos (floor share {:.2})", d.floor_share)),
        )
        .collect();
    let series: Vec<Series> = r
        .rounds
        .iter()
        .map(|d| &d.on)
        .chain(r.expert.iter())
        .zip(&labels)
        .map(|(d, l)| Series {
            label: l,
            points: d
                .floor_share_per_member
                .iter()
                .enumerate()
                .map(|(j, &s)| (j as f64, s))
                .collect(),
        })
        .collect();
    lines(
        path,
        &format!(
            "{}: share of a fresh policy's pairs at each member's floor",
            r.algo
        ),
        "member (snapshot order)",
        "share of pairs at the floor D^min",
        &series,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mean_std_of_a_known_sample() {
        let (m, s) = mean_std(&[1.0, 3.0]);
        assert_eq!((m, s), (2.0, 1.0));
    }
}
