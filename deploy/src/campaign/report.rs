//! The reports of a campaign, from the per-run JSON of its comparisons (each
//! comparison's summaries are rewritten on the way): `<report_dir>/<name>.md` and
//! `.json` for every comparison, plus `<name>.png` for a return grid.
//!
//! - `rc-table` (the paper's Table 1): RC ± standard error per robot and method,
//!   the paper's value beside, and the table's claims checked.
//! - `return-grid` (the paper's Fig. 3): per task, each method's final true return
//!   normalized over the methods shown (best 1, worst 0, as the paper), as bars;
//!   the counts of the paper's claims.
//! - `scale`: RC and final return at this comparison's `B` beside the baseline's,
//!   per robot, method and seed.

use super::paper;
use super::{Campaign, Comparison, ReportKind};
use crate::compare::{CompareConfig, CompareRun, MethodSummary, ORACLE, Summary, TRANSFERRED};
use crate::plot::{BarPanel, bar_grid};
use anyhow::{Context, Result};
use serde::Serialize;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// Writes every comparison's report; returns the files written.
pub fn write(campaign: &Campaign, command: &str) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(&campaign.report_dir)
        .with_context(|| format!("creating {}", campaign.report_dir.display()))?;
    let mut files = Vec::new();
    for c in &campaign.comparisons {
        let stem = campaign.report_dir.join(&c.name);
        let (json, md) = match c.report {
            ReportKind::RcTable => {
                let t = rc_table(campaign, c, command)?;
                (serde_json::to_value(&t)?, t.markdown())
            }
            ReportKind::ReturnGrid => {
                let g = return_grid(campaign, c, command)?;
                let png = stem.with_extension("png");
                if g.tasks.iter().any(|t| !t.methods.is_empty()) {
                    g.draw(&png)?;
                    files.push(png);
                }
                (serde_json::to_value(&g)?, g.markdown())
            }
            ReportKind::Scale => {
                let s = scale(campaign, c, command)?;
                (serde_json::to_value(&s)?, s.markdown())
            }
        };
        crate::write_json(&stem.with_extension("json"), &json)?;
        let md_path = stem.with_extension("md");
        std::fs::write(&md_path, md).with_context(|| format!("writing {}", md_path.display()))?;
        files.extend([stem.with_extension("json"), md_path]);
    }
    Ok(files)
}

/// The summary of one robot × setting, rewritten from its per-run JSON.
fn summary(cfg: &CompareConfig) -> Result<Summary> {
    if !cfg.out.join("runs").exists() {
        return Ok(Summary::empty(cfg));
    }
    crate::compare::write_summary(cfg, &cfg.methods())
}

/// The commits behind the runs of `cfg` (`unrecorded` for runs made before the
/// commit was recorded).
fn commits(cfg: &CompareConfig, into: &mut BTreeSet<String>) -> Result<()> {
    for m in cfg.methods() {
        for seed in 0..cfg.seeds {
            let p = cfg.run_json(&m, seed);
            if m == TRANSFERRED || !p.exists() {
                continue;
            }
            let text =
                std::fs::read_to_string(&p).with_context(|| format!("reading {}", p.display()))?;
            let r: CompareRun =
                serde_json::from_str(&text).with_context(|| format!("parsing {}", p.display()))?;
            into.insert(r.report.commit.unwrap_or_else(|| "unrecorded".into()));
        }
    }
    Ok(())
}

/// A value ± its standard error over seeds, and how many seeds.
#[derive(Debug, Clone, Serialize)]
pub struct Cell {
    /// Mean over seeds.
    pub mean: f64,
    /// Standard error (None from one seed).
    pub se: Option<f64>,
    /// Seeds behind it.
    pub seeds: usize,
}

impl Cell {
    fn rc(m: &MethodSummary) -> Option<Self> {
        Some(Cell {
            mean: m.rc_mean?,
            se: m.rc_se,
            seeds: m.seeds.len(),
        })
    }
    fn text(&self, digits: usize) -> String {
        match self.se {
            Some(se) => format!("{:.digits$} ± {se:.digits$}", self.mean),
            None => format!("{:.digits$}", self.mean),
        }
    }
}

