//! The RC table (the paper's Table 1): reward consistency per robot and method, the
//! paper's value beside, the learning runs' own returns, and the table's claims.

use super::{Cell, Claim, commits, footer, seeds_note, summary};
use crate::campaign::paper;
use crate::campaign::{Campaign, Comparison};
use crate::compare::CompareConfig;
use crate::plot::{BarPanel, bar_grid};
use anyhow::Result;
use serde::Serialize;
use std::collections::BTreeSet;
use std::path::Path;

/// The RC table of a comparison (the paper's Table 1).
#[derive(Debug, Clone, Serialize)]
pub struct RcTable {
    /// Comparison name.
    pub comparison: String,
    /// Transfer setting (the paper's: gravity).
    pub perturbs: Vec<String>,
    /// PPO rounds `B` of each fresh policy.
    pub transfer_rounds: u32,
    /// Samples per PPO round.
    pub samples_per_round: usize,
    /// Seeds asked for.
    pub seeds: u64,
    /// Methods, in column order.
    pub methods: Vec<String>,
    /// One row per robot and setting.
    pub rows: Vec<RcRow>,
    /// The table's claims, checked on the rows.
    pub claims: Vec<Claim>,
    /// The reward-learning runs behind the rewards: their own final policy's return.
    pub learning: Vec<LearnRow>,
    /// Commits of the binaries that made the runs.
    pub commits: Vec<String>,
    /// The command that wrote the report.
    pub command: String,
}

/// The reward-learning runs of one robot.
#[derive(Debug, Clone, Serialize)]
pub struct LearnRow {
    /// Robot task.
    pub task: String,
    /// The shipped expert's deterministic return (`data/experts/<task>/eval.json`).
    pub expert_return: Option<f64>,
    /// Per method, in column order: the learning run's final policy, deterministic
    /// true return in the original robot (5 episodes), over the seeds learned so far.
    pub eval_return: Vec<Option<Cell>>,
}

/// One robot and setting of the RC table.
#[derive(Debug, Clone, Serialize)]
pub struct RcRow {
    /// Robot task.
    pub task: String,
    /// Setting.
    pub perturb: String,
    /// Per method, in column order.
    pub cells: Vec<RcCell>,
}

/// One method's RC on one robot.
#[derive(Debug, Clone, Serialize)]
pub struct RcCell {
    /// Ours (None: no run yet).
    pub ours: Option<Cell>,
    /// The paper's `(RC, standard error)`.
    pub paper: Option<(f64, f64)>,
}

pub(super) fn rc_table(campaign: &Campaign, c: &Comparison, command: &str) -> Result<RcTable> {
    let methods: Vec<String> = c.algos.iter().map(|a| a.name().to_string()).collect();
    let mut rows = Vec::new();
    let mut commit_set = BTreeSet::new();
    for &task in &c.tasks {
        for p in &c.perturbs {
            let cfg = campaign.compare_config(c, task, p, c.seeds, command);
            let s = summary(&cfg)?;
            commits(&cfg, &mut commit_set)?;
            let paper_row = p == "gravity";
            rows.push(RcRow {
                task: task.name().into(),
                perturb: p.clone(),
                cells: methods
                    .iter()
                    .map(|m| RcCell {
                        ours: s.methods.get(m).and_then(Cell::rc),
                        paper: paper_row
                            .then(|| paper::table1_rc(task.name(), m))
                            .flatten(),
                    })
                    .collect(),
            });
        }
    }
    let claims = rc_claims(&methods, &rows, c.seeds);
    let mut learning = Vec::new();
    for &task in &c.tasks {
        let Some(p) = c.perturbs.first() else { break };
        let cfg = campaign.compare_config(c, task, p, c.seeds, command);
        learning.push(learn_row(&cfg, &mut commit_set)?);
    }
    Ok(RcTable {
        comparison: c.name.clone(),
        perturbs: c.perturbs.clone(),
        transfer_rounds: c.transfer_rounds,
        samples_per_round: campaign.scale.samples_per_round(),
        seeds: c.seeds,
        methods,
        rows,
        claims,
        learning,
        commits: commit_set.into_iter().collect(),
        command: command.to_string(),
    })
}

