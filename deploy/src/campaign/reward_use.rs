//! One reward per robot, method and seed: which reward each result was made on, and
//! the groups of results that should share one but do not.
//!
//! A group is the results of one robot, method and seed over every setting of a
//! comparison and of the comparisons linked to it (a scale check and its baseline
//! compare one reward at two `B`). The campaign shares one learned reward among a
//! group's results, but a reward lost with its machine's `runs/` and learned again
//! by another binary or CPU is another reward, and results written before digests
//! were recorded name none: such a group mixes rewards, or may. `darl campaign plan`
//! counts those results and `darl campaign run --redo-mixed` makes them again on the
//! reward their method and seed have now.
//!
//! The transferred policy is a method of its own here: its results share one GAIL
//! learning run (its digest names the run) across the settings, as GAIL's results
//! share one, whether or not the two are the same run.

use crate::compare::{CompareConfig, Missing, RewardUsed, RunKind, TRANSFERRED};
use anyhow::Result;
use darl_learner::Algo;
use std::collections::BTreeMap;

/// One result of a group.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Member {
    /// Its comparison.
    pub comparison: String,
    /// Its method.
    pub method: String,
    /// Its transfer setting.
    pub perturb: String,
    /// The reward it was made on.
    pub used: RewardUsed,
}

/// The results of one robot, method and seed that share a reward.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Group {
    /// One per comparison and setting.
    pub members: Vec<Member>,
}

impl Group {
    fn made(&self) -> impl Iterator<Item = &Member> {
        self.members
            .iter()
            .filter(|m| m.used != RewardUsed::Missing)
    }

    /// Whether the results made so far were all made on one recorded reward (a
    /// group of one result has nothing to agree with).
    pub fn agrees(&self) -> bool {
        if self.members.len() <= 1 {
            return true;
        }
        let mut made = self.made();
        match made.next() {
            None => true,
            Some(first) => {
                matches!(first.used, RewardUsed::Recorded(_)) && made.all(|m| m.used == first.used)
            }
        }
    }

    /// Whether every result is made and all on one recorded reward: nothing to redo.
    pub fn settled(&self) -> bool {
        self.agrees() && self.made().count() == self.members.len()
    }

    /// The results made that a disagreement puts in doubt: all of them where the
    /// group does not agree, none where it does.
    pub fn mixed(&self) -> usize {
        if self.agrees() {
            0
        } else {
            self.made().count()
        }
    }
}

/// `(component, task, method, seed)`: a component is a set of linked comparisons.
type Key = (usize, String, String, u64);

/// The groups of a set of comparison configurations.
#[derive(Debug, Default)]
pub struct Groups {
    /// Comparison name → its component.
    component: BTreeMap<String, usize>,
    groups: BTreeMap<Key, Group>,
}

/// The methods of `cfg` whose results are made on a learned reward: its algorithms
/// and the transferred policy (GAIL's).
pub fn reward_methods(cfg: &CompareConfig) -> Vec<String> {
    cfg.algos
        .iter()
        .map(|a| a.name().to_string())
        .chain([TRANSFERRED.to_string()])
        .collect()
}

impl Groups {
    /// The groups of `configs` (labelled by comparison name), the comparisons of each
    /// pair in `links` sharing their rewards.
    pub fn of(configs: &[(String, CompareConfig)], links: &[(String, String)]) -> Result<Self> {
        let mut g = Groups::default();
        for (name, _) in configs {
            let n = g.component.len();
            g.component.entry(name.clone()).or_insert(n);
        }
        // Joins components until no link spans two (links are few).
        loop {
            let mut changed = false;
            for (a, b) in links {
                if let (Some(&ca), Some(&cb)) = (g.component.get(a), g.component.get(b))
                    && ca != cb
                {
                    let (keep, drop) = (ca.min(cb), ca.max(cb));
                    for c in g.component.values_mut().filter(|c| **c == drop) {
                        *c = keep;
                    }
                    changed = true;
                }
            }
            if !changed {
                break;
            }
        }
        for (name, cfg) in configs {
            let comp = g.component[name];
            for method in reward_methods(cfg) {
                for seed in 0..cfg.seeds {
                    // A share's machine knows only its own runs.
                    if cfg
                        .share
                        .is_some_and(|sh| !sh.takes(cfg.task, &method, seed))
                    {
                        continue;
                    }
                    let used = cfg.reward_used(&method, seed)?;
                    g.groups
                        .entry((comp, cfg.task.name().to_string(), method.clone(), seed))
                        .or_default()
                        .members
                        .push(Member {
                            comparison: name.clone(),
                            method: method.clone(),
                            perturb: cfg.perturb.clone(),
                            used,
                        });
                }
            }
        }
        Ok(g)
    }

    /// The group of the result of `method` and `seed` in the comparison `name` on
    /// `cfg`'s robot.
    pub fn get(&self, name: &str, cfg: &CompareConfig, method: &str, seed: u64) -> Option<&Group> {
        let comp = *self.component.get(name)?;
        self.groups
            .get(&(comp, cfg.task.name().to_string(), method.to_string(), seed))
    }

