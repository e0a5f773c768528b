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
    dir.join(format!("learner-{round:06}.ckpt"))
}

/// Path of actor `id`'s file for `round`.
pub fn actor_path(dir: &Path, id: u32, round: u32) -> PathBuf {
    dir.join(format!("actor-{id}-{round:06}.ckpt"))
}

fn ensure_dir(dir: &Path) -> Result<(), LearnerError> {
    std::fs::create_dir_all(dir).map_err(|e| LearnerError::Io {
        path: dir.into(),
        source: e,
    })
}

impl LearnerCheckpoint {
    /// Writes it into `dir`.
    pub fn save(&self, dir: &Path) -> Result<PathBuf, LearnerError> {
        ensure_dir(dir)?;
        let p = learner_path(dir, self.round);
        write_file(&p, FileKind::Checkpoint, self)?;
        Ok(p)
    }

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
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut rounds: Vec<u32> = entries
        .flatten()
        .filter_map(|e| {
            let name = e.file_name().into_string().ok()?;
            name.strip_prefix("learner-")?
                .strip_suffix(".ckpt")?
                .parse::<u32>()
                .ok()
        })
        .collect();
    rounds.sort_unstable();
    rounds
}

/// The newest round with a learner file and all `n_actors` actor files in `dir`.
pub fn latest_complete(dir: &Path, n_actors: usize) -> Option<u32> {
    learner_rounds(dir)
        .into_iter()
        .filter(|&r| (0..n_actors as u32).all(|i| actor_path(dir, i, r).exists()))
        .max()
}