/// The last line of a report: the commits behind its runs and the command.
fn footer(commits: &[String], command: &str) -> String {
    format!(
        "\nCommits of the runs: {}. Report: `{command}`.\n",
        commits.join(", ")
    )
}

/// ` (1 seed)`, ` (2 seeds)`: a cell with fewer seeds than asked for.
fn seeds_note(n: usize) -> String {
    format!(" ({n} seed{})", if n == 1 { "" } else { "s" })
}

// ---- Table 1 ---------------------------------------------------------------

/// The RC table of a comparison (the paper's Table 1).
#[derive(Debug, Clone, Serialize)]
pub struct RcTable {
    /// Comparison name.
    pub comparison: String,
    /// Transfer setting (the paper's: gravity).
    pub perturbs: Vec<String>,
    /// PPO rounds `B` of each fresh policy.
    pub transfer_rounds: u32,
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

/// A claim of the paper, and on how many of our rows it holds.
#[derive(Debug, Clone, Serialize)]
pub struct Claim {
    /// The claim.
    pub claim: String,
    /// The paper's count, as `(holds, of)` (None where the paper gives none for it).
    pub paper: Option<(usize, usize)>,
    /// What the paper's count stands on, where it differs from ours.
    pub paper_note: String,
    /// Ours, over the complete rows: every method there with every seed.
    pub ours: (usize, usize),
    /// The rows and their figures.
    pub detail: String,
    /// Rows not counted yet (a method or seed missing).
    pub incomplete: Vec<String>,
}

impl Claim {
    /// `- <claim>: the paper 15 of 16 (<note>), ours 3 of 4 (<detail>); not counted yet: ...`
    fn line(&self) -> String {
        let paper = match (self.paper, self.paper_note.is_empty()) {
            (Some((k, n)), true) => format!("the paper {k} of {n}"),
            (Some((k, n)), false) => format!("the paper {k} of {n} ({})", self.paper_note),
            (None, _) => format!("the paper gives no count ({})", self.paper_note),
        };
        let ours = match self.ours {
            (_, 0) => "ours: no complete row yet".into(),
            (k, n) => format!("ours {k} of {n} ({})", self.detail),
        };
        let rest = if self.incomplete.is_empty() {
            String::new()
        } else {
            format!("; not counted yet: {}", self.incomplete.join(", "))
        };
        format!("- {}: {paper}, {ours}{rest}.\n", self.claim)
    }
}

fn rc_table(campaign: &Campaign, c: &Comparison, command: &str) -> Result<RcTable> {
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
        seeds: c.seeds,
        methods,
        rows,
        claims,
        learning,
        commits: commit_set.into_iter().collect(),
        command: command.to_string(),
    })
}

