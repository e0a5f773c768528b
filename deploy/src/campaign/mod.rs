//! `darl campaign`: many comparisons from one TOML file, run seed by seed so that an
//! interrupted campaign has covered every comparison evenly, with a plan of what is
//! still missing and the reports of the paper's Table 1 and Fig. 3.
//!
//! A campaign is a list of [`Comparison`]s, each a set of `darl compare` runs
//! (robots × transfer settings × methods × seeds at one `B`). All comparisons of a
//! robot share its learned rewards (`<runs>/<task>-learn`): one reward per (robot,
//! method, seed) serves every setting and every `B`. Whether results were made on one
//! reward is checked within a comparison and the comparisons linked to it (a scale
//! check and its baseline, [`reward_use`]); Table 1 and Fig. 3 are checked apart, so
//! after a lost reward is learned again, one may stand on the earlier reward and the
//! other on the new one. Everything resumes: rerunning
//! makes only what is missing ([`plan`] lists it), and an interrupted run goes on
//! from its newest checkpoint.

pub mod paper;
pub mod plan;
pub mod report;
pub mod reward_use;

use crate::compare::{Budget, CompareConfig, CompareScale};
use anyhow::{Context, Result};
use darl_learner::Algo;
use darl_sim::Task;
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// A campaign file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Campaign {
    /// Folder of the reports: `<name>.md`, `<name>.json` and, for a return grid,
    /// `<name>.png`.
    pub report_dir: PathBuf,
    /// A Markdown file whose plan block `darl campaign plan --write` (and `run`,
    /// after every batch) keeps current; the block goes between the two marker lines
    /// [`plan::BEGIN`] and [`plan::END`], or at the end the first time.
    #[serde(default)]
    pub plan_in: Option<PathBuf>,
    /// Folder of the run folders: learned rewards in `<runs>/<task>-learn`, transfer
    /// runs in `<runs>/<task>-<perturb>-paper-b<B>`.
    #[serde(default = "default_runs")]
    pub runs: PathBuf,
    /// Size of every run: small (10,000-sample rounds, the paper's) or tiny (tests).
    #[serde(default = "default_scale")]
    pub scale: CompareScale,
    /// The comparisons, in the order each seed runs them.
    #[serde(rename = "comparison")]
    pub comparisons: Vec<Comparison>,
    /// This machine's share of the runs (`--share k/n`, not in the file).
    #[serde(skip)]
    pub share: Option<crate::compare::Share>,
}

fn default_runs() -> PathBuf {
    PathBuf::from("runs/compare")
}

fn default_scale() -> CompareScale {
    CompareScale::Small
}

/// One comparison: every robot × setting of it at one `B`, paper budget.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Comparison {
    /// Name, unique in the file; names the report files.
    pub name: String,
    /// What its report shows.
    pub report: ReportKind,
    /// Robots.
    pub tasks: Vec<Task>,
    /// Transfer settings: none, gravity, dof_damping, gravity+dof_damping.
    pub perturbs: Vec<String>,
    /// Methods by name (darl, gail, gail-b, gail-dac, gail-e, vail, airl-sa, airl-so);
    /// the oracle and the transferred policy always join.
    pub methods: Vec<String>,
    /// Seeds 0..seeds.
    pub seeds: u64,
    /// PPO rounds `B` of every transfer run.
    pub transfer_rounds: u32,
    /// Result folders: `<out>/<task>-<perturb>/` (summary and per-run JSON).
    pub out: PathBuf,
    /// For `report = "scale"`: the comparison at the smaller `B` to set beside it.
    #[serde(default)]
    pub baseline: Option<String>,
    /// For `report = "return-grid"`: the paper's figure whose claims it checks,
    /// `fig3` (the default) or `humanoid` (the Humanoid figure and its consistency
    /// table; its tasks must be `["humanoid"]`).
    #[serde(default)]
    pub figure: paper::Figure,
    /// `methods`, parsed (derived in [`Campaign::validate`]).
    #[serde(skip)]
    pub algos: Vec<Algo>,
}

