//! A comparison's summary: the per-run JSON there is, aggregated per method into
//! `summary.json`, `summary.md` and the return curves.

use super::{
    Budget, CompareConfig, CompareRun, CompareScale, MethodBudget, TRANSFERRED, TransferredPolicy,
    read,
};
use crate::plot::{Series, lines};
use crate::transfer::{mean_se, normalized};
use anyhow::Result;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// One method's line of the summary.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct MethodSummary {
    /// Mean reward consistency over seeds (None for the transferred policy).
    pub rc_mean: Option<f64>,
    /// Its standard error (None from one seed).
    pub rc_se: Option<f64>,
    /// Mean over seeds of the final policy's true return in the 20 transfer envs.
    pub return_mean: f64,
    /// Its standard error (None from one seed).
    pub return_se: Option<f64>,
    /// `return_mean` mapped so that the best method of this comparison is 1 and the
    /// worst 0 (the paper's Fig. 5 normalization).
    pub normalized_return: f64,
    /// Seeds behind the numbers.
    pub seeds: Vec<u64>,
    /// The budget its runs had (None for runs made before budgets were recorded:
    /// those were all `equal-steps`).
    pub budget: Option<MethodBudget>,
}

/// `summary.json`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Summary {
    /// Robot task (robot and variant, e.g. `hopper`).
    pub task: String,
    /// Perturbation.
    pub perturb: String,
    /// Size.
    pub scale: CompareScale,
    /// Learning budget rule (each method's numbers are in its `budget`).
    pub budget: Budget,
    /// PPO rounds `B` of each transfer run.
    pub transfer_rounds: u32,
    /// Env steps of each transfer run.
    pub transfer_env_steps: u64,
    /// Methods (learned rewards, `oracle`, `transferred_policy`).
    pub methods: BTreeMap<String, MethodSummary>,
    /// The command that made it.
    pub command: String,
}

impl Summary {
    /// The summary of a comparison with no runs yet.
    pub fn empty(cfg: &CompareConfig) -> Self {
        Summary {
            task: cfg.task.name().into(),
            perturb: cfg.perturb.clone(),
            scale: cfg.scale,
            budget: cfg.budget,
            transfer_rounds: cfg.transfer_rounds,
            transfer_env_steps: cfg.transfer_rounds as u64 * cfg.scale.samples_per_round() as u64,
            methods: BTreeMap::new(),
            command: cfg.command.clone(),
        }
    }
}

/// Aggregates the per-run JSON there is into `summary.json`, `summary.md` and curves.
pub fn write_summary(cfg: &CompareConfig, methods: &[String]) -> Result<Summary> {
    // (method, RC mean and se, return mean and se, seeds, budget)
    type Row = (
        String,
        Option<(f64, f64)>,
        (f64, f64),
        Vec<u64>,
        Option<MethodBudget>,
    );
    let mut rows: Vec<Row> = Vec::new();
    let mut curves_true = Vec::new();
    let mut curves_learned = Vec::new();
    for m in methods {
        let (mut rcs, mut rets, mut seeds) = (Vec::new(), Vec::new(), Vec::new());
        let mut budget = None;
        let (mut ct, mut cl) = (Vec::new(), Vec::new());
        for seed in 0..cfg.seeds {
            let p = cfg.run_json(m, seed);
            if !p.exists() {
                continue;
            }
            seeds.push(seed);
            if m == TRANSFERRED {
                let t: TransferredPolicy = read(&p)?;
                rets.push(t.final_return);
                budget = budget.or(t.budget);
                continue;
            }
            let run: CompareRun = read(&p)?;
            budget = budget.or(run.budget);
            let r = run.report;
            rets.push(r.final_return);
            rcs.extend(r.rc);
            let x: Vec<f64> = r.windows.iter().map(|w| w.env_steps as f64).collect();
            let jt: Vec<f64> = r.windows.iter().map(|w| w.true_return).collect();
            let jl: Vec<f64> = r.windows.iter().map(|w| w.learned_return).collect();
            ct.push(x.iter().copied().zip(jt).collect::<Vec<_>>());
            cl.push(x.iter().copied().zip(normalized(&jl)).collect::<Vec<_>>());
        }
        if seeds.is_empty() {
            continue;
        }
        let rc = (!rcs.is_empty()).then(|| mean_se(&rcs));
        rows.push((m.clone(), rc, mean_se(&rets), seeds, budget));
        if !ct.is_empty() {
            curves_true.push((m.clone(), mean_curve(&ct)));
            curves_learned.push((m.clone(), mean_curve(&cl)));
        }
    }
    let scale = crate::transfer::BestWorst::of(rows.iter().map(|r| r.2.0));
    let methods_out: BTreeMap<String, MethodSummary> = rows
        .iter()
        .map(|(m, rc, ret, seeds, budget)| {
            (
                m.clone(),
                MethodSummary {
                    rc_mean: rc.map(|r| r.0),
                    rc_se: rc.map(|r| r.1).filter(|v| v.is_finite()),
                    return_mean: ret.0,
                    return_se: Some(ret.1).filter(|v| v.is_finite()),
                    normalized_return: scale.value(ret.0),
                    seeds: seeds.clone(),
                    budget: *budget,
                },
            )
        })
        .collect();
    let s = cfg.scale;
    let summary = Summary {
        task: cfg.task.name().into(),
        perturb: cfg.perturb.clone(),
        scale: s,
        budget: cfg.budget,
        transfer_rounds: cfg.transfer_rounds,
        transfer_env_steps: cfg.transfer_rounds as u64 * s.samples_per_round() as u64,
        methods: methods_out,
        command: cfg.command.clone(),
    };
    crate::write_json(&cfg.out.join("summary.json"), &summary)?;
    std::fs::write(cfg.out.join("summary.md"), markdown(&summary, methods))?;
    let title = |what: &str| format!("{} {}: {what}, mean over seeds", cfg.task, cfg.perturb);
    let series = |c: &[(String, Vec<(f64, f64)>)]| -> Vec<(String, Vec<(f64, f64)>)> {
        c.iter().filter(|(_, p)| !p.is_empty()).cloned().collect()
    };
    for (file, what, ylab, c) in [
        (
            "true_return.png",
            "true return of fresh PPO policies",
            "true return J^r",
            series(&curves_true),
        ),
        (
            "learned_return.png",
            "learned-reward return",
            "J^r_hat normalized per run",
            series(&curves_learned),
        ),
    ] {
        if c.is_empty() {
            continue;
        }
        let sr: Vec<Series> = c
            .iter()
            .map(|(m, p)| Series {
                label: m,
                points: p.clone(),
            })
            .collect();
        lines(&cfg.out.join(file), &title(what), "env steps", ylab, &sr)?;
    }
    Ok(summary)
}