/// The learning runs of `cfg`'s methods (their `learn.json`, where the run folder
/// is still there).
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
            let f = cfg.learn_run(algo, seed)?.join("learn.json");
            let Ok(text) = std::fs::read_to_string(&f) else {
                continue;
            };
            let v: serde_json::Value =
                serde_json::from_str(&text).with_context(|| format!("parsing {}", f.display()))?;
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
    fn markdown(&self) -> String {
        let mut t = format!(
            "# Reward consistency in {} transfer (the paper's Table 1)\n\n\
             Comparison `{}`: reward learning under the paper's protocol (its iterations of \
             Algorithm 2, each method its own g_steps), then a fresh PPO policy for B = {} rounds \
             of 10,000 samples in the 20 perturbed envs. RC (Eq. 12) ± standard error over seeds, \
             the paper's MuJoCo value in brackets; the best of a row in bold; a cell with fewer \
             than {} seeds says how many.\n\n| robot | {} |\n|---|{}\n",
            self.perturbs.join(", "),
            self.comparison,
            self.transfer_rounds,
            self.seeds,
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
             error over the seeds learned so far.\n\n| robot | expert | {} |\n|---|---|{}\n",
            self.methods.join(" | "),
            "---|".repeat(self.methods.len())
        );
        for l in &self.learning {
            let cells: Vec<String> = l
                .eval_return
                .iter()
                .map(|c| match c {
                    Some(c) if c.seeds as u64 != self.seeds => {
                        format!("{}{}", c.text(0), seeds_note(c.seeds))
                    }
                    Some(c) => c.text(0),
                    None => "–".into(),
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

// ---- Fig. 3 ----------------------------------------------------------------

/// The return grid of a comparison (the paper's Fig. 3).
#[derive(Debug, Clone, Serialize)]
pub struct ReturnGrid {
    /// Comparison name.
    pub comparison: String,
    /// PPO rounds `B` of each fresh policy.
    pub transfer_rounds: u32,
    /// Seeds asked for.
    pub seeds: u64,
    /// Methods, in bar order (the learned rewards, the oracle, the transferred policy).
    pub methods: Vec<String>,
    /// One per robot and setting, robots in rows and settings in columns.
    pub tasks: Vec<GridTask>,
    /// Settings per robot (the grid's columns).
    pub columns: usize,
    /// The paper's counts, checked.
    pub claims: Vec<Claim>,
    /// Commits of the binaries that made the runs.
    pub commits: Vec<String>,
    /// The command that wrote the report.
    pub command: String,
}

/// One transfer task of the grid.
#[derive(Debug, Clone, Serialize)]
pub struct GridTask {
    /// Robot task.
    pub task: String,
    /// Setting.
    pub perturb: String,
    /// Per method present: final true return ± se and its normalized value ± se.
    pub methods: Vec<GridCell>,
}

/// One method's bar.
#[derive(Debug, Clone, Serialize)]
pub struct GridCell {
    /// Method name.
    pub method: String,
    /// Final true return over seeds.
    pub ret: Cell,
    /// `ret` mapped so that the best method of the task is 1 and the worst 0.
    pub normalized: f64,
    /// Its standard error on the same scale.
    pub normalized_se: Option<f64>,
}

fn return_grid(campaign: &Campaign, c: &Comparison, command: &str) -> Result<ReturnGrid> {
    let mut methods: Vec<String> = c.algos.iter().map(|a| a.name().to_string()).collect();
    methods.extend([ORACLE.into(), TRANSFERRED.into()]);
    let mut tasks = Vec::new();
    let mut commit_set = BTreeSet::new();
    for &task in &c.tasks {
        for p in &c.perturbs {
            let cfg = campaign.compare_config(c, task, p, c.seeds, command);
            let s = summary(&cfg)?;
            commits(&cfg, &mut commit_set)?;
            let present: Vec<(&String, &MethodSummary)> = methods
                .iter()
                .filter_map(|m| s.methods.get(m).map(|v| (m, v)))
                .collect();
            let (lo, hi) = crate::transfer::range(present.iter().map(|(_, v)| v.return_mean));
            let span = if hi > lo { hi - lo } else { 1.0 };
            tasks.push(GridTask {
                task: task.name().into(),
                perturb: p.clone(),
                methods: present
                    .iter()
                    .map(|(m, v)| GridCell {
                        method: m.to_string(),
                        ret: Cell {
                            mean: v.return_mean,
                            se: v.return_se,
                            seeds: v.seeds.len(),
                        },
                        normalized: if hi > lo {
                            (v.return_mean - lo) / span
                        } else {
                            1.0
                        },
                        normalized_se: v.return_se.map(|se| se / span).filter(|_| hi > lo),
                    })
                    .collect(),
            });
        }
    }
    let claims = grid_claims(&tasks, &methods, c.seeds);
    Ok(ReturnGrid {
        comparison: c.name.clone(),
        transfer_rounds: c.transfer_rounds,
        seeds: c.seeds,
        methods,
        columns: c.perturbs.len(),
        tasks,
        claims,
        commits: commit_set.into_iter().collect(),
        command: command.to_string(),
    })
}

fn grid_claims(tasks: &[GridTask], methods: &[String], seeds: u64) -> Vec<Claim> {
    let get = |t: &GridTask, m: &str| t.methods.iter().find(|c| c.method == m).cloned();
    // (holds, of, detail) per claim.
    let mut best_learned = (0, 0, Vec::new());
    let mut best_all = (0, 0, Vec::new());
    let mut best_transfer = (0, 0, Vec::new());
    let mut above_tp = (0, 0, Vec::new());
    let mut above_tp_2se = (0, 0, Vec::new());
    let mut incomplete = Vec::new();
    for t in tasks {
        let name = format!("{} {}", t.task, t.perturb);
        let complete = methods
            .iter()
            .all(|m| get(t, m).is_some_and(|c| c.ret.seeds as u64 >= seeds));
        let Some(d) = get(t, "darl").filter(|_| complete) else {
            incomplete.push(name);
            continue;
        };
        let rivals = |with_tp: bool| -> Option<GridCell> {
            t.methods
                .iter()
                .filter(|c| {
                    c.method != "darl" && c.method != ORACLE && (with_tp || c.method != TRANSFERRED)
                })
                .max_by(|a, b| a.ret.mean.total_cmp(&b.ret.mean))
                .cloned()
        };
        let tally = |acc: &mut (usize, usize, Vec<String>), top: Option<GridCell>| {
            if let Some(top) = top {
                acc.1 += 1;
                if d.ret.mean > top.ret.mean {
                    acc.0 += 1;
                } else {
                    acc.2.push(format!(
                        "{name}: {} {:.0} ≥ {:.0}",
                        top.method, top.ret.mean, d.ret.mean
                    ));
                }
            }
        };
        tally(&mut best_learned, rivals(false));
        tally(&mut best_all, rivals(true));
        if t.perturb != "none" {
            tally(&mut best_transfer, rivals(true));
        }
        if let Some(tp) = get(t, TRANSFERRED) {
            above_tp.1 += 1;
            above_tp_2se.1 += 1;
            let gap = d.ret.mean - tp.ret.mean;
            if gap > 0.0 {
                above_tp.0 += 1;
            } else {
                above_tp
                    .2
                    .push(format!("{name}: {:.0} ≤ {:.0}", d.ret.mean, tp.ret.mean));
            }
            let se = (d.ret.se.unwrap_or(f64::INFINITY).powi(2) + tp.ret.se.unwrap_or(0.0).powi(2))
                .sqrt();
            if gap > 2.0 * se {
                above_tp_2se.0 += 1;
            }
        }
    }
    let rivals_note = "against more rivals than ours: f-IRL, MCE-IRL and IQ-Learn too";
    let claim = |claim: &str,
                 paper: Option<(usize, usize)>,
                 note: &str,
                 acc: (usize, usize, Vec<String>)| Claim {
        claim: claim.into(),
        paper,
        paper_note: note.into(),
        ours: (acc.0, acc.1),
        detail: if acc.2.is_empty() {
            "everywhere".into()
        } else {
            format!("not in {}", acc.2.join("; "))
        },
        incomplete: incomplete.clone(),
    };
    vec![
        claim(
            "DARL is the best learned reward (final true return)",
            Some(paper::FIG3_DARL_BEST),
            "stated for the next line's claim, against more rivals than ours: f-IRL, MCE-IRL \
             and IQ-Learn too",
            best_learned,
        ),
        claim(
            "DARL has the highest return but for the oracle's (the transferred policy included)",
            Some(paper::FIG3_DARL_BEST),
            rivals_note,
            best_all,
        ),
        claim(
            "the same, in the tasks with a dynamics change",
            Some(paper::FIG3_DARL_BEST_UNDER_TRANSFER),
            rivals_note,
            best_transfer,
        ),
        claim(
            "DARL is above the transferred policy",
            None,
            "it counts the significant cases only: next line",
            above_tp,
        ),
        claim(
            "DARL is above the transferred policy by more than two combined standard errors",
            Some(paper::FIG3_DARL_ABOVE_TRANSFERRED),
            "by its significance test; two standard errors are our stand-in",
            above_tp_2se,
        ),
    ]
}

impl ReturnGrid {
    fn draw(&self, path: &Path) -> Result<()> {
        let labels: Vec<&str> = self.methods.iter().map(String::as_str).collect();
        let panels: Vec<BarPanel> = self
            .tasks
            .iter()
            .map(|t| {
                let bars: Vec<Option<(f64, f64)>> = self
                    .methods
                    .iter()
                    .map(|m| {
                        t.methods
                            .iter()
                            .find(|c| &c.method == m)
                            .map(|c| (c.normalized, c.normalized_se.unwrap_or(0.0)))
                    })
                    .collect();
                // The star: the best method but for the oracle, as the paper marks it.
                let best = self
                    .methods
                    .iter()
                    .enumerate()
                    .filter(|(_, m)| m.as_str() != ORACLE)
                    .filter_map(|(i, _)| bars[i].map(|b| (i, b.0)))
                    .max_by(|a, b| a.1.total_cmp(&b.1))
                    .map(|(i, _)| i);
                BarPanel {
                    title: format!("{} · {}", t.task, t.perturb),
                    bars,
                    starred: best.into_iter().collect(),
                }
            })
            .collect();
        bar_grid(
            path,
            &format!(
                "Normalized final true return (best 1, worst 0) ± se, B = {}, {} seeds; * best but for the oracle",
                self.transfer_rounds, self.seeds
            ),
            &labels,
            &panels,
            self.columns.max(1),
            (-0.05, 1.25),
        )
    }

    fn markdown(&self) -> String {
        let mut t = format!(
            "# Final return in the transfer tasks (the paper's Fig. 3)\n\n\
             Comparison `{}`: the fresh policy's final deterministic true return in the 20 \
             perturbed envs after B = {} PPO rounds of 10,000 samples, mean ± standard error over \
             seeds; in brackets, normalized over the methods shown (best 1, worst 0, as the \
             paper).{}\n\n| task | {} |\n|---|{}\n",
            self.comparison,
            self.transfer_rounds,
            if self.tasks.iter().any(|t| !t.methods.is_empty()) {
                format!(" ![grid]({}.png)", self.comparison)
            } else {
                String::new()
            },
            self.methods.join(" | "),
            "---|".repeat(self.methods.len())
        );
        for g in &self.tasks {
            let cells: Vec<String> = self
                .methods
                .iter()
                .map(|m| match g.methods.iter().find(|c| &c.method == m) {
                    Some(c) => {
                        let mut s = format!("{} [{:.2}]", c.ret.text(0), c.normalized);
                        if c.ret.seeds as u64 != self.seeds {
                            s += &seeds_note(c.ret.seeds);
                        }
                        s
                    }
                    None => "–".into(),
                })
                .collect();
            t += &format!("| {} {} | {} |\n", g.task, g.perturb, cells.join(" | "));
        }
        t += "\nThe paper's counts, on our tasks:\n\n";
        for c in &self.claims {
            t += &c.line();
        }
        t + &footer(&self.commits, &self.command)
    }
}

// ---- Scale check -----------------------------------------------------------

/// This comparison's `B` against its baseline's, per run.
#[derive(Debug, Clone, Serialize)]
pub struct ScaleCheck {
    /// Comparison name.
    pub comparison: String,
    /// The baseline comparison.
    pub baseline: String,
    /// `B` of the baseline and of this comparison.
    pub transfer_rounds: (u32, u32),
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
    /// Final true return at both.
    pub final_return: (f64, f64),
}

fn scale(campaign: &Campaign, c: &Comparison, command: &str) -> Result<ScaleCheck> {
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
                        final_return: (a.report.final_return, b.report.final_return),
                    });
                }
            }
        }
    }
    Ok(ScaleCheck {
        comparison: c.name.clone(),
        baseline: base_name,
        transfer_rounds: (base.transfer_rounds, c.transfer_rounds),
        rows,
        command: command.to_string(),
    })
}

