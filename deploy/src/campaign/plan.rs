//! The plan of a campaign: the runs still missing per comparison, robot and
//! setting, and their time estimated from the runs already done.
//!
//! Estimates: a reward-learning run takes the mean time of the finished runs of the
//! same robot and method; a transfer run the mean time per PPO round of the same
//! robot and method, times its `B`. Where the robot has no such run yet, the same
//! method on the other robots stands in, and for a reward-learning run that no robot
//! has made, the robot's learning runs of other methods of the same iterations and
//! settings (both counted as `rough`); where none of these exists, the run is counted
//! as `unestimated`. Times are those of the machine that
//! made the runs, at `nice`, beside whatever else ran.

use crate::compare::{CompareConfig, CompareRun, Missing, RunKind};
use anyhow::{Context, Result};
use serde::Serialize;
use std::collections::{BTreeMap, HashSet};
use std::path::{Path, PathBuf};

/// The first line of the plan block in a Markdown file.
pub const BEGIN: &str = "<!-- campaign plan: begin (darl campaign plan --write) -->";
/// Its last line.
pub const END: &str = "<!-- campaign plan: end -->";

/// What is missing, per comparison × robot × setting.
#[derive(Debug, Clone, Serialize)]
pub struct Plan {
    /// One row per comparison, robot and setting.
    pub rows: Vec<PlanRow>,
    /// Runs missing in all (each reward-learning run counted once, in the first row
    /// that needs it).
    pub missing_runs: usize,
    /// Their estimated seconds.
    pub estimate_s: f64,
    /// Runs estimated from other robots, or from other methods of the same robot.
    pub rough: usize,
    /// Runs with no estimate.
    pub unestimated: usize,
    /// Results made on mixed rewards ([`PlanRow::mixed`]), in all.
    pub mixed: usize,
    /// Results `--redo-mixed` would check and may make again ([`PlanRow::redo`]),
    /// in all.
    pub redo: usize,
    /// The estimated seconds of `--redo-mixed` ([`PlanRow::redo_s`]), in all.
    pub redo_s: f64,
}

/// One comparison on one robot and setting.
#[derive(Debug, Clone, Serialize)]
pub struct PlanRow {
    /// Comparison name.
    pub comparison: String,
    /// Robot task.
    pub task: String,
    /// Transfer setting.
    pub perturb: String,
    /// PPO rounds `B` of its transfer runs.
    pub transfer_rounds: u32,
    /// Seeds asked for.
    pub seeds: u64,
    /// Method × seed results there (transfer runs and transferred-policy evaluations).
    pub done: usize,
    /// Method × seed results asked for.
    pub wanted: usize,
    /// Reward-learning runs missing (not counted in an earlier row).
    pub learn: usize,
    /// Transfer runs missing.
    pub transfer: usize,
    /// Estimated seconds of the missing runs.
    pub estimate_s: f64,
    /// Missing runs with no estimate (not in `estimate_s`).
    pub unestimated: usize,
    /// The first missing runs, as `kind method sN`.
    pub next: Vec<String>,
    /// Results made whose method and seed were not all made on one recorded reward
    /// in the settings and comparisons that share it ([`super::reward_use`]):
    /// `darl campaign run --redo-mixed` makes them again.
    pub mixed: usize,
    /// Results that `--redo-mixed` would make again: those of a group not settled
    /// (mixed, or with results still to make) not made on the reward their method
    /// and seed have now, and all of such a group where that is to be learned
    /// (learned again with the same digest, they are kept).
    pub redo: usize,
    /// Their estimated seconds, with the rewards to learn; the unestimated runs not
    /// counted.
    pub redo_s: f64,
}

