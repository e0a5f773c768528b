//! The scale check: RC and final return at a comparison's `B` beside its baseline's,
//! per robot, method and seed.

use crate::campaign::{Campaign, Comparison};
use crate::compare::{CompareConfig, CompareRun, TRANSFERRED};
use crate::consistency::{Window, reward_consistency};
use crate::plot::{Curve, CurvePanel, curve_grid};
use anyhow::Result;
use serde::Serialize;
use std::collections::BTreeSet;
use std::path::Path;

/// `(env steps, mean true return)` per RC window of a run.
type TrainingCurve = Vec<(f64, f64)>;

/// Windows averaged into each point of the picture's curves.
const SMOOTH_WINDOWS: usize = 10;

/// This comparison's `B` against its baseline's, per run.
#[derive(Debug, Clone, Serialize)]
pub struct ScaleCheck {
    /// Comparison name.
    pub comparison: String,
    /// The baseline comparison.
    pub baseline: String,
    /// `B` of the baseline and of this comparison.
    pub transfer_rounds: (u32, u32),
    /// Samples per PPO round.
    pub samples_per_round: usize,
    /// One per robot, setting, method and seed with both runs there.
    pub rows: Vec<ScaleRow>,
    /// The command that wrote the report.
    pub command: String,
}

/// One method and seed at both `B`.
#[derive(Debug, Clone, Serialize)]
pub struct ScaleRow {
    /// Robot task.
    pub task: String,
    /// Setting.
    pub perturb: String,
    /// Method.
    pub method: String,
    /// Seed.
    pub seed: u64,
    /// RC at the baseline's `B` and at this one's.
    pub rc: (Option<f64>, Option<f64>),
    /// RC of the rounds the longer run adds: Eq. 12 over its windows from the one where
    /// the shorter run ends (so RC at the longer `B` mixes the shorter's RC and this, by
    /// their window pairs). None with fewer than two such windows.
    pub rc_beyond: Option<f64>,
    /// Final true return at both.
    pub final_return: (f64, f64),
    /// Whether both runs were made on one reward: their digests are equal (the
    /// oracle's true reward is one), or None where a run did not record it.
    pub same_reward: Option<bool>,
    /// How many RC windows each run has (the baseline's, this one's).
    pub windows: (usize, usize),
    /// Whether the longer run began as the shorter one: the shorter's RC windows are the
    /// longer's first ones, value for value. A run's PPO does not depend on its `B`, so
    /// one seed on one reward gives one trajectory, cut at either length; this also pairs
    /// runs made before rewards' digests were recorded. None where a run has no window.
    pub same_start: Option<bool>,
    /// The training curves at both `B`: `(env steps, mean true return)` per RC window
    /// (the picture's; the runs' files have them).
    #[serde(skip)]
    pub curves: (TrainingCurve, TrainingCurve),
}

impl ScaleRow {
    /// The RC windows of the shorter of runs `a` and `b`, then the longer's.
    fn short_long<'r>(a: &'r CompareRun, b: &'r CompareRun) -> (&'r [Window], &'r [Window]) {
        let (a, b) = (&a.report.windows, &b.report.windows);
        if a.len() <= b.len() { (a, b) } else { (b, a) }
    }

    /// Eq. 12 over the windows of the longer of runs `a` and `b` from the last window
    /// of the shorter on.
    fn rc_beyond(a: &CompareRun, b: &CompareRun) -> Option<f64> {
        let (short, long) = Self::short_long(a, b);
        reward_consistency(&long[short.len().saturating_sub(1)..])
    }

    /// Whether the shorter of runs `a` and `b` is the start of the longer (None if
    /// either has no window).
    fn same_start(a: &CompareRun, b: &CompareRun) -> Option<bool> {
        let (short, long) = Self::short_long(a, b);
        (!short.is_empty()).then(|| long.starts_with(short))
    }

    /// The check of `same_reward` of runs `a` (baseline) and `b`.
    fn same(method: &str, a: &CompareRun, b: &CompareRun) -> Option<bool> {
        if method == crate::compare::ORACLE {
            return Some(true);
        }
        match (&a.report.reward_digest, &b.report.reward_digest) {
            (Some(x), Some(y)) => Some(x == y),
            _ => None,
        }
    }
}