/// The learning runs of `cfg`'s methods: the records of the rewards its transfer
/// runs used (`compare::learn_record_of`; a reward relearned since, on another CPU,
/// is another reward and does not stand in for the one a run used).
fn learn_row(cfg: &CompareConfig, commit_set: &mut BTreeSet<String>) -> Result<LearnRow> {
    let expert = crate::demos::shipped(cfg.task)
        .with_file_name("eval.json")
        .to_path_buf();
    let expert_return = std::fs::read_to_string(&expert)
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .and_then(|v| v["mean_return"].as_f64());
    let mut eval_return = Vec::new();
    for &algo in &cfg.algos {
        let mut rets = Vec::new();
        for seed in 0..cfg.seeds {
            let run_file = cfg.run_json(algo.name(), seed);
            let run: Option<serde_json::Value> = run_file
                .exists()
                .then(|| crate::compare::read(&run_file))
                .transpose()?;
            let Some(v) = crate::compare::learn_record_of(cfg, algo, seed, run.as_ref())? else {
                continue;
            };
            if let Some(r) = v["eval_true_return"].as_f64() {
                rets.push(r);
            }
            commit_set.insert(v["commit"].as_str().unwrap_or("unrecorded").to_string());
        }
        eval_return.push((!rets.is_empty()).then(|| {
            let (mean, se) = crate::transfer::mean_se(&rets);
            Cell {
                mean,
                se: Some(se).filter(|s| s.is_finite()),
                seeds: rets.len(),
            }
        }));
    }
    Ok(LearnRow {
        task: cfg.task.name().into(),
        expert_return,
        eval_return,
    })
}

/// `(mean of the others' best, its name)` among `cells` but for index `skip`.
fn best_other<'a>(
    names: &'a [String],
    values: &[Option<f64>],
    skip: usize,
) -> Option<(&'a str, f64)> {
    names
        .iter()
        .zip(values)
        .enumerate()
        .filter(|(i, _)| *i != skip)
        .filter_map(|(_, (m, v))| Some((m.as_str(), (*v)?)))
        .max_by(|a, b| a.1.total_cmp(&b.1))
}

fn rc_claims(methods: &[String], rows: &[RcRow], seeds: u64) -> Vec<Claim> {
    let Some(d) = methods.iter().position(|m| m == "darl") else {
        return Vec::new();
    };
    let (mut at_least, mut best) = ((0, 0, Vec::new()), (0, 0, Vec::new()));
    let (mut paper_at_least, mut paper_best, mut paper_rows) = (0, 0, 0);
    let mut incomplete = Vec::new();
    for r in rows {
        // The paper's count over the robots of the table.
        let theirs: Vec<Option<f64>> = r.cells.iter().map(|c| c.paper.map(|p| p.0)).collect();
        if let Some(pd) = theirs[d] {
            paper_rows += 1;
            paper_at_least += (pd >= paper::TABLE1_DARL_MIN_RC) as usize;
            paper_best += best_other(methods, &theirs, d).is_none_or(|(_, t)| pd > t) as usize;
        }
        let complete = r
            .cells
            .iter()
            .all(|c| c.ours.as_ref().is_some_and(|o| o.seeds as u64 >= seeds));
        if !complete {
            incomplete.push(r.task.clone());
            continue;
        }
        let ours: Vec<Option<f64>> = r
            .cells
            .iter()
            .map(|c| c.ours.as_ref().map(|o| o.mean))
            .collect();
        let darl = ours[d].unwrap_or(f64::NAN);
        at_least.1 += 1;
        if darl >= paper::TABLE1_DARL_MIN_RC {
            at_least.0 += 1;
        }
        at_least.2.push(format!("{} {darl:.2}", r.task));
        if let Some((m, top)) = best_other(methods, &ours, d) {
            best.1 += 1;
            if darl > top {
                best.0 += 1;
                best.2.push(format!("{} yes (next {m} {top:.2})", r.task));
            } else {
                best.2
                    .push(format!("{} no ({m} {top:.2} ≥ {darl:.2})", r.task));
            }
        }
    }
    let note = "on the robots of this table".to_string();
    vec![
        Claim {
            claim: format!("DARL's RC is at least {:.2}", paper::TABLE1_DARL_MIN_RC),
            paper: Some((paper_at_least, paper_rows)),
            paper_note: note.clone(),
            ours: (at_least.0, at_least.1),
            detail: at_least.2.join(", "),
            incomplete: incomplete.clone(),
        },
        Claim {
            claim: "DARL's RC is above every other method's".into(),
            paper: Some((paper_best, paper_rows)),
            paper_note: note,
            ours: (best.0, best.1),
            detail: best.2.join("; "),
            incomplete,
        },
    ]
}

