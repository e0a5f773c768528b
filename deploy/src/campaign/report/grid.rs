//! The return grid (the paper's Fig. 3, or its Humanoid figure): per task, each
//! method's final true return normalized over the methods shown (best 1, worst 0), as
//! bars, each learned reward's RC, and the counts of the figure's claims.

use super::{Cell, Claim, commits, footer, seeds_note, summary};
use crate::campaign::paper::{Count, Figure, FigureClaims, TABLE1_DARL_MIN_RC};
use crate::campaign::reward_use::Groups;
use crate::campaign::{Campaign, Comparison};
use crate::compare::{MethodSummary, ORACLE, TRANSFERRED};
use crate::plot::{BarPanel, bar_grid};
use anyhow::Result;
use serde::Serialize;
use std::collections::BTreeSet;
use std::path::Path;

/// The return grid of a comparison (the paper's Fig. 3).
#[derive(Debug, Clone, Serialize)]
pub struct ReturnGrid {
    /// Comparison name.
    pub comparison: String,
    /// PPO rounds `B` of each fresh policy.
    pub transfer_rounds: u32,
    /// Samples per PPO round.
    pub samples_per_round: usize,
    /// Seeds asked for.
    pub seeds: u64,
    /// The paper's figure it stands beside.
    pub figure: Figure,
    /// Methods, in bar order (the learned rewards, the oracle, the transferred policy).
    pub methods: Vec<String>,
    /// One per robot and setting, robots in rows and settings in columns.
    pub tasks: Vec<GridTask>,
    /// Settings per robot (the grid's columns).
    pub columns: usize,
    /// The paper's counts, checked.
    pub claims: Vec<Claim>,
    /// Per robot, its results made on mixed rewards.
    pub mixed_rewards: Vec<MixedRewards>,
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
    /// Reward consistency over seeds (None for the transferred policy).
    pub rc: Option<Cell>,
    /// `ret` mapped so that the best method of the task is 1 and the worst 0.
    pub normalized: f64,
    /// Its standard error on the same scale.
    pub normalized_se: Option<f64>,
}

/// A robot's results whose method and seed were not all made on one recorded
/// reward over the settings ([`crate::campaign::reward_use`]).
#[derive(Debug, Clone, Serialize, PartialEq, Eq)]
pub struct MixedRewards {
    /// Robot task.
    pub task: String,
    /// Results on mixed rewards.
    pub mixed: usize,
    /// Results made on a learned reward (the oracle's are not).
    pub made: usize,
}

impl GridTask {
    /// "robot · setting", and the seeds where a bar has fewer than the `seeds` asked
    /// for: such a panel's bars are not yet the means the figure's title names.
    fn panel_title(&self, seeds: u64) -> String {
        let counts = self.methods.iter().map(|c| c.ret.seeds);
        super::panel_title(&self.task, &self.perturb, counts, seeds)
    }
}

pub(super) fn return_grid(
    campaign: &Campaign,
    c: &Comparison,
    command: &str,
) -> Result<ReturnGrid> {
    let mut methods: Vec<String> = c.algos.iter().map(|a| a.name().to_string()).collect();
    methods.extend([ORACLE.into(), TRANSFERRED.into()]);
    let mut tasks = Vec::new();
    let mut commit_set = BTreeSet::new();
    let groups = Groups::of(&campaign.all_configs(command), &campaign.links())?;
    let mut mixed_rewards = Vec::new();
    for &task in &c.tasks {
        let mut m = MixedRewards {
            task: task.name().into(),
            mixed: 0,
            made: 0,
        };
        for p in &c.perturbs {
            let cfg = campaign.compare_config(c, task, p, c.seeds, command);
            let (mixed, made) = groups.mixed_in(&c.name, &cfg);
            (m.mixed, m.made) = (m.mixed + mixed, m.made + made);
            let s = summary(&cfg)?;
            commits(&cfg, &mut commit_set)?;
            let present: Vec<(&String, &MethodSummary)> = methods
                .iter()
                .filter_map(|m| s.methods.get(m).map(|v| (m, v)))
                .collect();
            let scale = crate::transfer::BestWorst::of(present.iter().map(|(_, v)| v.return_mean));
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
                        rc: Cell::rc(v),
                        normalized: scale.value(v.return_mean),
                        normalized_se: v.return_se.and_then(|se| scale.se(se)),
                    })
                    .collect(),
            });
        }
        mixed_rewards.push(m);
    }
    let claims = grid_claims(&tasks, &methods, c.seeds, c.figure.claims());
    Ok(ReturnGrid {
        comparison: c.name.clone(),
        transfer_rounds: c.transfer_rounds,
        samples_per_round: campaign.scale.samples_per_round(),
        seeds: c.seeds,
        figure: c.figure,
        methods,
        columns: c.perturbs.len(),
        tasks,
        claims,
        mixed_rewards,
        commits: commit_set.into_iter().collect(),
        command: command.to_string(),
    })
}

