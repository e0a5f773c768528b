//! The ensemble's file (`darl_protocol::codec`, kind `Ensemble`).

use super::Ensemble;
use crate::RewardError;
use darl_protocol::{FileKind, read_file, write_file};
use std::path::Path;

impl Ensemble {
    /// Writes the ensemble to `path` (atomically: a temporary file, then a rename).
    pub fn save(&self, path: &Path) -> Result<(), RewardError> {
        write_file(path, FileKind::Ensemble, self)?;
        Ok(())
    }

    /// Reads an ensemble file and checks its contents.
    pub fn load(path: &Path) -> Result<Self, RewardError> {
        let e: Self = read_file(path, FileKind::Ensemble)?;
        e.validate().map_err(|err| RewardError::Invalid {
            path: path.into(),
            why: match err {
                RewardError::Config(why) => why,
                other => other.to_string(),
            },
        })?;
        Ok(e)
    }

    /// [`Ensemble::load`], refusing an ensemble of another task or other dims.
    pub fn load_for(
        path: &Path,
        task: &str,
        obs_dim: usize,
        act_dim: usize,
    ) -> Result<Self, RewardError> {
        let e = Self::load(path)?;
        if e.task != task {
            return Err(RewardError::WrongTask {
                path: path.into(),
                found: e.task,
                expected: task.into(),
            });
        }
        if e.obs_dim != obs_dim || e.act_dim != act_dim {
            return Err(RewardError::WrongDims {
                path: path.into(),
                task: e.task,
                found_obs: e.obs_dim,
                found_act: e.act_dim,
                expected_obs: obs_dim,
                expected_act: act_dim,
            });
        }
        Ok(e)
    }
}
