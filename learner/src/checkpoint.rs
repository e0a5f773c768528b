//! Checkpoints of a bus run, taken every k rounds. Round r's checkpoint is the
//! learner's state after update r plus each actor's state after collecting round r
//! (its envs' episodes as replayable snapshots and its RNG), so a resumed run
//! produces exactly the rounds an uninterrupted one would.
//!
//! Files, in `<run folder>/checkpoints/`: `learner-<r>.ckpt` and `actor-<i>-<r>.ckpt`,
//! written atomically through the protocol codec. A round counts as checkpointed
//! only when the learner file and every actor's file exist.

use crate::error::LearnerError;
use crate::ppo::PpoState;
use crate::rollout::CollectorState;
use darl_protocol::{FileKind, read_file, write_file};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The learner's part of a checkpoint.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct LearnerCheckpoint {
    /// Task name.
    pub task: String,
    /// Last completed round.
    pub round: u32,
    /// Env steps consumed up to and including `round`.
    pub env_steps: u64,
    /// Actors of the run.
    pub n_actors: usize,
    /// Envs each actor steps (its share of the run's envs).
    pub envs_per_actor: usize,
    /// Steps per env per round.
    pub steps: usize,
    /// PPO state after the update of `round`.
    pub ppo: PpoState,
    /// The reward learner after `round` (reward-learning runs).
    pub reward: Option<crate::reward_learner::RewardLearner>,
    /// The episodes in progress after `round` (their returns so far).
    pub returns: crate::returns::EpisodeReturns,
}

/// [`LearnerCheckpoint`] as written: the same fields in the same order (so the same
/// bytes), with the reward learner borrowed, because a copy of its memory buffer
/// would double the learner's memory at every checkpoint.
#[derive(Debug, Serialize)]
pub struct LearnerCheckpointRef<'a> {
    /// Task name.
    pub task: &'a str,
    /// Last completed round.
    pub round: u32,
    /// Env steps consumed up to and including `round`.
    pub env_steps: u64,
    /// Actors of the run.
    pub n_actors: usize,
    /// Envs each actor steps.
    pub envs_per_actor: usize,
    /// Steps per env per round.
    pub steps: usize,
    /// PPO state after the update of `round`.
    pub ppo: &'a PpoState,
    /// The reward learner after `round` (reward-learning runs).
    pub reward: Option<&'a crate::reward_learner::RewardLearner>,
    /// The episodes in progress after `round`.
    pub returns: &'a crate::returns::EpisodeReturns,
}

impl LearnerCheckpointRef<'_> {
    /// Writes it into `dir`, where [`LearnerCheckpoint::load`] reads it.
    pub fn save(&self, dir: &Path) -> Result<PathBuf, LearnerError> {
        ensure_dir(dir)?;
        let p = learner_path(dir, self.round);
        write_file(&p, FileKind::Checkpoint, self)?;
        Ok(p)
    }
}

/// One actor's part of a checkpoint.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ActorCheckpoint {
    /// Task name.
    pub task: String,
    /// The actor.
    pub actor_id: u32,
    /// Last round it collected.
    pub round: u32,
    /// Its next chunk sequence number.
    pub next_seq: u64,
    /// Envs and RNG after collecting `round`.
    pub collector: CollectorState,
}

/// The checkpoint folder of a run folder.
pub fn dir(run: &Path) -> PathBuf {
    run.join("checkpoints")
}

/// Path of the learner's file for `round`.
pub fn learner_path(dir: &Path, round: u32) -> PathBuf {
    file(dir, LEARNER, round)
}

/// Path of actor `id`'s file for `round`.
pub fn actor_path(dir: &Path, id: u32, round: u32) -> PathBuf {
    file(dir, &actor_prefix(id), round)
}

/// The name prefix of the learner's files.
const LEARNER: &str = "learner-";

/// The name prefix of actor `id`'s files.
fn actor_prefix(id: u32) -> String {
    format!("actor-{id}-")
}

/// `<dir>/<prefix><round, 6 digits>.ckpt`, the one naming [`rounds_of`] parses back.
fn file(dir: &Path, prefix: &str, round: u32) -> PathBuf {
    dir.join(format!("{prefix}{round:06}.ckpt"))
}

fn ensure_dir(dir: &Path) -> Result<(), LearnerError> {
    std::fs::create_dir_all(dir).map_err(|e| LearnerError::Io {
        path: dir.into(),
        source: e,
    })
}

impl LearnerCheckpoint {
    /// Reads round `round` from `dir`.
    pub fn load(dir: &Path, round: u32) -> Result<Self, LearnerError> {
        let p = learner_path(dir, round);
        let c: Self = read_file(&p, FileKind::Checkpoint)?;
        if c.round != round {
            return Err(LearnerError::Mismatch(format!(
                "{} holds round {}, not {round}",
                p.display(),
                c.round
            )));
        }
        Ok(c)
    }
}

impl ActorCheckpoint {
    /// Writes it into `dir`.
    pub fn save(&self, dir: &Path) -> Result<PathBuf, LearnerError> {
        ensure_dir(dir)?;
        let p = actor_path(dir, self.actor_id, self.round);
        write_file(&p, FileKind::Checkpoint, self)?;
        Ok(p)
    }