/// The report of a comparison.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ReportKind {
    /// Reward consistency per robot and method, the paper's values beside (Table 1).
    RcTable,
    /// Normalized final return per task and method, as bars (Fig. 3), with the
    /// counts of tasks where DARL is the best learned reward and beats the
    /// transferred policy.
    ReturnGrid,
    /// RC and final return against the `baseline` comparison's, seed by seed.
    Scale,
}

impl Campaign {
    /// Reads and validates `path`.
    pub fn load(path: &Path) -> Result<Self> {
        let text =
            std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
        let mut c: Campaign =
            toml::from_str(&text).with_context(|| format!("parsing {}", path.display()))?;
        c.validate()
            .with_context(|| format!("checking {}", path.display()))?;
        Ok(c)
    }

    /// Checks names, sizes and references, and parses the methods.
    pub fn validate(&mut self) -> Result<()> {
        anyhow::ensure!(!self.comparisons.is_empty(), "no [[comparison]]");
        anyhow::ensure!(
            self.scale != CompareScale::Paper,
            "scale = \"paper\" sets B by itself; use \"small\" (10,000-sample rounds) and \
             each comparison's transfer_rounds"
        );
        let names: Vec<String> = self.comparisons.iter().map(|c| c.name.clone()).collect();
        for (i, c) in self.comparisons.iter_mut().enumerate() {
            let n = &c.name;
            anyhow::ensure!(
                !n.is_empty()
                    && n.chars()
                        .all(|ch| ch.is_ascii_alphanumeric() || "-_".contains(ch)),
                "comparison {i}: name {n:?} must be letters, digits, - or _"
            );
            anyhow::ensure!(!names[..i].contains(n), "two comparisons are named {n:?}");
            anyhow::ensure!(c.seeds >= 1, "{n}: seeds must be at least 1");
            anyhow::ensure!(
                c.transfer_rounds >= 2,
                "{n}: transfer_rounds must be at least 2 (RC compares consecutive rounds)"
            );
            anyhow::ensure!(!c.tasks.is_empty(), "{n}: tasks is empty");
            anyhow::ensure!(!c.perturbs.is_empty(), "{n}: perturbs is empty");
            // Each setting by its canonical name (`dof_damping+gravity` is
            // `gravity+dof_damping`), so that one setting has one folder.
            for p in c.perturbs.iter_mut() {
                let parsed = p
                    .trim()
                    .parse::<darl_sim::Perturb>()
                    .map_err(|e| anyhow::anyhow!("{n}: perturb {p:?}: {e}"))?;
                *p = parsed.to_string();
            }
            c.algos = c
                .methods
                .iter()
                .map(|m| m.parse::<Algo>().map_err(|e| anyhow::anyhow!("{n}: {e}")))
                .collect::<Result<_>>()?;
            anyhow::ensure!(!c.algos.is_empty(), "{n}: methods is empty");
            let dup = |v: &[String]| {
                v.iter()
                    .enumerate()
                    .find(|(i, x)| v[..*i].contains(x))
                    .map(|(_, x)| x.clone())
            };
            let methods: Vec<String> = c.algos.iter().map(|a| a.name().to_string()).collect();
            let tasks: Vec<String> = c.tasks.iter().map(|t| t.name().to_string()).collect();
            for (what, v) in [
                ("method", &methods),
                ("setting", &c.perturbs),
                ("task", &tasks),
            ] {
                if let Some(x) = dup(v) {
                    anyhow::bail!("{n}: {what} {x:?} is listed twice");
                }
            }
            match (c.report, &c.baseline) {
                (ReportKind::Scale, None) => {
                    anyhow::bail!("{n}: a scale report needs baseline = \"<comparison>\"")
                }
                (ReportKind::Scale, Some(b)) => anyhow::ensure!(
                    names.contains(b) && b != n,
                    "{n}: baseline {b:?} is not another comparison of the file"
                ),
                (_, Some(_)) => anyhow::bail!("{n}: baseline is for report = \"scale\" only"),
                (_, None) => {}
            }
            match (c.report, c.figure) {
                (_, paper::Figure::Fig3) => {}
                (ReportKind::ReturnGrid, paper::Figure::Humanoid) => anyhow::ensure!(
                    c.tasks.iter().all(|t| t.name() == "humanoid"),
                    "{n}: figure = \"humanoid\" is the paper's Humanoid figure: tasks = [\"humanoid\"]"
                ),
                (_, f) => anyhow::bail!("{n}: figure = {f:?} is for report = \"return-grid\" only"),
            }
        }
        // Two comparisons with the same robot, setting and B would share one folder of
        // transfer runs: one would retrain the other's runs, or count them twice.
        let mut seen: Vec<(String, String, u32, &str)> = Vec::new();
        for c in &self.comparisons {
            for t in &c.tasks {
                for p in &c.perturbs {
                    let key = (t.name().to_string(), p.clone(), c.transfer_rounds);
                    if let Some(other) = seen.iter().find(|k| {
                        (k.0.as_str(), k.1.as_str(), k.2) == (key.0.as_str(), key.1.as_str(), key.2)
                    }) {
                        anyhow::bail!(
                            "{} and {} both run {} {} at B = {}: give it to one of them",
                            other.3,
                            c.name,
                            key.0,
                            key.1,
                            key.2
                        );
                    }
                    seen.push((key.0, key.1, key.2, &c.name));
                }
            }
        }
        Ok(())
    }