fn grid_claims(
    tasks: &[GridTask],
    methods: &[String],
    seeds: u64,
    paper: FigureClaims,
) -> Vec<Claim> {
    let get = |t: &GridTask, m: &str| t.methods.iter().find(|c| c.method == m).cloned();
    // (holds, of, detail) per claim.
    let mut best_learned = (0, 0, Vec::new());
    let mut best_all = (0, 0, Vec::new());
    let mut best_transfer = (0, 0, Vec::new());
    let mut above_tp = (0, 0, Vec::new());
    let mut above_tp_2se = (0, 0, Vec::new());
    let mut darl_rc = (0, 0, Vec::new());
    let mut incomplete = Vec::new();
    // Those of the tasks with a dynamics change (the claim that counts only them).
    let mut incomplete_transfer = Vec::new();
    for t in tasks {
        let name = format!("{} {}", t.task, t.perturb);
        let complete = methods
            .iter()
            .all(|m| get(t, m).is_some_and(|c| c.ret.seeds as u64 >= seeds));
        let Some(d) = get(t, "darl").filter(|_| complete) else {
            if t.perturb != "none" {
                incomplete_transfer.push(name.clone());
            }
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
        if let Some(rc) = &d.rc {
            darl_rc.1 += 1;
            if rc.mean >= TABLE1_DARL_MIN_RC {
                darl_rc.0 += 1;
            } else {
                darl_rc.2.push(format!("{name}: {:.2}", rc.mean));
            }
        }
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
            } else {
                above_tp_2se
                    .2
                    .push(format!("{name}: {gap:.0} ≤ 2 se {:.0}", 2.0 * se));
            }
        }
    }
    let claim = |claim: &str, (paper, note): Count, acc: (usize, usize, Vec<String>)| Claim {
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
    let mut claims = vec![
        claim(
            "DARL is the best learned reward (final true return)",
            paper.best_learned,
            best_learned,
        ),
        claim(
            "DARL has the highest return but for the oracle's (the transferred policy included)",
            paper.best_all,
            best_all,
        ),
        Claim {
            incomplete: incomplete_transfer,
            ..claim(
                "the same, in the tasks with a dynamics change",
                paper.best_under_transfer,
                best_transfer,
            )
        },
        claim(
            "DARL is above the transferred policy",
            paper.above_transferred,
            above_tp,
        ),
        claim(
            "DARL is above the transferred policy by more than two combined standard errors",
            paper.above_transferred_2se,
            above_tp_2se,
        ),
    ];
    if let Some(count) = paper.darl_min_rc {
        claims.push(claim(
            &format!("DARL's RC is at least {TABLE1_DARL_MIN_RC}"),
            count,
            darl_rc,
        ));
    }
    claims
}

impl ReturnGrid {
    /// Whether any task has a run (else there is nothing to draw).
    pub(super) fn has_runs(&self) -> bool {
        self.tasks.iter().any(|t| !t.methods.is_empty())
    }