pub(super) fn scale(campaign: &Campaign, c: &Comparison, command: &str) -> Result<ScaleCheck> {
    let base_name = c.baseline.clone().unwrap_or_default();
    let base = campaign.comparison(&base_name)?;
    let mut rows = Vec::new();
    for &task in &c.tasks {
        for p in &c.perturbs {
            let at = |cmp: &Comparison| campaign.compare_config(cmp, task, p, c.seeds, command);
            let (lo, hi) = (at(base), at(c));
            for m in hi.methods().iter().filter(|m| m.as_str() != TRANSFERRED) {
                for seed in 0..c.seeds {
                    let (Some(a), Some(b)) = (read_run(&lo, m, seed)?, read_run(&hi, m, seed)?)
                    else {
                        continue;
                    };
                    rows.push(ScaleRow {
                        task: task.name().into(),
                        perturb: p.clone(),
                        method: m.clone(),
                        seed,
                        rc: (a.report.rc, b.report.rc),
                        rc_beyond: ScaleRow::rc_beyond(&a, &b),
                        final_return: (a.report.final_return, b.report.final_return),
                        same_reward: ScaleRow::same(m, &a, &b),
                        windows: (a.report.windows.len(), b.report.windows.len()),
                        same_start: ScaleRow::same_start(&a, &b),
                        curves: (curve(&a), curve(&b)),
                    });
                }
            }
        }
    }
    Ok(ScaleCheck {
        comparison: c.name.clone(),
        baseline: base_name,
        transfer_rounds: (base.transfer_rounds, c.transfer_rounds),
        samples_per_round: campaign.scale.samples_per_round(),
        rows,
        command: command.to_string(),
    })
}

/// A run's true return per RC window against env steps.
fn curve(r: &CompareRun) -> TrainingCurve {
    let windows = r.report.windows.iter();
    windows
        .map(|w| (w.env_steps as f64, w.true_return))
        .collect()
}

/// The index of the first item of `v` that `is` picks, pushing `new()` if none does.
fn find_or_push<T>(v: &mut Vec<T>, is: impl Fn(&T) -> bool, new: impl FnOnce() -> T) -> usize {
    v.iter().position(is).unwrap_or_else(|| {
        v.push(new());
        v.len() - 1
    })
}

/// The trailing mean of each point's `k` last values (fewer at the start), at its x.
fn smoothed(points: &[(f64, f64)], k: usize) -> Vec<(f64, f64)> {
    (0..points.len())
        .map(|i| {
            let last = &points[(i + 1).saturating_sub(k.max(1))..=i];
            let y = last.iter().map(|p| p.1).sum::<f64>() / last.len() as f64;
            (points[i].0, y)
        })
        .collect()
}

fn read_run(cfg: &CompareConfig, method: &str, seed: u64) -> Result<Option<CompareRun>> {
    let p = cfg.run_json(method, seed);
    if !p.exists() {
        return Ok(None);
    }
    Ok(Some(crate::compare::read(&p)?))
}

impl ScaleCheck {
    /// Whether any pair of runs is there (else there is nothing to draw).
    pub(super) fn has_runs(&self) -> bool {
        !self.rows.is_empty()
    }

    /// One panel per robot and setting: each method's training curve (true return per
    /// window, smoothed) at this `B`, solid, over the baseline's, dashed.
    pub(super) fn draw(&self, path: &Path) -> Result<()> {
        let mut methods: Vec<String> = Vec::new();
        let mut panels: Vec<CurvePanel> = Vec::new();
        for r in &self.rows {
            let label = find_or_push(&mut methods, |m| *m == r.method, || r.method.clone());
            let title = format!("{} · {}", r.task, r.perturb);
            let i = find_or_push(
                &mut panels,
                |p| p.title == title,
                || CurvePanel {
                    title: title.clone(),
                    curves: Vec::new(),
                },
            );
            let panel = &mut panels[i];
            for (points, dashed) in [(&r.curves.1, false), (&r.curves.0, true)] {
                panel.curves.push(Curve {
                    label,
                    points: smoothed(points, SMOOTH_WINDOWS),
                    dashed,
                });
            }
        }
        let (a, b) = self.transfer_rounds;
        let seeds = self
            .rows
            .iter()
            .map(|r| r.seed)
            .collect::<BTreeSet<_>>()
            .len();
        // A method's seeds share its colour: with more than one, the title says so.
        let per_seed = if seeds > 1 {
            format!(", {seeds} seeds: a line each")
        } else {
            String::new()
        };
        let labels = super::legend(&methods);
        curve_grid(
            path,
            &format!(
                "Fresh policies' true return in training (mean of {SMOOTH_WINDOWS} RC \
                 windows){per_seed}"
            ),
            &labels,
            (&format!("B = {b}"), &format!("B = {a}")),
            "env steps",
            &panels,
            panels.len().clamp(1, 2),
        )
    }