/// The mean of several curves at 40 points over their common x range (linear
/// interpolation; each curve's x increases).
fn mean_curve(curves: &[Vec<(f64, f64)>]) -> Vec<(f64, f64)> {
    let lo = curves
        .iter()
        .filter_map(|c| c.first().map(|p| p.0))
        .fold(f64::NEG_INFINITY, f64::max);
    let hi = curves
        .iter()
        .filter_map(|c| c.last().map(|p| p.0))
        .fold(f64::INFINITY, f64::min);
    // Non-empty curves have finite ends, so `hi < lo` is the only disjoint case.
    if curves.iter().any(|c| c.is_empty()) || hi < lo {
        return Vec::new();
    }
    let at = |c: &[(f64, f64)], x: f64| -> f64 {
        let i = c.partition_point(|p| p.0 < x);
        if i == 0 {
            return c[0].1;
        }
        if i >= c.len() {
            return c[c.len() - 1].1;
        }
        let (a, b) = (c[i - 1], c[i]);
        a.1 + (b.1 - a.1) * (x - a.0) / (b.0 - a.0)
    };
    let n = 40;
    (0..n)
        .map(|k| {
            let x = if n > 1 {
                lo + (hi - lo) * k as f64 / (n - 1) as f64
            } else {
                lo
            };
            let y = curves.iter().map(|c| at(c, x)).sum::<f64>() / curves.len() as f64;
            (x, y)
        })
        .collect()
}

fn markdown(s: &Summary, order: &[String]) -> String {
    // Under the paper's budget the scale sets nothing but tiny test runs' sizes.
    let scale = serde_json::to_string(&s.scale).unwrap_or_default();
    let setting = match (s.budget, s.scale) {
        (Budget::Paper, CompareScale::Small | CompareScale::Paper) => {
            format!("budget {}", s.budget)
        }
        _ => format!("{} scale, budget {}", scale.trim_matches('"'), s.budget),
    };
    let mut t = format!(
        "# {} with {} transfer ({setting})\n\nFresh PPO {} rounds ({} env steps) in the 20-env transfer task. \
RC: reward consistency (Eq. 12) ± standard error over seeds; return: the final policy's deterministic true return in the 20 envs ± standard error; \
normalized: best method 1, worst 0; learning: iterations of Algorithm 2 / env steps of reward learning / ensemble members.\n\n\
| method | RC | return | normalized | seeds | learning |\n|---|---|---|---|---|---|\n",
        s.task, s.perturb, s.transfer_rounds, s.transfer_env_steps
    );
    for m in order {
        let Some(r) = s.methods.get(m) else { continue };
        let pm = |se: Option<f64>, digits: usize| {
            se.map_or(String::new(), |s| format!(" ± {s:.digits$}"))
        };
        let rc = match r.rc_mean {
            Some(a) => format!("{a:.3}{}", pm(r.rc_se, 3)),
            None => "–".into(),
        };
        let learning = match r.budget {
            Some(b) if b.iterations > 0 => format!(
                "{} / {} / {}",
                b.iterations,
                b.env_steps,
                b.members.map_or("?".into(), |m| m.to_string())
            ),
            Some(_) => "–".into(),
            None => "(not recorded: equal-steps)".into(),
        };
        t += &format!(
            "| {m} | {rc} | {:.1}{} | {:.2} | {} | {learning} |\n",
            r.return_mean,
            pm(r.return_se, 1),
            r.normalized_return,
            r.seeds.len()
        );
    }
    t += &format!("\nCommand: `{}`\n", s.command);
    t
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mean_curve_interpolates_over_the_common_range() {
        let a = vec![(0.0, 0.0), (10.0, 10.0)];
        let b = vec![(2.0, 4.0), (12.0, 4.0)];
        let m = mean_curve(&[a, b]);
        assert_eq!(m.len(), 40);
        assert_eq!(m[0], (2.0, 3.0));
        assert_eq!(m[39], (10.0, 7.0));
        assert!(mean_curve(&[vec![(5.0, 1.0)], vec![(0.0, 1.0), (1.0, 1.0)]]).is_empty());
    }
}