    /// How many results of comparison `name` on `cfg` (its robot and setting) are in
    /// a group that does not agree, and how many it has made.
    pub fn mixed_in(&self, name: &str, cfg: &CompareConfig) -> (usize, usize) {
        let (mut mixed, mut made) = (0, 0);
        for method in reward_methods(cfg) {
            for seed in 0..cfg.seeds {
                let Some(group) = self.get(name, cfg, &method, seed) else {
                    continue;
                };
                let here = group.members.iter().find(|m| {
                    m.comparison == name && m.perturb == cfg.perturb && m.method == method
                });
                if here.is_some_and(|m| m.used != RewardUsed::Missing) {
                    made += 1;
                    if !group.agrees() {
                        mixed += 1;
                    }
                }
            }
        }
        (mixed, made)
    }
}

/// A result that `--redo-mixed` makes again unless it was made on the reward its
/// method and seed have now.
#[derive(Debug, Clone)]
pub struct Redo {
    /// Its method.
    pub method: String,
    /// Its seed.
    pub seed: u64,
    algo: Algo,
    used: RewardUsed,
    /// The digest of the reward there now; None where it is to be learned (again).
    current: Option<String>,
}

impl Redo {
    /// The results of comparison `name` on `cfg` (its robot and setting) and `seed`
    /// whose group is not settled and that were made on another reward than the
    /// current one, or may have been (the current one is not learned yet).
    pub fn of(groups: &Groups, name: &str, cfg: &CompareConfig, seed: u64) -> Result<Vec<Redo>> {
        let mut out = Vec::new();
        for method in reward_methods(cfg) {
            let Some(group) = groups.get(name, cfg, &method, seed) else {
                continue;
            };
            let used = cfg.reward_used(&method, seed)?;
            if group.settled() || used == RewardUsed::Missing {
                continue;
            }
            let Some(algo) = crate::compare::reward_algo(&method) else {
                continue;
            };
            let dir = cfg.learn_run(algo, seed)?;
            let current = if crate::compare::is_learned(&dir) {
                let d = crate::compare::learned_digest(&dir)?;
                if used == RewardUsed::Recorded(d.clone()) {
                    continue;
                }
                Some(d)
            } else {
                None
            };
            out.push(Redo {
                method,
                seed,
                algo,
                used,
                current,
            });
        }
        Ok(out)
    }

    /// The runs it may take, for estimates: its reward's learning where that is not
    /// there, and the result itself.
    pub fn jobs(&self, cfg: &CompareConfig) -> Vec<Missing> {
        let mut v = Vec::new();
        if self.current.is_none()
            && let Ok(Some(learn)) = crate::compare::learn_job(cfg, self.algo, self.seed)
        {
            v.push(learn);
        }
        let kind = if self.method == TRANSFERRED {
            RunKind::Policy
        } else {
            RunKind::Transfer
        };
        v.push(Missing {
            kind,
            method: self.method.clone(),
            seed: self.seed,
            dir: cfg.runs_dir.join(format!("{}-s{}", self.method, self.seed)),
        });
        v
    }

    /// Learns the current reward where it is not there, then sets the result aside
    /// when it was made on another one ([`crate::compare::set_aside`]; the
    /// comparison's next run makes it again).
    pub fn set_aside_if_stale(&self, cfg: &CompareConfig, progress: bool) -> Result<()> {
        let current = match &self.current {
            Some(d) => d.clone(),
            None => crate::compare::current_reward(cfg, self.algo, self.seed, progress)?,
        };
        if self.used == RewardUsed::Recorded(current.clone()) {
            return Ok(());
        }
        let kept = crate::compare::set_aside(cfg, &self.method, self.seed)?;
        let was = match &self.used {
            RewardUsed::Recorded(d) => d.as_str(),
            _ => "a reward not recorded",
        };
        crate::say!(
            "campaign: {} seed {} in {} {} was made on {was}, its reward is now {current}: \
             kept aside as {}, making it again",
            self.method,
            self.seed,
            cfg.task,
            cfg.perturb,
            kept.display()
        );
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn group(used: &[RewardUsed]) -> Group {
        Group {
            members: used
                .iter()
                .enumerate()
                .map(|(i, u)| Member {
                    comparison: "fig3".into(),
                    method: "darl".into(),
                    perturb: format!("p{i}"),
                    used: u.clone(),
                })
                .collect(),
        }
    }

    #[test]
    fn a_group_agrees_only_on_one_recorded_reward() {
        use RewardUsed::{Missing, Recorded, Unrecorded};
        let a = || Recorded("0badcafe".into());
        let b = || Recorded("12345678".into());
        // All on one reward: settled; one still missing: agrees, not settled.
        assert!(group(&[a(), a(), a()]).settled());
        let g = group(&[a(), Missing, a()]);
        assert!(g.agrees() && !g.settled() && g.mixed() == 0);
        // Two rewards: all made results are in doubt, whichever is the current one.
        let g = group(&[a(), b(), Missing, a()]);
        assert!(!g.agrees());
        assert_eq!(g.mixed(), 3);
        // A reward not recorded agrees with nothing, not even itself, nor with the
        // reward a missing result will be made on; alone it has nothing to agree with.
        assert_eq!(group(&[Unrecorded, Unrecorded]).mixed(), 2);
        assert_eq!(group(&[a(), Unrecorded]).mixed(), 2);
        assert_eq!(group(&[Unrecorded, Missing]).mixed(), 1);
        assert!(group(&[Unrecorded]).settled());
        // Nothing made yet: nothing mixed.
        let g = group(&[Missing, Missing]);
        assert!(g.agrees() && !g.settled() && g.mixed() == 0);
    }
}