    /// The learned rewards' RC per task, and the figure's consistency table beside
    /// DARL's where it has one.
    fn rc_markdown(&self) -> String {
        let learned: Vec<&String> = self
            .methods
            .iter()
            .filter(|m| m.as_str() != ORACLE && m.as_str() != TRANSFERRED)
            .collect();
        let mut t = format!(
            "\nReward consistency RC (Eq. 12) of the same runs, ± standard error over seeds{}:\n\n\
             | task | {} |\n|---|{}\n",
            if self
                .tasks
                .iter()
                .any(|g| self.figure.darl_rc(&g.perturb).is_some())
            {
                "; the paper's DARL value (its consistency table) in brackets"
            } else {
                ""
            },
            learned
                .iter()
                .map(|m| m.as_str())
                .collect::<Vec<_>>()
                .join(" | "),
            "---|".repeat(learned.len())
        );
        for g in &self.tasks {
            let cells: Vec<String> = learned
                .iter()
                .map(|m| {
                    let Some(rc) = g
                        .methods
                        .iter()
                        .find(|c| &c.method == *m)
                        .and_then(|c| c.rc.as_ref())
                    else {
                        return "–".into();
                    };
                    let mut s = rc.text(2);
                    if rc.seeds as u64 != self.seeds {
                        s += &seeds_note(rc.seeds);
                    }
                    match self
                        .figure
                        .darl_rc(&g.perturb)
                        .filter(|_| m.as_str() == "darl")
                    {
                        Some((v, se)) => format!("{s} [{v:.2} ± {se:.2}]"),
                        None => s,
                    }
                })
                .collect();
            t += &format!("| {} {} | {} |\n", g.task, g.perturb, cells.join(" | "));
        }
        t
    }