/// Run times of the finished runs.
#[derive(Debug, Default)]
struct History {
    /// (task, run name without its seed, e.g. `darl-i100`) → seconds of each finished
    /// reward-learning run: runs of other settings (iterations, η) are apart.
    learn: BTreeMap<(String, String), Vec<f64>>,
    /// (task, run name without its method and seed, e.g. `-i200`) → the same seconds:
    /// every method's learning of those iterations and settings on the robot.
    learn_by_shape: BTreeMap<(String, String), Vec<f64>>,
    /// (task, method) → seconds per PPO round of each finished transfer run.
    transfer: BTreeMap<(String, String), Vec<f64>>,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Estimate {
    Same(f64),
    Rough(f64),
    None,
}

impl History {
    fn gather(configs: &[(String, CompareConfig)]) -> Result<Self> {
        let mut h = History::default();
        let (mut seen_learn, mut seen_runs) = (HashSet::new(), HashSet::new());
        for (_, cfg) in configs {
            let mut learn_files = json_files(&cfg.out.join("learn"))?;
            if let Ok(rd) = std::fs::read_dir(&cfg.learn_dir) {
                learn_files.extend(rd.flatten().map(|e| e.path().join("learn.json")));
            }
            for f in learn_files.into_iter().filter(|f| f.exists()) {
                let v: serde_json::Value = crate::compare::read(&f)?;
                // GAIL-E's reward made from GAIL's run took no learning of its own.
                if v.get("derived_from").is_some() {
                    continue;
                }
                // Keyed as `of` looks it up: the run folder's name without its seed
                // (the ensemble's folder), so that other settings stay apart.
                let (Some(task), Some(run), Some(s)) = (
                    v["task"].as_str(),
                    v["ensemble"]
                        .as_str()
                        .and_then(|e| Path::new(e).parent()?.file_name()?.to_str())
                        .map(learn_key),
                    v["seconds"].as_f64(),
                ) else {
                    continue;
                };
                // A resumed run's seconds cover the rounds after its checkpoint only.
                let s = match (v["resumed_from"].as_f64(), v["rounds"].as_f64()) {
                    (Some(from), Some(rounds)) if from < rounds => s * rounds / (rounds - from),
                    _ => s,
                };
                // The same run is in its folder and copied into the result folder.
                if seen_learn.insert((v["ensemble"].to_string(), s.to_bits())) {
                    if let Some(shape) = v["algo"].as_str().and_then(|a| run.strip_prefix(a)) {
                        h.learn_by_shape
                            .entry((task.into(), shape.into()))
                            .or_default()
                            .push(s);
                    }
                    h.learn.entry((task.into(), run)).or_default().push(s);
                }
            }
            for f in json_files(&cfg.out.join("runs"))? {
                if !seen_runs.insert(f.clone()) {
                    continue;
                }
                let Some(method) = method_of(&f) else {
                    continue;
                };
                if method == crate::compare::TRANSFERRED {
                    continue;
                }
                let r: CompareRun = crate::compare::read(&f)?;
                // A resumed run's seconds are those of its last part only.
                let rounds = r.report.rounds_run.unwrap_or(r.report.rounds);
                if rounds > 0 && r.report.seconds > 0.0 {
                    h.transfer
                        .entry((r.report.task.clone(), method))
                        .or_default()
                        .push(r.report.seconds / rounds as f64);
                }
            }
        }
        Ok(h)
    }

    /// The mean of `(task, method)`; where the robot has none, the mean of the
    /// method on the other robots times the robot's factor: the geometric mean, over
    /// the methods both have, of this robot's mean over the others' (1 without one).
    fn estimate(
        map: &BTreeMap<(String, String), Vec<f64>>,
        task: &str,
        method: &str,
        scale: f64,
    ) -> Estimate {
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        if let Some(v) = map.get(&(task.to_string(), method.to_string())) {
            return Estimate::Same(mean(v) * scale);
        }
        let on_others = |m: &str| -> Option<f64> {
            let v: Vec<f64> = map
                .iter()
                .filter(|((t, mm), _)| mm == m && t != task)
                .flat_map(|(_, v)| v.iter().copied())
                .collect();
            (!v.is_empty()).then(|| mean(&v))
        };
        let Some(base) = on_others(method) else {
            return Estimate::None;
        };
        let ratios: Vec<f64> = map
            .iter()
            .filter(|((t, _), _)| t == task)
            .filter_map(|((_, m), v)| Some((mean(v) / on_others(m)?).ln()))
            .filter(|r| r.is_finite())
            .collect();
        let factor = if ratios.is_empty() {
            1.0
        } else {
            mean(&ratios).exp()
        };
        Estimate::Rough(base * factor * scale)
    }