    /// The comparison named `name`.
    pub fn comparison(&self, name: &str) -> Result<&Comparison> {
        self.comparisons
            .iter()
            .find(|c| c.name == name)
            .ok_or_else(|| anyhow::anyhow!("no comparison named {name:?}"))
    }

    /// The `darl compare` configuration of `c` on one robot and setting, over seeds
    /// `0..seeds`.
    pub fn compare_config(
        &self,
        c: &Comparison,
        task: Task,
        perturb: &str,
        seeds: u64,
        command: &str,
    ) -> CompareConfig {
        let b = c.transfer_rounds;
        CompareConfig {
            task,
            perturb: perturb.to_string(),
            algos: c.algos.clone(),
            seeds,
            scale: self.scale,
            budget: Budget::Paper,
            transfer_rounds: b,
            overrides: Default::default(),
            demos: crate::demos::shipped(task),
            out: c.out.join(format!("{task}-{perturb}")),
            learn_dir: self.runs.join(format!("{task}-learn")),
            runs_dir: self
                .runs
                .join(format!("{task}-{perturb}-{}-b{b}", Budget::Paper)),
            command: command.to_string(),
            prune: true,
            share: self.share,
        }
    }

    /// The pairs of comparisons whose results share rewards: each scale check and
    /// its baseline.
    pub fn links(&self) -> Vec<(String, String)> {
        self.comparisons
            .iter()
            .filter_map(|c| Some((c.name.clone(), c.baseline.clone()?)))
            .collect()
    }

    /// Every comparison's configurations at its full seeds, labelled by its name.
    pub fn all_configs(&self, command: &str) -> Vec<(String, CompareConfig)> {
        let mut v = Vec::new();
        for c in &self.comparisons {
            for &task in &c.tasks {
                for p in &c.perturbs {
                    v.push((
                        c.name.clone(),
                        self.compare_config(c, task, p, c.seeds, command),
                    ));
                }
            }
        }
        v
    }
}

/// Which part of a campaign `run` makes and `plan` shows: empty lists take everything.
#[derive(Debug, Clone, Default)]
pub struct Select {
    /// Comparisons by name.
    pub comparisons: Vec<String>,
    /// Robots.
    pub tasks: Vec<Task>,
}