    pub(super) fn draw(&self, path: &Path) -> Result<()> {
        let labels = super::legend(&self.methods);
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
                let best = super::highest(&bars, |i| self.methods[i] != ORACLE);
                BarPanel {
                    title: t.panel_title(self.seeds),
                    bars,
                    starred: best.into_iter().collect(),
                    marks: Vec::new(),
                }
            })
            .collect();
        bar_grid(
            path,
            &format!(
                "Normalized final true return (best 1, worst 0) ± se, B = {}, {} seeds (unless a panel says fewer); * best but for the oracle",
                self.transfer_rounds, self.seeds
            ),
            &labels,
            &panels,
            self.columns.max(1),
            (-0.05, 1.25),
        )
    }

    pub(super) fn markdown(&self) -> String {
        let title = match self.figure {
            Figure::Fig3 => "Final return in the transfer tasks (the paper's Fig. 3)",
            Figure::Humanoid => {
                "Final return and reward consistency in Humanoid (the paper's Humanoid \
                 figure and its consistency table)"
            }
        };
        let mut t = format!(
            "# {title}\n\n\
             Comparison `{}`: the fresh policy's final deterministic true return in the 20 \
             perturbed envs after B = {} PPO rounds of {} samples, mean ± standard error over \
             seeds; in brackets, normalized over the methods shown (best 1, worst 0, as the \
             paper).{}\n\n| task | {} |\n|---|{}\n",
            self.comparison,
            self.transfer_rounds,
            self.samples_per_round,
            if self.has_runs() {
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
        t += &self.rc_markdown();
        t += "\nThe paper's counts, on our tasks:\n\n";
        for c in &self.claims {
            t += &c.line();
        }
        t += &mixed_markdown(&self.mixed_rewards);
        t + &footer(&self.commits, &self.command)
    }
}

/// Whether each method and seed's results share one reward over the settings, as
/// the figure means them to.
fn mixed_markdown(rows: &[MixedRewards]) -> String {
    let bad: Vec<String> = rows
        .iter()
        .filter(|r| r.mixed > 0)
        .map(|r| format!("{} {} of {}", r.task, r.mixed, r.made))
        .collect();
    if bad.is_empty() {
        return if rows.iter().any(|r| r.made > 0) {
            "\nEvery method and seed's results were made on one recorded reward in all the \
             settings.\n"
                .into()
        } else {
            String::new()
        };
    }
    format!(
        "\nOne reward per robot, method and seed should serve all the settings. Results \
         whose method and seed were made on more than one reward, or on one not recorded \
         (rewards learned again after their machine's `runs/` was lost, and results made \
         before digests were recorded): {}; `darl campaign run --redo-mixed` makes again \
         those not made on the reward their method and seed have now.\n",
        bad.join(", ")
    )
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
            rc: Some(Cell {
                mean: 0.95,
                se: Some(0.01),
                seeds: 3,
            })
            .filter(|_| method != TRANSFERRED),
            normalized: 0.0,
            normalized_se: None,
        }
    }

    #[test]
    fn a_panel_with_fewer_seeds_says_how_many() {
        let mut t = GridTask {
            task: "ant".into(),
            perturb: "gravity".into(),
            methods: vec![cell("darl", 1.0, 0.1), cell("gail", 2.0, 0.1)],
        };
        assert_eq!(t.panel_title(3), "ant · gravity");
        t.methods[1].ret.seeds = 1;
        assert_eq!(t.panel_title(3), "ant · gravity (1-3 seeds)");
        t.methods[0].ret.seeds = 1;
        assert_eq!(t.panel_title(3), "ant · gravity (1 seed)");
        assert_eq!(t.panel_title(1), "ant · gravity");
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
        let c = grid_claims(&tasks, &methods, 3, Figure::Fig3.claims());
        assert_eq!(c.len(), 5, "Fig. 3 has no RC claim");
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
        // A task without a dynamics change is not one the transfer claim waits for.
        let mut none_partial = task("none", 1.0, 0.0, 0.0);
        none_partial.methods.retain(|c| c.method != "gail");
        let c2 = grid_claims(&[none_partial], &methods, 3, Figure::Fig3.claims());
        assert_eq!(c2[0].incomplete, ["hopper none"]);
        assert!(c2[2].incomplete.is_empty(), "{:?}", c2[2]);
        // 1000 - 990 = 10 is under 2 × √200: only gravity's 900 counts.
        assert_eq!(c[4].ours, (1, 3), "by 2 se: {:?}", c[4]);
        // The tasks where it does not hold are named, with the gap and the bar.
        assert_eq!(
            c[4].detail, "not in hopper none: -100 ≤ 2 se 28; hopper dof_damping: 10 ≤ 2 se 28",
            "{:?}",
            c[4]
        );
        assert!(
            c[1].detail.contains("hopper none: transferred_policy 1100"),
            "{}",
            c[1].detail
        );
    }

    #[test]
    fn the_humanoid_grid_checks_its_own_figure_and_the_consistency_table() {
        let task = |perturb: &str, darl_rc: f64| {
            let mut darl = cell("darl", 3000.0, 10.0);
            darl.rc = Some(Cell {
                mean: darl_rc,
                se: Some(0.01),
                seeds: 3,
            });
            GridTask {
                task: "humanoid".into(),
                perturb: perturb.into(),
                methods: vec![
                    darl,
                    cell("gail", 1000.0, 10.0),
                    cell(ORACLE, 5000.0, 10.0),
                    cell(TRANSFERRED, 4000.0, 10.0),
                ],
            }
        };
        let tasks = vec![task("none", 0.95), task("gravity", 0.80)];
        let methods: Vec<String> = ["darl", "gail", ORACLE, TRANSFERRED]
            .map(String::from)
            .to_vec();
        let claims = grid_claims(&tasks, &methods, 3, Figure::Humanoid.claims());
        let rc = claims.last().expect("an RC claim");
        assert_eq!((rc.paper, rc.ours), (Some((4, 4)), (1, 2)), "{rc:?}");
        assert!(
            rc.detail.contains("humanoid gravity: 0.80"),
            "{}",
            rc.detail
        );
        assert_eq!(claims[0].paper, Some((4, 4)));
        assert_eq!(claims[3].paper, Some((2, 4)));
        let grid = ReturnGrid {
            comparison: "humanoid".into(),
            transfer_rounds: 100,
            samples_per_round: 10_000,
            seeds: 3,
            figure: Figure::Humanoid,
            methods,
            tasks,
            columns: 4,
            claims,
            mixed_rewards: vec![
                MixedRewards {
                    task: "humanoid".into(),
                    mixed: 4,
                    made: 60,
                },
                MixedRewards {
                    task: "ant".into(),
                    mixed: 0,
                    made: 60,
                },
            ],
            commits: vec![],
            command: "cmd".into(),
        };
        let md = grid.markdown();
        assert!(
            md.contains("not recorded (rewards learned again")
                && md.contains(": humanoid 4 of 60;"),
            "{md}"
        );
        assert!(md.contains("the paper's Humanoid figure"), "{md}");
        assert!(
            md.contains("| humanoid none | 0.95 ± 0.01 [0.92 ± 0.01] | 0.95 ± 0.01 |"),
            "{md}"
        );
        assert!(
            md.contains("| humanoid gravity | 0.80 ± 0.01 [0.92 ± 0.01] |"),
            "{md}"
        );
        assert!(
            md.contains("DARL's RC is at least 0.92: the paper 4 of 4"),
            "{md}"
        );
    }
}
