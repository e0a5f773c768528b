//! The reports of a campaign, from the per-run JSON of its comparisons (each
//! comparison's summaries are rewritten on the way): `<report_dir>/<name>.md` and
//! `.json` for every comparison, plus `<name>.png` (its picture) once it has runs.
//!
//! - `rc-table` (the paper's Table 1): RC ± standard error per robot and method,
//!   the paper's value beside, and the table's claims checked.
//! - `return-grid` (the paper's Fig. 3): per task, each method's final true return
//!   normalized over the methods shown (best 1, worst 0, as the paper), as bars;
//!   the counts of the paper's claims.
//! - `scale`: RC and final return at this comparison's `B` beside the baseline's,
//!   per robot, method and seed; the training curves at both `B` as lines.

mod grid;
mod rc_table;
mod scale;

pub use grid::{GridCell, GridTask, MixedRewards, ReturnGrid};
pub use rc_table::{LearnRow, RcCell, RcRow, RcTable};
pub use scale::{ScaleCheck, ScaleRow};

use super::{Campaign, ReportKind};
use crate::compare::{CompareConfig, CompareRun, MethodSummary, Summary, TRANSFERRED};
use anyhow::{Context, Result};
use serde::Serialize;
use std::collections::BTreeSet;
use std::path::PathBuf;