impl RcTable {
    /// Whether any cell has a run (else there is nothing to draw).
    pub(super) fn has_runs(&self) -> bool {
        self.rows
            .iter()
            .any(|r| r.cells.iter().any(|c| c.ours.is_some()))
    }

    /// One panel per robot and setting: each method's RC ± se, the paper's value as a
    /// black tick across its bar, a star on the highest of ours.
    pub(super) fn draw(&self, path: &Path) -> Result<()> {
        let labels = super::legend(&self.methods);
        let panels: Vec<BarPanel> = self
            .rows
            .iter()
            .map(|r| {
                let bars: Vec<Option<(f64, f64)>> = r
                    .cells
                    .iter()
                    .map(|c| c.ours.as_ref().map(|o| (o.mean, o.se.unwrap_or(0.0))))
                    .collect();
                let best = super::highest(&bars, |_| true);
                let counts = r
                    .cells
                    .iter()
                    .filter_map(|c| c.ours.as_ref())
                    .map(|o| o.seeds);
                BarPanel {
                    title: super::panel_title(&r.task, &r.perturb, counts, self.seeds),
                    bars,
                    starred: best.into_iter().collect(),
                    marks: r.cells.iter().map(|c| c.paper.map(|p| p.0)).collect(),
                }
            })
            .collect();
        bar_grid(
            path,
            &format!(
                "Reward consistency RC (Eq. 12) ± se, B = {}, {} seeds (unless a panel says \
                 fewer); black tick: the paper's value (MuJoCo); * our highest",
                self.transfer_rounds, self.seeds
            ),
            &labels,
            &panels,
            self.rows.len().clamp(1, 4),
            (0.0, 1.15),
        )
    }