    fn of(&self, cfg: &CompareConfig, job: &Missing) -> Estimate {
        let task = cfg.task.name();
        match job.kind {
            RunKind::Learn => {
                let run = job
                    .dir
                    .file_name()
                    .and_then(|n| n.to_str())
                    .map_or_else(|| job.method.clone(), learn_key);
                match Self::estimate(&self.learn, task, &run, 1.0) {
                    // A method the robot has not learned with yet: its other methods'
                    // runs of the same rounds and samples (the sim and PPO are most of
                    // a learning run's time; the discriminators differ less).
                    Estimate::None => run
                        .strip_prefix(job.method.as_str())
                        .and_then(|shape| {
                            self.learn_by_shape
                                .get(&(task.to_string(), shape.to_string()))
                        })
                        .map_or(Estimate::None, |v| {
                            Estimate::Rough(v.iter().sum::<f64>() / v.len() as f64)
                        }),
                    e => e,
                }
            }
            RunKind::Transfer => Self::estimate(
                &self.transfer,
                task,
                &job.method,
                cfg.transfer_rounds as f64,
            ),
            // 20 deterministic episodes: seconds.
            RunKind::Policy => Estimate::Same(0.0),
        }
    }
}

/// Estimates of single runs from the finished runs of a set of comparisons (what
/// the plan's rows add up), for a campaign deciding whether a block still fits.
#[derive(Debug)]
pub struct Estimator(History);

impl Estimator {
    /// From the finished runs that `configs`' folders hold.
    pub fn of(configs: &[(String, CompareConfig)]) -> Result<Self> {
        Ok(Self(History::gather(configs)?))
    }

    /// The estimated seconds of the block `todo` (runs of `cfg`), its unestimated
    /// learning and transfer runs counted as the mean of its estimated ones; `None`
    /// when none of them has an estimate. A transferred policy's evaluation (seconds,
    /// always estimated at 0) is left out of that mean.
    pub fn block_seconds(&self, cfg: &CompareConfig, todo: &[Missing]) -> Option<f64> {
        let runs: Vec<&Missing> = todo.iter().filter(|j| j.kind != RunKind::Policy).collect();
        let (secs, none) = runs
            .iter()
            .fold((0.0, 0), |(s, none), job| match self.0.of(cfg, job) {
                Estimate::Same(x) | Estimate::Rough(x) => (s + x, none),
                Estimate::None => (s, none + 1),
            });
        block_estimate(secs, runs.len(), none)
    }
}

/// A block's estimated seconds: `secs` for its estimated runs, and each of its
/// `none` unestimated runs of `len` counted as their mean; `None` when no run of it
/// has an estimate; `secs` for a block of no run.
fn block_estimate(secs: f64, len: usize, none: usize) -> Option<f64> {
    match len {
        0 => Some(secs),
        _ => (none < len).then(|| secs * len as f64 / (len - none) as f64),
    }
}

impl Plan {
    /// The plan of `configs` (labelled by comparison name), from what their result
    /// and run folders hold.
    pub fn of(configs: &[(String, CompareConfig)]) -> Result<Self> {
        Self::of_linked(configs, &[])
    }

    /// [`Plan::of`], with the comparisons of each pair in `links` sharing their
    /// rewards ([`super::Campaign::links`]).
    pub fn of_linked(
        configs: &[(String, CompareConfig)],
        links: &[(String, String)],
    ) -> Result<Self> {
        Self::of_rows(configs, links, |_, _| true)
    }