fn read_run(cfg: &CompareConfig, method: &str, seed: u64) -> Result<Option<CompareRun>> {
    let p = cfg.run_json(method, seed);
    if !p.exists() {
        return Ok(None);
    }
    let text = std::fs::read_to_string(&p).with_context(|| format!("reading {}", p.display()))?;
    Ok(Some(
        serde_json::from_str(&text).with_context(|| format!("parsing {}", p.display()))?,
    ))
}

impl ScaleCheck {
    fn markdown(&self) -> String {
        let (a, b) = self.transfer_rounds;
        let mut t = format!(
            "# What a smaller B costs: B = {a} against B = {b}\n\n\
             Comparison `{}` against `{}`: the same learned rewards, fresh PPO policies for B = {a} \
             and B = {b} rounds of 10,000 samples (the paper's B = 1,000 is 1e7 env steps).\n\n\
             | task | method | seed | RC at {a} | RC at {b} | final return at {a} | at {b} |\n\
             |---|---|---|---|---|---|---|\n",
            self.comparison, self.baseline
        );
        let f = |v: Option<f64>| v.map_or("–".into(), |v| format!("{v:.3}"));
        for r in &self.rows {
            t += &format!(
                "| {} {} | {} | {} | {} | {} | {:.0} | {:.0} |\n",
                r.task,
                r.perturb,
                r.method,
                r.seed,
                f(r.rc.0),
                f(r.rc.1),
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

    fn cell(method: &str, mean: f64, se: f64) -> GridCell {
        GridCell {
            method: method.into(),
            ret: Cell {
                mean,
                se: Some(se),
                seeds: 3,
            },
            normalized: 0.0,
            normalized_se: None,
        }
    }

    #[test]
    fn grid_claims_count_the_tasks_where_darl_leads() {
        let task = |perturb: &str, darl: f64, gail: f64, tp: f64| GridTask {
            task: "hopper".into(),
            perturb: perturb.into(),
            methods: vec![
                cell("darl", darl, 10.0),
                cell("gail", gail, 10.0),
                cell(ORACLE, 5000.0, 10.0),
                cell(TRANSFERRED, tp, 10.0),
            ],
        };
        let mut partial = task("gravity+dof_damping", 5000.0, 0.0, 0.0);
        partial.methods.retain(|c| c.method != "gail");
        let tasks = [
            task("none", 1000.0, 900.0, 1100.0),
            task("gravity", 1000.0, 1200.0, 100.0),
            task("dof_damping", 1000.0, 900.0, 990.0),
            partial,
        ];
        let methods: Vec<String> = ["darl", "gail", ORACLE, TRANSFERRED]
            .map(String::from)
            .to_vec();
        let c = grid_claims(&tasks, &methods, 3);
        // The task without gail is not counted, and says so.
        assert!(
            c.iter()
                .all(|c| c.incomplete == ["hopper gravity+dof_damping"]),
            "{c:?}"
        );
        assert_eq!(c[3].paper, None);
        assert_eq!(c[0].ours, (2, 3), "best learned: {:?}", c[0]);
        assert_eq!(c[1].ours, (1, 3), "best but the oracle: {:?}", c[1]);
        assert_eq!(c[2].ours, (1, 2), "under transfer: {:?}", c[2]);
        assert_eq!(c[3].ours, (2, 3), "above transferred: {:?}", c[3]);
        // 1000 - 990 = 10 is under 2 × √200: only gravity's 900 counts.
        assert_eq!(c[4].ours, (1, 3), "by 2 se: {:?}", c[4]);
        assert!(
            c[1].detail.contains("hopper none: transferred_policy 1100"),
            "{}",
            c[1].detail
        );
    }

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
}