    pub(super) fn markdown(&self) -> String {
        let mut t = format!(
            "# Reward consistency in {} transfer (the paper's Table 1)\n\n\
             Comparison `{}`: reward learning under the paper's protocol (its iterations of \
             Algorithm 2, each method its own g_steps), then a fresh PPO policy for B = {} rounds \
             of {} samples in the 20 perturbed envs. RC (Eq. 12) ± standard error over seeds, \
             the paper's MuJoCo value in brackets; the best of a row in bold; a cell with fewer \
             than {} seeds says how many.{}\n\n| robot | {} |\n|---|{}\n",
            self.perturbs.join(", "),
            self.comparison,
            self.transfer_rounds,
            self.samples_per_round,
            self.seeds,
            if self.has_runs() {
                format!(" ![RC per method]({}.png)", self.comparison)
            } else {
                String::new()
            },
            self.methods.join(" | "),
            "---|".repeat(self.methods.len())
        );
        for r in &self.rows {
            let top = r
                .cells
                .iter()
                .filter_map(|c| c.ours.as_ref().map(|c| c.mean))
                .fold(f64::NEG_INFINITY, f64::max);
            let cells: Vec<String> = r
                .cells
                .iter()
                .map(
                    |RcCell {
                         ours,
                         paper: theirs,
                     }| {
                        let mut s = match ours {
                            Some(c) if c.mean == top => format!("**{}**", c.text(2)),
                            Some(c) => c.text(2),
                            None => "–".into(),
                        };
                        if let Some(c) = ours.as_ref().filter(|c| c.seeds as u64 != self.seeds) {
                            s += &seeds_note(c.seeds);
                        }
                        if let Some((v, se)) = theirs {
                            s += &format!(" [{v:.2} ± {se:.2}]");
                        }
                        s
                    },
                )
                .collect();
            let name = if self.perturbs.len() > 1 {
                format!("{} {}", r.task, r.perturb)
            } else {
                r.task.clone()
            };
            t += &format!("| {name} | {} |\n", cells.join(" | "));
        }
        t += "\nThe paper's claims, on our rows:\n\n";
        for c in &self.claims {
            t += &c.line();
        }
        t += &format!(
            "\nThe reward-learning runs behind the rewards: their own final policy's \
             deterministic true return in the original robot (5 episodes), mean ± standard \
             error over the seeds learned so far; in parentheses as a fraction of our \
             expert's, in brackets the paper's learned policy as a fraction of its expert's \
             (its table of the AIL policies in the original MuJoCo v2 robots, which has no \
             GAIL-E){}.\n\n| robot | expert | {} |\n|---|---|{}\n",
            if ["gail", "gail-e"]
                .iter()
                .all(|m| self.methods.iter().any(|x| x == m))
            {
                " (GAIL and GAIL-E learn alike, GAIL-E only exporting an ensemble of the same \
                 discriminators: with the same seed their policies, and these columns, agree)"
            } else {
                ""
            },
            self.methods.join(" | "),
            "---|".repeat(self.methods.len())
        );
        for l in &self.learning {
            let cells: Vec<String> = l
                .eval_return
                .iter()
                .zip(&self.methods)
                .map(|(c, m)| {
                    let Some(c) = c else {
                        return "–".into();
                    };
                    let mut s = c.text(0);
                    // Rounded first, so that −0.001 prints as 0.00 (+ 0.0 turns −0 into 0).
                    let frac = |x: f64| (x * 100.0).round() / 100.0 + 0.0;
                    if let Some(e) = l.expert_return.filter(|e| *e > 0.0) {
                        s += &format!(" ({:.2})", frac(c.mean / e));
                    }
                    if let (Some((r, _)), Some(e)) = (
                        paper::learner_return(&l.task, m),
                        paper::expert_return(&l.task),
                    ) {
                        s += &format!(" [{:.2}]", frac(r / e));
                    }
                    if c.seeds as u64 != self.seeds {
                        s += &seeds_note(c.seeds);
                    }
                    s
                })
                .collect();
            t += &format!(
                "| {} | {} | {} |\n",
                l.task,
                l.expert_return.map_or("–".into(), |r| format!("{r:.0}")),
                cells.join(" | ")
            );
        }
        t + &footer(&self.commits, &self.command)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rc_claims_check_the_floor_and_the_lead() {
        let methods = vec!["darl".to_string(), "vail".to_string()];
        let row = |task: &str, darl: f64, vail: f64| RcRow {
            task: task.into(),
            perturb: "gravity".into(),
            cells: vec![
                RcCell {
                    ours: Some(Cell {
                        mean: darl,
                        se: None,
                        seeds: 1,
                    }),
                    paper: None,
                },
                RcCell {
                    ours: Some(Cell {
                        mean: vail,
                        se: None,
                        seeds: 1,
                    }),
                    paper: None,
                },
            ],
        };
        let mut with_paper = row("walker2d", 0.95, 0.9);
        with_paper.cells[0].paper = Some((0.94, 0.01));
        with_paper.cells[1].paper = Some((0.86, 0.02));
        let mut partial = row("halfcheetah", 0.99, 0.1);
        partial.cells[1].ours = None;
        let rows = [
            row("hopper", 0.95, 0.96),
            row("ant", 0.5, 0.4),
            with_paper,
            partial,
        ];
        let c = rc_claims(&methods, &rows, 1);
        assert_eq!(c[0].ours, (2, 3));
        assert_eq!(c[1].ours, (2, 3));
        assert_eq!(c[0].incomplete, ["halfcheetah"]);
        // The paper's count stands on the rows it has values for: walker2d.
        assert_eq!((c[0].paper, c[1].paper), (Some((1, 1)), Some((1, 1))));
        assert!(
            c[1].detail.contains("hopper no (vail 0.96"),
            "{}",
            c[1].detail
        );
    }

    #[test]
    fn learner_returns_stand_beside_the_experts_ours_and_the_papers() {
        let cell = |mean: f64| {
            Some(Cell {
                mean,
                se: Some(100.0),
                seeds: 3,
            })
        };
        let t = RcTable {
            comparison: "table1".into(),
            perturbs: vec!["gravity".into()],
            transfer_rounds: 200,
            samples_per_round: 10_000,
            seeds: 3,
            methods: vec!["darl".into(), "gail-e".into()],
            rows: vec![],
            claims: vec![],
            learning: vec![LearnRow {
                task: "hopper".into(),
                expert_return: Some(3247.0),
                eval_return: vec![cell(1956.0), cell(-5.0)],
            }],
            commits: vec![],
            command: "cmd".into(),
        };
        // DARL: 1956 / 3247 = 0.60 here, 3057 / 3316 = 0.92 in the paper; GAIL-E is
        // not in the paper's table, and −5 / 3247 prints without a sign.
        let md = t.markdown();
        assert!(
            md.contains("| hopper | 3247 | 1956 ± 100 (0.60) [0.92] | -5 ± 100 (0.00) |"),
            "{md}"
        );
    }
}