    /// [`Plan::of_linked`] with rows for the configurations `keep` takes only: the
    /// others still count as history for the estimates and as members of the reward
    /// groups (a selection sees the same mixed results and times as the whole plan).
    pub fn of_rows(
        configs: &[(String, CompareConfig)],
        links: &[(String, String)],
        keep: impl Fn(&str, &CompareConfig) -> bool,
    ) -> Result<Self> {
        let kept: Vec<&(String, CompareConfig)> =
            configs.iter().filter(|(n, c)| keep(n, c)).collect();
        let history = History::gather(configs)?;
        let groups = super::reward_use::Groups::of(configs, links)?;
        let mut learned_once: HashSet<PathBuf> = HashSet::new();
        let mut plan = Plan {
            rows: Vec::new(),
            missing_runs: 0,
            estimate_s: 0.0,
            rough: 0,
            unestimated: 0,
            mixed: 0,
            redo: 0,
            redo_s: 0.0,
        };
        for &(name, cfg) in &kept {
            let todo = crate::compare::missing(cfg)
                .with_context(|| format!("{name}: {} {}", cfg.task, cfg.perturb))?;
            let wanted = cfg.seeds as usize * cfg.methods().len();
            let results_missing = todo.iter().filter(|j| j.kind != RunKind::Learn).count();
            let mut row = PlanRow {
                comparison: name.clone(),
                task: cfg.task.name().into(),
                perturb: cfg.perturb.clone(),
                transfer_rounds: cfg.transfer_rounds,
                seeds: cfg.seeds,
                done: wanted.saturating_sub(results_missing),
                wanted,
                learn: 0,
                transfer: 0,
                estimate_s: 0.0,
                unestimated: 0,
                next: Vec::new(),
                mixed: groups.mixed_in(name, cfg).0,
                redo: 0,
                redo_s: 0.0,
            };
            for job in &todo {
                match job.kind {
                    RunKind::Learn if !learned_once.insert(job.dir.clone()) => continue,
                    RunKind::Learn => row.learn += 1,
                    RunKind::Transfer => row.transfer += 1,
                    RunKind::Policy => {}
                }
                match history.of(cfg, job) {
                    Estimate::Same(s) => row.estimate_s += s,
                    Estimate::Rough(s) => {
                        row.estimate_s += s;
                        plan.rough += 1;
                    }
                    Estimate::None => {
                        row.unestimated += 1;
                        plan.unestimated += 1;
                    }
                }
                if row.next.len() < 4 && job.kind != RunKind::Policy {
                    let kind = if job.kind == RunKind::Learn {
                        "learn"
                    } else {
                        "transfer"
                    };
                    row.next
                        .push(format!("{kind} {} s{}", job.method, job.seed));
                }
            }
            plan.missing_runs += row.learn + row.transfer;
            plan.mixed += row.mixed;
            plan.estimate_s += row.estimate_s;
            plan.rows.push(row);
        }
        // Then what --redo-mixed adds: the rewards the missing runs learn anyway are
        // counted above.
        for (&(name, cfg), row) in kept.iter().zip(plan.rows.iter_mut()) {
            for seed in 0..cfg.seeds {
                for r in super::reward_use::Redo::of(&groups, name, cfg, seed)? {
                    row.redo += 1;
                    for job in r.jobs(cfg) {
                        // Each reward's learning counted once, here or with the
                        // missing runs.
                        if job.kind == RunKind::Learn && !learned_once.insert(job.dir.clone()) {
                            continue;
                        }
                        if let Estimate::Same(s) | Estimate::Rough(s) = history.of(cfg, &job) {
                            row.redo_s += s;
                        }
                    }
                }
            }
            plan.redo += row.redo;
            plan.redo_s += row.redo_s;
        }
        Ok(plan)
    }