/// Writes every comparison's report; returns the files written.
pub fn write(campaign: &Campaign, command: &str) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(&campaign.report_dir)
        .with_context(|| format!("creating {}", campaign.report_dir.display()))?;
    let mut files = Vec::new();
    for c in &campaign.comparisons {
        let stem = campaign.report_dir.join(&c.name);
        let png = stem.with_extension("png");
        let (json, md) = match c.report {
            ReportKind::RcTable => {
                let t = rc_table::rc_table(campaign, c, command)?;
                picture(&png, t.has_runs(), |p| t.draw(p), &mut files)?;
                (serde_json::to_value(&t)?, t.markdown())
            }
            ReportKind::ReturnGrid => {
                let g = grid::return_grid(campaign, c, command)?;
                picture(&png, g.has_runs(), |p| g.draw(p), &mut files)?;
                (serde_json::to_value(&g)?, g.markdown())
            }
            ReportKind::Scale => {
                let s = scale::scale(campaign, c, command)?;
                picture(&png, s.has_runs(), |p| s.draw(p), &mut files)?;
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

/// Draws a report's picture at `png` when it has runs (and lists it in `files`); with
/// none, removes a picture left from before, which its markdown no longer links.
fn picture(
    png: &std::path::Path,
    has_runs: bool,
    draw: impl FnOnce(&std::path::Path) -> Result<()>,
    files: &mut Vec<PathBuf>,
) -> Result<()> {
    if has_runs {
        draw(png)?;
        files.push(png.to_path_buf());
    } else if png.exists() {
        std::fs::remove_file(png).with_context(|| format!("removing {}", png.display()))?;
    }
    Ok(())
}

/// The summary of one robot × setting, rewritten from its per-run JSON. It keeps the
/// command its summary names already: that is the run that made the results, and a
/// report only reads them.
fn summary(cfg: &CompareConfig) -> Result<Summary> {
    if !cfg.out.join("runs").exists() {
        return Ok(Summary::empty(cfg));
    }
    let mut cfg = cfg.clone();
    if let Some(made_by) = crate::compare::read::<Summary>(&cfg.out.join("summary.json"))
        .ok()
        .map(|s| s.command)
        .filter(|c| !c.is_empty())
    {
        cfg.command = made_by;
    }
    crate::compare::write_summary(&cfg, &cfg.methods())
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
            let r: CompareRun = crate::compare::read(&p)?;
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

/// Each method with its colour slot ([`crate::plot::palette`]), the same in every
/// figure (Fig. 3's eight first, in the order it drew them before Table 1 had a picture).
fn legend(methods: &[String]) -> Vec<(&str, usize)> {
    const SLOTS: [&str; 10] = [
        "darl",
        "gail",
        "gail-dac",
        "gail-e",
        "vail",
        "airl-so",
        crate::compare::ORACLE,
        TRANSFERRED,
        "gail-b",
        "airl-sa",
    ];
    methods
        .iter()
        .enumerate()
        .map(|(i, m)| {
            let slot = SLOTS.iter().position(|s| s == m);
            (m.as_str(), slot.unwrap_or(SLOTS.len() + i))
        })
        .collect()
}

/// The index of the highest bar that `counts` admits (the star of a figure's panel).
fn highest(bars: &[Option<(f64, f64)>], counts: impl Fn(usize) -> bool) -> Option<usize> {
    bars.iter()
        .enumerate()
        .filter(|&(i, _)| counts(i))
        .filter_map(|(i, b)| b.map(|b| (i, b.0)))
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(i, _)| i)
}

/// ` (1 seed)`, ` (2 seeds)`: a cell with fewer seeds than asked for.
fn seeds_note(n: usize) -> String {
    format!(" ({n} seed{})", if n == 1 { "" } else { "s" })
}

/// A figure panel's title, `task · perturb`, with a note where its bars stand on fewer
/// seeds than `seeds` (`counts`: the seeds behind each bar).
fn panel_title(
    task: &str,
    perturb: &str,
    counts: impl Iterator<Item = usize> + Clone,
    seeds: u64,
) -> String {
    let note = match (counts.clone().min(), counts.max()) {
        (Some(lo), Some(hi)) if lo < hi => format!(" ({lo}-{hi} seeds)"),
        (Some(n), _) if (n as u64) < seeds => seeds_note(n),
        _ => String::new(),
    };
    format!("{task} · {perturb}{note}")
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
            (_, 0) => format!(
                "ours: no complete row yet (each of the {} rows still lacks a method or seed)",
                self.incomplete.len()
            ),
            (k, n) => format!("ours {k} of {n} ({})", self.detail),
        };
        // With nothing counted, every row would be listed: the count above says it.
        let rest = if self.incomplete.is_empty() || self.ours.1 == 0 {
            String::new()
        } else {
            format!("; not counted yet: {}", self.incomplete.join(", "))
        };
        format!("- {}: {paper}, {ours}{rest}.\n", self.claim)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_method_keeps_its_colour_in_every_figure() {
        let names = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
        let table1 = names(&["darl", "gail", "gail-b", "gail-e", "airl-sa", "new-method"]);
        let humanoid = names(&["darl", "gail-e", "transferred_policy"]);
        assert_eq!(
            legend(&table1),
            [
                ("darl", 0),
                ("gail", 1),
                ("gail-b", 8),
                ("gail-e", 3),
                ("airl-sa", 9),
                ("new-method", 15)
            ]
        );
        assert_eq!(
            legend(&humanoid),
            [("darl", 0), ("gail-e", 3), ("transferred_policy", 7)]
        );
    }

    #[test]
    fn a_report_keeps_the_command_that_made_the_runs() {
        let root = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/.."));
        let made = root.join("results/transfer/table1/hopper-gravity/runs/darl-s0.json");
        let tmp = std::env::temp_dir().join(format!("darl-report-cmd-{}", std::process::id()));
        // A folder left by an earlier run with the same pid would hold a summary already.
        let _ = std::fs::remove_dir_all(&tmp);
        std::fs::create_dir_all(tmp.join("runs")).expect("tmp");
        std::fs::copy(&made, tmp.join("runs/darl-s0.json")).expect("copy");
        let cfg = CompareConfig {
            command: "darl campaign report c.toml".into(),
            ..CompareConfig::hopper_gravity_for_test(&tmp)
        };
        // No summary yet: the report's own command is all there is.
        assert_eq!(
            summary(&cfg).expect("first").command,
            "darl campaign report c.toml"
        );
        let run = CompareConfig {
            command: "darl campaign run c.toml".into(),
            ..cfg.clone()
        };
        crate::compare::write_summary(&run, &run.methods()).expect("the run's summary");
        let s = summary(&cfg).expect("report");
        assert_eq!(s.command, "darl campaign run c.toml");
        assert_eq!(s.methods["darl"].seeds, [0]);
        let on_disk: Summary = crate::compare::read(&tmp.join("summary.json")).expect("json");
        assert_eq!(on_disk.command, "darl campaign run c.toml");
        let _ = std::fs::remove_dir_all(&tmp);
    }

    #[test]
    fn a_panel_title_notes_fewer_seeds() {
        assert_eq!(
            panel_title("ant", "none", [3, 3].into_iter(), 3),
            "ant · none"
        );
        assert_eq!(
            panel_title("ant", "none", [2, 2].into_iter(), 3),
            "ant · none (2 seeds)"
        );
        assert_eq!(
            panel_title("ant", "none", [1, 3].into_iter(), 3),
            "ant · none (1-3 seeds)"
        );
    }

    #[test]
    fn a_claim_lists_the_rows_left_out_only_when_some_are_counted() {
        let mut c = Claim {
            claim: "DARL leads".into(),
            paper: Some((15, 16)),
            paper_note: String::new(),
            ours: (0, 0),
            detail: String::new(),
            incomplete: vec!["hopper none".into(), "ant none".into()],
        };
        assert_eq!(
            c.line(),
            "- DARL leads: the paper 15 of 16, ours: no complete row yet (each of the 2 rows \
             still lacks a method or seed).\n"
        );
        c.ours = (1, 1);
        c.detail = "hopper gravity".into();
        c.incomplete.pop();
        assert_eq!(
            c.line(),
            "- DARL leads: the paper 15 of 16, ours 1 of 1 (hopper gravity); not counted yet: \
             hopper none.\n"
        );
    }
}
