//! Batches read back from a run's recording (`run.mcap`), for analyses that cost no
//! env steps: the policy-dependency matrices, per-member ensemble diagnostics.

use anyhow::{Context, Result};
use darl_protocol::bus::TrajectoryLayout;
use darl_sim::Task;
use std::path::Path;

/// Evenly spaced rows of the batches of some policy versions in a recording.
pub struct Batches {
    /// `[rows_total, od]` raw observations.
    pub obs: Vec<f32>,
    /// `[rows_total, ad]` actions as sampled.
    pub act: Vec<f32>,
    /// Row range of each version, in the order asked for.
    pub ranges: Vec<std::ops::Range<usize>>,
    /// True reward per 1,000 steps of each version's whole batch.
    pub true_return: Vec<f64>,
}

impl Batches {
    /// `rows / 2` evenly spaced rows of every chunk (a transfer or learn run has one
    /// per actor and round) of each of `versions`, in that order, from a recording.
    pub fn read(mcap: &Path, task: Task, versions: &[u64], rows: usize) -> Result<Self> {
        let (od, ad) = (task.obs_dim(), task.act_dim());
        let mut per: Vec<(Vec<f32>, Vec<f32>, f64, usize)> = versions
            .iter()
            .map(|_| (Vec::new(), Vec::new(), 0.0, 0))
            .collect();
        let per_chunk_rows = rows.div_ceil(2).max(1);
        darl_recorder::for_each_chunk(mcap, |h, p| {
            let Some(v) = versions.iter().position(|&v| v == h.policy_version) else {
                return;
            };
            if h.obs_dim as usize != od {
                return;
            }
            let l = TrajectoryLayout::new(h);
            let te = (h.steps * h.env_count) as usize;
            let slot = &mut per[v];
            let stride = (te / per_chunk_rows).max(1);
            for k in (0..te).step_by(stride).take(per_chunk_rows) {
                slot.0
                    .extend_from_slice(&p[l.obs + k * od..l.obs + (k + 1) * od]);
                slot.1
                    .extend_from_slice(&p[l.actions + k * ad..l.actions + (k + 1) * ad]);
            }
            slot.2 += p[l.reward..l.reward + te]
                .iter()
                .map(|&r| r as f64)
                .sum::<f64>();
            slot.3 += te;
        })
        .with_context(|| format!("reading {}", mcap.display()))?;
        let mut d = Batches {
            obs: Vec::new(),
            act: Vec::new(),
            ranges: Vec::new(),
            true_return: Vec::new(),
        };
        for (i, (o, a, r, n)) in per.into_iter().enumerate() {
            anyhow::ensure!(
                n > 0,
                "{}: no data of policy version {}",
                mcap.display(),
                versions[i]
            );
            let start = d.act.len() / ad;
            d.obs.extend(o);
            d.act.extend(a);
            d.ranges.push(start..d.act.len() / ad);
            d.true_return.push(1000.0 * r / n as f64);
        }
        Ok(d)
    }
}