    /// The plan as a Markdown table with its totals.
    pub fn markdown(&self) -> String {
        let mut t = String::from(
            "| comparison | task | setting | B | seeds | results done | on mixed rewards | missing: learn / transfer | estimate | next |\n\
             |---|---|---|---|---|---|---|---|---|---|\n",
        );
        for r in &self.rows {
            t += &format!(
                "| {} | {} | {} | {} | {} | {}/{} | {} | {} / {} | {} | {} |\n",
                r.comparison,
                r.task,
                r.perturb,
                r.transfer_rounds,
                r.seeds,
                r.done,
                r.wanted,
                r.mixed,
                r.learn,
                r.transfer,
                r.estimate(),
                r.next.join(", ")
            );
        }
        t += &format!(
            "\n{} runs missing, about {} of machine time{}{}.\n",
            self.missing_runs,
            hours(self.estimate_s),
            if self.rough > 0 {
                format!(" ({} estimated from other robots or methods)", self.rough)
            } else {
                String::new()
            },
            if self.unestimated > 0 {
                format!(", plus {} runs of a kind not made yet", self.unestimated)
            } else {
                String::new()
            }
        );
        if self.mixed > 0 {
            t += &format!(
                "\n{} results were made on mixed rewards: their method and seed have results \
                 on more than one reward, or on one not recorded, in the settings that should \
                 share it.",
                self.mixed
            );
        }
        if self.redo > 0 {
            t += &format!(
                " `darl campaign run --redo-mixed` would make {} results again (those not made \
                 on the reward their method and seed have now, or may not have been): about {} \
                 more, with the rewards to learn again.",
                self.redo,
                hours(self.redo_s)
            );
        }
        if self.mixed + self.redo > 0 {
            t += "\n";
        }
        t
    }

    /// The plan for a terminal: the rows with something missing, then the totals.
    pub fn text(&self) -> String {
        let mut t = String::new();
        for r in self
            .rows
            .iter()
            .filter(|r| r.learn + r.transfer + r.mixed + r.redo > 0)
        {
            t += &format!(
                "{:<10} {:<12} {:<20} B {:<5} {:>3}/{:<3} done{}, missing {} learn + {} transfer, {}: {}\n",
                r.comparison,
                r.task,
                r.perturb,
                r.transfer_rounds,
                r.done,
                r.wanted,
                if r.mixed > 0 {
                    format!(" ({} on mixed rewards)", r.mixed)
                } else {
                    String::new()
                },
                r.learn,
                r.transfer,
                r.estimate(),
                r.next.join(", ")
            );
        }
        t += &format!(
            "plan: {} runs missing, ~{} ({} rough, {} unestimated){}\n",
            self.missing_runs,
            hours(self.estimate_s),
            self.rough,
            self.unestimated,
            match (self.mixed, self.redo) {
                (0, 0) => String::new(),
                (m, 0) => format!("; {m} results on mixed rewards"),
                (m, r) => format!(
                    "; {m} results on mixed rewards, {r} to make again with --redo-mixed (~{} more)",
                    hours(self.redo_s)
                ),
            }
        );
        t
    }

    /// Writes the plan block into the Markdown file `path`: between [`BEGIN`] and
    /// [`END`] where they are, else appended.
    pub fn write_into(&self, path: &Path) -> Result<()> {
        let old = match std::fs::read_to_string(path) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => String::new(),
            Err(e) => return Err(e).with_context(|| format!("reading {}", path.display())),
        };
        let block = format!("{BEGIN}\n{}{END}", self.markdown());
        let new = match (old.find(BEGIN), old.find(END)) {
            (Some(a), Some(b)) if a < b => format!("{}{block}{}", &old[..a], &old[b + END.len()..]),
            (None, None) => {
                let sep = if old.ends_with('\n') || old.is_empty() {
                    ""
                } else {
                    "\n"
                };
                format!("{old}{sep}{block}\n")
            }
            _ => anyhow::bail!(
                "{}: its plan markers are broken (want {BEGIN:?} before {END:?})",
                path.display()
            ),
        };
        let tmp = path.with_extension("md.tmp");
        std::fs::write(&tmp, new).with_context(|| format!("writing {}", tmp.display()))?;
        std::fs::rename(&tmp, path).with_context(|| format!("writing {}", path.display()))
    }
}