    pub(super) fn markdown(&self) -> String {
        let (a, b) = self.transfer_rounds;
        let n = self.samples_per_round;
        let mut t = format!(
            "# What a smaller B costs: B = {a} against B = {b}\n\n\
             Comparison `{}` against `{}`: fresh PPO policies for B = {a} and B = {b} rounds of \
             {n} samples on one learned reward per method and seed (the paper's B = 1,000 is 1e7 \
             env steps); \"same reward\" checks that both runs name its digest (`darl campaign \
             run --only <baseline>,<this> --redo-mixed` makes a pair again on one); \"same start\" checks \
             that the longer run began as the shorter one (its first RC windows are the \
             shorter's, value for value: one seed on one reward is one trajectory, cut at \
             either B); \"RC after {a}\" is Eq. 12 over the B = {b} run's windows from the \
             one where the B = {a} run ends: what the rounds after {a} agree on.\n\n\
             {}| task | method | seed | same reward | same start | RC at {a} | RC at {b} | RC after {a} | final return at {a} | at {b} |\n\
             |---|---|---|---|---|---|---|---|---|---|\n",
            self.comparison,
            self.baseline,
            if self.has_runs() {
                "![training curves at both B](scale.png)\n\n"
            } else {
                ""
            }
        );
        let f = |v: Option<f64>| v.map_or("–".into(), |v| format!("{v:.3}"));
        for r in &self.rows {
            t += &format!(
                "| {} {} | {} | {} | {} | {} | {} | {} | {} | {:.0} | {:.0} |\n",
                r.task,
                r.perturb,
                r.method,
                r.seed,
                match r.same_reward {
                    Some(true) => "yes",
                    Some(false) => "**no**",
                    None => "not recorded",
                },
                match r.same_start {
                    Some(true) => "yes",
                    Some(false) => "**no**",
                    None => "–",
                },
                f(r.rc.0),
                f(r.rc.1),
                f(r.rc_beyond),
                r.final_return.0,
                r.final_return.1
            );
        }
        t += &format!("\nReport: `{}`.\n", self.command);
        t
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_curve_point_is_the_mean_of_its_last_windows() {
        let p = [(1.0, 2.0), (2.0, 4.0), (3.0, 9.0), (4.0, 0.0)];
        assert_eq!(
            smoothed(&p, 2),
            [(1.0, 2.0), (2.0, 3.0), (3.0, 6.5), (4.0, 4.5)]
        );
        assert_eq!(smoothed(&p, 1), p);
        assert!(smoothed(&[], 5).is_empty());
    }

    #[test]
    fn a_pair_is_on_one_reward_only_when_both_digests_say_so() {
        // A committed run that records its reward's digest.
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../results/transfer/halfcheetah-none/runs/darl-s1.json"
        );
        let a: CompareRun = crate::compare::read(std::path::Path::new(path)).expect("run");
        assert!(a.report.reward_digest.is_some());
        let mut other = a.clone();
        other.report.reward_digest = Some("0badcafe".into());
        let mut unrecorded = a.clone();
        unrecorded.report.reward_digest = None;
        assert_eq!(ScaleRow::same("darl", &a, &a.clone()), Some(true));
        assert_eq!(ScaleRow::same("darl", &a, &other), Some(false));
        assert_eq!(ScaleRow::same("darl", &unrecorded, &a), None);
        // The oracle's reward is the true one at every B.
        assert_eq!(ScaleRow::same("oracle", &unrecorded, &other), Some(true));
        // A run cut short is the start of the whole one; a changed window is not.
        let mut short = a.clone();
        short.report.windows.truncate(a.report.windows.len() / 2);
        assert!(short.report.windows.len() > 1);
        assert_eq!(ScaleRow::same_start(&short, &a), Some(true));
        assert_eq!(ScaleRow::same_start(&a, &short), Some(true));
        let mut changed = short.clone();
        changed.report.windows[1].true_return += 1e-9;
        assert_eq!(ScaleRow::same_start(&changed, &a), Some(false));
        // The rounds the whole run adds: its windows from the short one's last on.
        let n = short.report.windows.len();
        let beyond = reward_consistency(&a.report.windows[n - 1..]);
        assert!(beyond.is_some());
        assert_eq!(ScaleRow::rc_beyond(&short, &a), beyond);
        assert_eq!(ScaleRow::rc_beyond(&a, &short), beyond);
        assert_eq!(ScaleRow::rc_beyond(&a, &a.clone()), None, "nothing added");
        // By hand: the long run's last three windows move (+1, -1) in J^r and (-1, -1)
        // in J^r̂: one pair of two agrees.
        let w = |t: f64, l: f64| crate::consistency::Window {
            env_steps: 0,
            episodes: 1,
            steps: 1,
            true_return: t,
            learned_return: l,
        };
        let mut long = a.clone();
        long.report.windows = vec![w(0., 0.), w(1., 1.), w(2., 2.), w(3., 1.), w(2., 0.)];
        let mut head = long.clone();
        head.report.windows.truncate(3);
        assert_eq!(ScaleRow::rc_beyond(&head, &long), Some(0.5));
        short.report.windows.clear();
        assert_eq!(ScaleRow::same_start(&a, &short), None, "nothing to compare");
    }
}