impl Select {
    /// The chosen comparisons, in the file's order; an unknown name, or a robot that
    /// none of them has, is an error (a typo would otherwise make nothing).
    pub fn comparisons<'a>(&self, campaign: &'a Campaign) -> Result<Vec<&'a Comparison>> {
        for name in &self.comparisons {
            campaign.comparison(name)?;
        }
        let chosen: Vec<&Comparison> = campaign
            .comparisons
            .iter()
            .filter(|c| self.takes_comparison(&c.name))
            .collect();
        for t in &self.tasks {
            anyhow::ensure!(
                chosen.iter().any(|c| c.tasks.contains(t)),
                "no chosen comparison has robot {}",
                t.name()
            );
        }
        Ok(chosen)
    }

    /// Whether the comparison named `name` is chosen.
    pub fn takes_comparison(&self, name: &str) -> bool {
        self.comparisons.is_empty() || self.comparisons.iter().any(|c| c == name)
    }

    /// Whether runs of robot `task` are made.
    pub fn takes(&self, task: Task) -> bool {
        self.tasks.is_empty() || self.tasks.contains(&task)
    }

    /// Whether the configuration `cfg` of comparison `name` is chosen (its
    /// comparison and its robot).
    pub fn keeps(&self, name: &str, cfg: &CompareConfig) -> bool {
        self.takes_comparison(name) && self.takes(cfg.task)
    }
}