impl PlanRow {
    /// `46 min`, `46 min + 3 runs ?`, or `–` with nothing missing.
    fn estimate(&self) -> String {
        match (self.learn + self.transfer, self.unestimated) {
            (0, _) => "–".into(),
            (_, 0) => hours(self.estimate_s),
            (n, u) if n == u => format!("{u} runs ?"),
            (_, u) => format!("{} + {u} runs ?", hours(self.estimate_s)),
        }
    }
}

/// `3.2 h`, `45 min`, `12 s`.
pub(crate) fn hours(s: f64) -> String {
    if s >= 5400.0 {
        format!("{:.1} h", s / 3600.0)
    } else if s >= 60.0 {
        format!("{:.0} min", s / 60.0)
    } else {
        format!("{s:.0} s")
    }
}

/// A reward-learning run's folder name without its seed: `darl-i100-eta0-s2` →
/// `darl-i100-eta0`.
fn learn_key(name: &str) -> String {
    match name.rsplit_once("-s") {
        Some((head, seed)) if !seed.is_empty() && seed.bytes().all(|b| b.is_ascii_digit()) => {
            head.to_string()
        }
        _ => name.to_string(),
    }
}

/// `<method>-s<seed>.json` → method.
fn method_of(path: &Path) -> Option<String> {
    let stem = path.file_stem()?.to_str()?;
    let (m, seed) = stem.rsplit_once("-s")?;
    seed.parse::<u64>().ok()?;
    Some(m.to_string())
}