    /// Reads actor `id`'s file of round `round` from `dir`, checking it is that actor's.
    pub fn load(dir: &Path, id: u32, round: u32) -> Result<Self, LearnerError> {
        let p = actor_path(dir, id, round);
        let c: Self = read_file(&p, FileKind::Checkpoint)?;
        if c.round != round || c.actor_id != id {
            return Err(LearnerError::Mismatch(format!(
                "{} holds actor {} round {}",
                p.display(),
                c.actor_id,
                c.round
            )));
        }
        Ok(c)
    }
}

/// The rounds with a learner file in `dir`, ascending (none when `dir` is missing).
pub fn learner_rounds(dir: &Path) -> Vec<u32> {
    rounds_of(dir, LEARNER)
}

/// The rounds of the files `<prefix><round>.ckpt` in `dir`, ascending.
fn rounds_of(dir: &Path, prefix: &str) -> Vec<u32> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut rounds: Vec<u32> = entries
        .flatten()
        .filter_map(|e| {
            let name = e.file_name().into_string().ok()?;
            name.strip_prefix(prefix)?
                .strip_suffix(".ckpt")?
                .parse::<u32>()
                .ok()
        })
        .collect();
    rounds.sort_unstable();
    rounds
}

/// The fewest checkpoint files per process that still hold the newest complete
/// round: a process is at most one checkpoint ahead of the others (an actor cannot
/// collect past the next policy, the learner cannot finish a round without the
/// actors' chunks), so each one's newest two always share a round.
pub const SAFE_KEEP: u32 = 2;

/// Deletes the learner's files in `dir` but its newest `keep` (0: keeps all).
pub fn prune_learner(dir: &Path, keep: u32) -> Result<(), LearnerError> {
    prune(dir, LEARNER, keep)
}

/// Deletes actor `id`'s files in `dir` but its newest `keep` (0: keeps all).
pub fn prune_actor(dir: &Path, id: u32, keep: u32) -> Result<(), LearnerError> {
    prune(dir, &actor_prefix(id), keep)
}

fn prune(dir: &Path, prefix: &str, keep: u32) -> Result<(), LearnerError> {
    if keep == 0 {
        return Ok(());
    }
    let rounds = rounds_of(dir, prefix);
    let old = rounds.len().saturating_sub(keep as usize);
    for r in &rounds[..old] {
        let p = file(dir, prefix, *r);
        std::fs::remove_file(&p).map_err(|e| LearnerError::Io { path: p, source: e })?;
    }
    Ok(())
}

/// The newest round with a learner file and all `n_actors` actor files in `dir`.
pub fn latest_complete(dir: &Path, n_actors: usize) -> Option<u32> {
    let actors: Vec<u32> = (0..n_actors as u32).collect();
    complete_rounds(dir, true, &actors).last().copied()
}

/// The rounds, ascending, at which `dir` holds the learner's file (if `learner`) and
/// the file of every actor in `actors`: on one host the whole run's, on a host of a
/// run across hosts the part of it that host keeps (none when it keeps nothing).
pub fn complete_rounds(dir: &Path, learner: bool, actors: &[u32]) -> Vec<u32> {
    let candidates = match (learner, actors.first()) {
        (true, _) => learner_rounds(dir),
        (false, Some(&a)) => rounds_of(dir, &actor_prefix(a)),
        (false, None) => Vec::new(),
    };
    candidates
        .into_iter()
        .filter(|&r| actors.iter().all(|&i| actor_path(dir, i, r).exists()))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pruning_keeps_each_process_newest_two_and_so_the_newest_complete_round() {
        let dir = std::env::temp_dir().join(format!("darl-ckpt-prune-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("dir");
        let touch = |p: PathBuf| std::fs::write(p, b"x").expect("touch");
        // The learner reached round 30; actor 1 was killed before writing its 30.
        for r in [10, 20, 30] {
            touch(learner_path(&dir, r));
            touch(actor_path(&dir, 0, r));
            touch(actor_path(&dir, 10, r));
        }
        for r in [10, 20] {
            touch(actor_path(&dir, 1, r));
        }
        prune_actor(&dir, 10, 0).expect("0 keeps all");
        prune_learner(&dir, SAFE_KEEP).expect("prune learner");
        prune_actor(&dir, 0, SAFE_KEEP).expect("prune actor 0");
        prune_actor(&dir, 1, SAFE_KEEP).expect("prune actor 1");
        assert_eq!(learner_rounds(&dir), vec![20, 30]);
        assert_eq!(rounds_of(&dir, &actor_prefix(0)), vec![20, 30]);
        assert_eq!(rounds_of(&dir, &actor_prefix(1)), vec![10, 20]);
        // Actor 10's files are not actor 1's.
        assert_eq!(rounds_of(&dir, &actor_prefix(10)), vec![10, 20, 30]);
        assert_eq!(latest_complete(&dir, 2), Some(20));
        // A host of a run across hosts keeps some actors' files and maybe no learner's.
        assert_eq!(complete_rounds(&dir, false, &[0]), vec![20, 30]);
        assert_eq!(complete_rounds(&dir, false, &[0, 1]), vec![20]);
        assert_eq!(complete_rounds(&dir, true, &[10]), vec![20, 30]);
        assert_eq!(complete_rounds(&dir, false, &[]), Vec::<u32>::new());
        assert_eq!(complete_rounds(&dir, false, &[2]), Vec::<u32>::new());
        let _ = std::fs::remove_dir_all(&dir);
    }
}