/// Runs what is missing, seed by seed: seed 0 of every comparison (in file order),
/// then seed 1, ...; `select` restricts it to some comparisons and robots. The plan block of
/// `plan_in` is rewritten after every robot × setting. A comparison that fails is
/// reported and the rest go on; the result is then an error naming every failure.
///
/// With `stop_after`, a block (one comparison, robot, setting and seed) is started
/// only if the runs done so far estimate that it ends within `stop_after` of the
/// campaign's start; one that would not is skipped, and a shorter block after it may
/// still fill the time left (a block without an estimate starts only while none has
/// been skipped). For machines whose run folders, or allocations, end at
/// a known time: a run cut off there is lost.
///
/// With `redo_mixed`, a block also makes again its results whose group (the
/// results of its robot, method and seed in every setting and linked comparison,
/// [`reward_use`]) is not settled (mixes rewards, or has results still to make) and
/// that were not made on the reward their method and seed have now (learned first
/// where it is not there); the old results are kept aside
/// ([`crate::compare::set_aside`]).
pub fn run(
    campaign: &Campaign,
    select: &Select,
    progress: bool,
    stop_after: Option<std::time::Duration>,
    redo_mixed: bool,
    command: &str,
) -> Result<()> {
    let t0 = std::time::Instant::now();
    let chosen = select.comparisons(campaign)?;
    let max_seeds = chosen.iter().map(|c| c.seeds).max().unwrap_or(0);
    let p = plan::Plan::of_linked(&campaign.all_configs(command), &campaign.links())?;
    crate::say_text(&p.text());
    if crate::COMMIT.ends_with("-dirty") {
        tracing::warn!(
            commit = crate::COMMIT,
            "this binary was built from uncommitted code: its runs will name {} and no \
             commit reproduces them; build from a commit for results you keep",
            crate::COMMIT
        );
    }
    let mut failed = Vec::new();
    let mut skipped = 0usize;
    for n in 1..=max_seeds {
        for c in chosen.iter().filter(|c| c.seeds >= n) {
            for &task in c.tasks.iter().filter(|&&t| select.takes(t)) {
                for perturb in &c.perturbs {
                    let cfg = campaign.compare_config(c, task, perturb, n, command);
                    // Groups over the whole campaign (a scale check's baseline shares its
                    // rewards whether or not it is chosen); the selection picks blocks.
                    let redo = match redo_mixed
                        .then(|| {
                            let all = campaign.all_configs(command);
                            let groups = reward_use::Groups::of(&all, &campaign.links())?;
                            reward_use::Redo::of(&groups, &c.name, &cfg, n - 1)
                        })
                        .transpose()
                    {
                        Ok(r) => r.unwrap_or_default(),
                        Err(e) => {
                            let what = format!("{}: {task} {perturb}, seed {}", c.name, n - 1);
                            crate::say!(
                                "campaign: {what}: checking its rewards failed: {e:#}; going on"
                            );
                            failed.push(format!("{what}: {e:#}"));
                            continue;
                        }
                    };
                    let todo = crate::compare::missing(&cfg)?;
                    if todo.is_empty() && redo.is_empty() {
                        continue;
                    }
                    // What the block makes, each reward learned once.
                    let mut jobs = todo.clone();
                    for job in redo.iter().flat_map(|r| r.jobs(&cfg)) {
                        if !jobs.iter().any(|j| j.kind == job.kind && j.dir == job.dir) {
                            jobs.push(job);
                        }
                    }
                    let estimate = plan::Estimator::of(&campaign.all_configs(command))?
                        .block_seconds(&cfg, &jobs);
                    if let Some(limit) = stop_after {
                        match estimate {
                            Some(s) if !fits(t0.elapsed(), s, limit) => {
                                crate::say!(
                                    "campaign: skipping {} {task} {perturb} seed {}: its {} \
                                     runs take about {:.0} min, and {:.0} min of --stop-after are left",
                                    c.name,
                                    n - 1,
                                    jobs.len(),
                                    s / 60.0,
                                    limit.saturating_sub(t0.elapsed()).as_secs_f64() / 60.0
                                );
                                skipped += 1;
                                continue;
                            }
                            Some(_) => {}
                            // Once time has run short, a block of unknown length could
                            // run far past the limit: skipped too.
                            None if skipped > 0 => {
                                crate::say!(
                                    "campaign: skipping {} {task} {perturb} seed {}: no estimate \
                                     yet, and blocks before it did not fit",
                                    c.name,
                                    n - 1
                                );
                                skipped += 1;
                                continue;
                            }
                            None => crate::say!(
                                "campaign: {} {task} {perturb} seed {} has no estimate yet: \
                                 starting it despite --stop-after",
                                c.name,
                                n - 1
                            ),
                        }
                    }
                    crate::say!(
                        "campaign: {} {task} {perturb} seed {}: {} runs{}{}",
                        c.name,
                        n - 1,
                        jobs.len(),
                        estimate.map_or(String::new(), |s| format!(
                            ", about {} by the runs done (until about {} UTC)",
                            plan::hours(s),
                            clock_after(s)
                        )),
                        if redo.is_empty() {
                            String::new()
                        } else {
                            format!(
                                " ({} results to check against the reward there now)",
                                redo.len()
                            )
                        }
                    );
                    // One failed comparison does not stop the others; the campaign
                    // ends with the list of what failed. Each stale result is set aside
                    // just before it is made again (with the first, what is missing), so
                    // that a campaign stopped mid-block lacks one result at most.
                    let made = if redo.is_empty() {
                        crate::compare::run(&cfg, progress).map(|_| ())
                    } else {
                        redo.iter().try_for_each(|r| {
                            r.set_aside_if_stale(&cfg, progress)?;
                            crate::compare::run(&cfg, progress).map(|_| ())
                        })
                    };
                    if let Err(e) = made {
                        // Ctrl-C or SIGTERM ends the whole campaign, not one comparison.
                        if crate::launch::Interrupted::is_in(&e) {
                            return Err(e.context("campaign stopped"));
                        }
                        let what = format!("{}: {task} {perturb}, seeds 0..{n}", c.name);
                        crate::say!("campaign: {what} failed: {e:#}; going on with the rest");
                        failed.push(format!("{what}: {e:#}"));
                    }
                    if let Some(readme) = &campaign.plan_in {
                        plan::Plan::of_linked(&campaign.all_configs(command), &campaign.links())?
                            .write_into(readme)?;
                    }
                }
            }
        }
    }
    if skipped > 0 {
        crate::say!(
            "campaign: {skipped} block(s) skipped: they would not have ended within --stop-after"
        );
    }
    anyhow::ensure!(
        failed.is_empty(),
        "{} comparison(s) failed:\n{}",
        failed.len(),
        failed.join("\n")
    );
    Ok(())
}

/// The UTC time of day `secs` from now, `HH:MM`.
fn clock_after(secs: f64) -> String {
    let now = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64());
    let minute = ((now + secs.max(0.0)) / 60.0) as u64 % (24 * 60);
    format!("{:02}:{:02}", minute / 60, minute % 60)
}