fn json_files(dir: &Path) -> Result<Vec<PathBuf>> {
    let rd = match std::fs::read_dir(dir) {
        Ok(rd) => rd,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(e).with_context(|| format!("listing {}", dir.display())),
    };
    let mut v: Vec<PathBuf> = rd
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    v.sort();
    Ok(v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_block_counts_its_unestimated_runs_as_the_mean_of_the_others() {
        assert_eq!(block_estimate(600.0, 4, 1), Some(800.0));
        assert_eq!(block_estimate(600.0, 4, 0), Some(600.0));
        assert_eq!(block_estimate(0.0, 3, 3), None);
        assert_eq!(
            block_estimate(0.0, 0, 0),
            Some(0.0),
            "a policy evaluation alone"
        );
        assert_eq!(
            (hours(7200.0), hours(600.0), hours(12.0)),
            (
                "2.0 h".to_string(),
                "10 min".to_string(),
                "12 s".to_string()
            )
        );
    }

    #[test]
    fn learning_runs_are_keyed_by_their_settings_not_their_seed() {
        assert_eq!(learn_key("darl-i100-eta0.1464-s2"), "darl-i100-eta0.1464");
        assert_eq!(learn_key("gail-i20-s0"), "gail-i20");
        assert_eq!(learn_key("odd-name"), "odd-name");
    }

    #[test]
    fn run_file_names_give_their_method() {
        assert_eq!(
            method_of(Path::new("r/gail-e-s2.json")).as_deref(),
            Some("gail-e")
        );
        assert_eq!(
            method_of(Path::new("r/transferred_policy-s0.json")).as_deref(),
            Some("transferred_policy")
        );
        assert_eq!(method_of(Path::new("r/summary.json")), None);
    }

    #[test]
    fn a_missing_reward_is_estimated_from_the_learning_runs_of_its_settings() {
        // The committed records of results/transfer/hopper-gravity/learn.
        let root = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/.."));
        let cfg = CompareConfig {
            algos: vec![darl_learner::Algo::Gail],
            seeds: 3,
            transfer_rounds: 100,
            learn_dir: root.join("no-such-learn-dir"),
            runs_dir: root.join("no-such-runs-dir"),
            ..CompareConfig::hopper_gravity_for_test(&root.join("results/transfer/hopper-gravity"))
        };
        let h = History::gather(&[("fig3".into(), cfg.clone())]).expect("gather");
        let job = |dir: &str| Missing {
            kind: RunKind::Learn,
            method: "gail".into(),
            seed: 1,
            dir: PathBuf::from(dir),
        };
        assert!(
            matches!(h.of(&cfg, &job("runs/compare/hopper-learn/gail-i100-s1")), Estimate::Same(s) if s > 10.0),
            "{h:?}"
        );
        // Other settings are other runs: no estimate from these.
        assert_eq!(
            h.of(&cfg, &job("runs/compare/hopper-learn/gail-i100-gp10-s1")),
            Estimate::None
        );
        // A method not learned on any robot: the other methods' runs of its
        // iterations and settings on this one, as a rough estimate.
        let Estimate::Same(gail) = h.of(&cfg, &job("runs/compare/hopper-learn/gail-i100-s1"))
        else {
            panic!("{h:?}")
        };
        let gail_b = Missing {
            method: "gail-b".into(),
            ..job("runs/compare/hopper-learn/gail-b-i100-s1")
        };
        let shape = &h.learn_by_shape[&("hopper".to_string(), "-i100".to_string())];
        let mean = shape.iter().sum::<f64>() / shape.len() as f64;
        assert!(shape.len() > 1 && mean != gail, "{shape:?}");
        assert_eq!(h.of(&cfg, &gail_b), Estimate::Rough(mean));
        let gail_b_other = Missing {
            method: "gail-b".into(),
            ..job("runs/compare/hopper-learn/gail-b-i7-s1")
        };
        assert_eq!(h.of(&cfg, &gail_b_other), Estimate::None);
    }

    #[test]
    fn estimates_prefer_the_same_robot_then_fall_back_to_the_others() {
        let mut m = BTreeMap::new();
        m.insert(("hopper".to_string(), "darl".to_string()), vec![1.0, 3.0]);
        m.insert(("ant".to_string(), "darl".to_string()), vec![10.0]);
        assert_eq!(
            History::estimate(&m, "hopper", "darl", 100.0),
            Estimate::Same(200.0)
        );
        assert_eq!(
            History::estimate(&m, "walker2d", "darl", 1.0),
            Estimate::Rough(14.0 / 3.0)
        );
        assert_eq!(History::estimate(&m, "hopper", "vail", 1.0), Estimate::None);
    }

    #[test]
    fn the_plan_block_replaces_itself_and_keeps_the_rest() {
        let dir = std::env::temp_dir().join(format!("darl-plan-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("tmp");
        let md = dir.join("README.md");
        std::fs::write(&md, "# Results\n\nintro\n").expect("write");
        let plan = |n| Plan {
            rows: Vec::new(),
            missing_runs: n,
            estimate_s: 60.0 * n as f64,
            rough: 0,
            unestimated: 0,
            mixed: 0,
            redo: 0,
            redo_s: 0.0,
        };
        plan(3).write_into(&md).expect("append");
        std::fs::write(
            &md,
            std::fs::read_to_string(&md).expect("read") + "\n## After\n",
        )
        .expect("write");
        plan(7).write_into(&md).expect("replace");
        let text = std::fs::read_to_string(&md).expect("read");
        assert!(text.starts_with("# Results\n\nintro\n"), "{text}");
        assert!(
            text.contains("7 runs missing, about 7 min") && !text.contains("3 runs"),
            "{text}"
        );
        assert!(text.ends_with("## After\n"), "{text}");
        assert_eq!(text.matches(BEGIN).count(), 1);
        std::fs::write(&md, format!("{END}\n{BEGIN}\n")).expect("write");
        assert!(plan(1).write_into(&md).is_err());
        let _ = std::fs::remove_dir_all(&dir);
    }
}