/// Whether a block estimated at `secs`, started `elapsed` into the campaign, ends
/// within `limit` of its start.
fn fits(elapsed: std::time::Duration, secs: f64, limit: std::time::Duration) -> bool {
    elapsed.as_secs_f64() + secs <= limit.as_secs_f64()
}

/// A duration as `90m`, `2h`, `1h30m` or `45s`.
pub fn parse_duration(text: &str) -> Result<std::time::Duration> {
    let bad = || anyhow::anyhow!("{text:?} is not a duration: write e.g. 90m, 2h, 1h30m or 45s");
    let (mut total, mut digits) = (0u64, String::new());
    for ch in text.trim().chars() {
        match ch {
            '0'..='9' => digits.push(ch),
            'h' | 'm' | 's' => {
                let n: u64 = digits.parse().map_err(|_| bad())?;
                let unit = match ch {
                    'h' => 3600,
                    'm' => 60,
                    _ => 1,
                };
                total = n
                    .checked_mul(unit)
                    .and_then(|x| total.checked_add(x))
                    .ok_or_else(bad)?;
                digits.clear();
            }
            _ => return Err(bad()),
        }
    }
    anyhow::ensure!(digits.is_empty() && total > 0, bad());
    Ok(std::time::Duration::from_secs(total))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn durations_parse_and_bad_ones_are_refused() {
        let d = |t: &str| parse_duration(t).map(|d| d.as_secs()).ok();
        assert_eq!(d("90m"), Some(5400));
        assert_eq!(d("2h"), Some(7200));
        assert_eq!(d("1h30m"), Some(5400));
        assert_eq!(d(" 45s "), Some(45));
        for bad in ["", "90", "m", "1.5h", "-3m", "0m", "3d", "1h 30m"] {
            assert_eq!(d(bad), None, "{bad:?}");
        }
    }

    #[test]
    fn a_block_starts_only_if_its_estimate_ends_within_the_limit() {
        use std::time::Duration;
        let limit = Duration::from_secs(3600);
        // 10 min done, a 40-minute block fits, a 51-minute one does not.
        assert!(fits(Duration::from_secs(600), 2400.0, limit));
        assert!(!fits(Duration::from_secs(600), 3060.0, limit));
    }

    const FILE: &str = r#"
report_dir = "res"
[[comparison]]
name = "table1"
report = "rc-table"
tasks = ["hopper", "ant"]
perturbs = ["gravity"]
methods = ["darl", "gail-b"]
seeds = 3
transfer_rounds = 200
out = "res/table1"
[[comparison]]
name = "scale"
report = "scale"
baseline = "table1"
tasks = ["hopper"]
perturbs = ["gravity"]
methods = ["darl"]
seeds = 1
transfer_rounds = 1000
out = "res/scale"
"#;

    fn parse(text: &str) -> Result<Campaign> {
        let mut c: Campaign = toml::from_str(text)?;
        c.validate()?;
        Ok(c)
    }

    #[test]
    fn a_campaign_expands_into_compare_configs_that_share_learned_rewards() {
        let c = parse(FILE).expect("valid");
        assert_eq!(c.comparisons[0].algos, vec![Algo::Darl, Algo::GailB]);
        let all = c.all_configs("cmd");
        assert_eq!(all.len(), 3);
        let (name, ant) = &all[1];
        assert_eq!(name, "table1");
        assert_eq!(ant.out, PathBuf::from("res/table1/ant-gravity"));
        assert_eq!(
            ant.runs_dir,
            PathBuf::from("runs/compare/ant-gravity-paper-b200")
        );
        assert_eq!(ant.seeds, 3);
        // One learned reward per robot, method and seed, whatever the comparison.
        assert_eq!(all[0].1.learn_dir, all[2].1.learn_dir);
        assert_eq!(
            all[0].1.learn_run(Algo::Darl, 0).expect("name"),
            all[2].1.learn_run(Algo::Darl, 0).expect("name")
        );
        assert_ne!(all[0].1.runs_dir, all[2].1.runs_dir);
    }

    #[test]
    fn a_selection_takes_comparisons_and_robots_and_refuses_what_matches_nothing() {
        let c = parse(FILE).expect("valid");
        let (ant_task, hopper): (Task, Task) = (
            "ant".parse().expect("ant"),
            "hopper".parse().expect("hopper"),
        );
        let all = Select::default();
        assert_eq!(all.comparisons(&c).expect("all").len(), 2);
        assert!(all.takes(ant_task) && all.takes(hopper));
        let ant = Select {
            comparisons: vec!["table1".into()],
            tasks: vec![ant_task],
        };
        let chosen = ant.comparisons(&c).expect("table1 has ant");
        assert_eq!(chosen.len(), 1);
        assert_eq!(chosen[0].name, "table1");
        assert!(ant.takes(ant_task) && !ant.takes(hopper));
        // The scale comparison has no Ant: choosing both is an error, not nothing.
        let none = Select {
            comparisons: vec!["scale".into()],
            tasks: vec![ant_task],
        };
        let e = none.comparisons(&c).expect_err("scale has no ant");
        assert!(
            e.to_string().contains("no chosen comparison has robot ant"),
            "{e}"
        );
        let typo = Select {
            comparisons: vec!["tabel1".into()],
            tasks: vec![],
        };
        assert!(typo.comparisons(&c).is_err());
        // The plan's view: table1's Ant row only.
        let kept = |s: &Select| -> Vec<(String, Task)> {
            c.all_configs("cmd")
                .into_iter()
                .filter(|(n, cfg)| s.keeps(n, cfg))
                .map(|(n, cfg)| (n, cfg.task))
                .collect()
        };
        assert_eq!(kept(&ant), [("table1".to_string(), ant_task)]);
        assert_eq!(kept(&all).len(), 3);
    }

    #[test]
    fn settings_get_their_canonical_names() {
        let c = parse(&FILE.replace(
            "perturbs = [\"gravity\"]\nmethods = [\"darl\"]",
            "perturbs = [\" dof_damping+gravity\"]\nmethods = [\"darl\"]",
        ))
        .expect("valid");
        assert_eq!(c.comparisons[1].perturbs, vec!["gravity+dof_damping"]);
    }

    #[test]
    fn bad_campaign_files_are_refused_with_the_reason() {
        let cases = [
            (
                FILE.replace("\"gail-b\"", "\"gial\""),
                "unknown algo 'gial'",
            ),
            (
                FILE.replace("baseline = \"table1\"", "baseline = \"nope\""),
                "baseline \"nope\"",
            ),
            (
                FILE.replace("name = \"scale\"", "name = \"table1\""),
                "two comparisons",
            ),
            (
                FILE.replace("seeds = 1", "seeds = 0"),
                "seeds must be at least 1",
            ),
            (
                FILE.replace(
                    "[\"gravity\"]\nmethods = [\"darl\"]",
                    "[\"gravity\", \"wind\"]\nmethods = [\"darl\"]",
                ),
                "perturb \"wind\"",
            ),
            (FILE.replace("report_dir", "reprot_dir"), "unknown field"),
            (
                FILE.replace("baseline = \"table1\"\n", ""),
                "needs baseline",
            ),
            (
                FILE.replace(
                    "out = \"res/table1\"",
                    "out = \"res/table1\"\nfigure = \"humanoid\"",
                ),
                "is for report = \"return-grid\" only",
            ),
            (
                FILE.replace(
                    "report = \"rc-table\"",
                    "report = \"return-grid\"\nfigure = \"humanoid\"",
                ),
                "tasks = [\"humanoid\"]",
            ),
            (
                FILE.replace(
                    "out = \"res/table1\"",
                    "out = \"res/table1\"\nfigure = \"fig4\"",
                ),
                "unknown variant",
            ),
        ];
        for (text, want) in cases {
            let e = format!("{:#}", parse(&text).expect_err(want));
            assert!(e.contains(want), "{want}: {e}");
        }
    }
}
