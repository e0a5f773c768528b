//! Running mean / standard deviation of observations, saved with the policy.

use crate::NnError;
use serde::{Deserialize, Serialize};

/// Per-dimension running mean and variance (parallel-update formula, f64 sums).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunningNorm {
    mean: Vec<f64>,
    var: Vec<f64>,
    count: f64,
    /// Normalized values are clipped to `±clip`.
    pub clip: f32,
}

impl RunningNorm {
    /// A normalizer for `dim`-wide rows (mean 0, variance 1, a tiny prior count).
    pub fn new(dim: usize) -> Self {
        Self {
            mean: vec![0.0; dim],
            var: vec![1.0; dim],
            count: 1e-4,
            clip: 10.0,
        }
    }

    /// A normalizer with given statistics (e.g. received over the bus).
    pub fn from_stats(mean: Vec<f64>, var: Vec<f64>, count: f64) -> Self {
        Self {
            mean,
            var,
            count,
            clip: 10.0,
        }
    }

    /// Checks a (possibly deserialized) normalizer for `dim`-wide rows: a mean and
    /// a non-negative variance per column, all finite, and a clip bound > 0.
    pub fn check(&self, dim: usize) -> Result<(), NnError> {
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        if self.mean.len() != dim || self.var.len() != dim {
            return Err(NnError::Shape(format!(
                "normalizer of {} means and {} variances for {dim}-wide rows",
                self.mean.len(),
                self.var.len()
            )));
        }
        if !finite(&self.mean) || !finite(&self.var) || self.var.iter().any(|&v| v < 0.0) {
            return Err(NnError::Shape(
                "normalizer statistics not finite or a variance < 0".into(),
            ));
        }
        if self.clip.is_nan() || self.clip <= 0.0 {
            return Err(NnError::Shape(format!(
                "normalizer clip {} (must be > 0)",
                self.clip
            )));
        }
        Ok(())
    }

    /// Width of a row.
    pub fn dim(&self) -> usize {
        self.mean.len()
    }

    /// Folds the rows of `x` (`[n, dim]`) into the statistics.
    pub fn update(&mut self, x: &[f32]) {
        let d = self.dim();
        let n = (x.len() / d) as f64;
        if n == 0.0 {
            return;
        }
        for j in 0..d {
            let col = x.iter().skip(j).step_by(d).map(|&v| v as f64);
            let bm = col.clone().sum::<f64>() / n;
            let bv = col.map(|v| (v - bm).powi(2)).sum::<f64>() / n;
            let delta = bm - self.mean[j];
            let tot = self.count + n;
            self.mean[j] += delta * n / tot;
            let m2 = self.var[j] * self.count + bv * n + delta * delta * self.count * n / tot;
            self.var[j] = m2 / tot;
        }
        self.count += n;
    }

    /// Writes `clip((x - mean) / √(var + 1e-8))` into `out` (both `[n, dim]`).
    pub fn normalize(&self, x: &[f32], out: &mut [f32]) {
        let d = self.dim();
        for (xr, or) in x.chunks_exact(d).zip(out.chunks_exact_mut(d)) {
            for j in 0..d {
                let z = (xr[j] as f64 - self.mean[j]) / (self.var[j] + 1e-8).sqrt();
                or[j] = (z as f32).clamp(-self.clip, self.clip);
            }
        }
    }

    /// Current mean.
    pub fn mean(&self) -> &[f64] {
        &self.mean
    }

    /// Current variance.
    pub fn var(&self) -> &[f64] {
        &self.var
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_normalizer_check_refuses_a_clip_that_clamp_would_panic_on() {
        let n = RunningNorm::new(3);
        assert!(n.check(3).is_ok());
        assert!(n.check(2).is_err());
        for clip in [0.0, -1.0, f32::NAN] {
            assert!(
                RunningNorm { clip, ..n.clone() }.check(3).is_err(),
                "{clip}"
            );
        }
        let uneven = RunningNorm::from_stats(vec![0.0; 3], vec![1.0; 2], 1.0);
        assert!(uneven.check(3).is_err());
    }

    #[test]
    fn batched_updates_match_the_full_data_moments() {
        let data: Vec<f32> = (0..200)
            .map(|i| ((i * 37 % 101) as f32) * 0.1 - 3.0)
            .collect();
        let mut n = RunningNorm::new(2);
        for chunk in data.chunks(14) {
            n.update(chunk);
        }
        for j in 0..2 {
            let col: Vec<f64> = data.iter().skip(j).step_by(2).map(|&v| v as f64).collect();
            let m = col.iter().sum::<f64>() / col.len() as f64;
            let v = col.iter().map(|x| (x - m).powi(2)).sum::<f64>() / col.len() as f64;
            assert!((n.mean()[j] - m).abs() < 1e-4, "mean {j}");
            assert!((n.var()[j] - v).abs() < 1e-3 * v, "var {j}");
        }
        let mut out = vec![0.0; data.len()];
        n.normalize(&data, &mut out);
        let z: f64 = out.iter().step_by(2).map(|&v| v as f64).sum::<f64>() / 100.0;
        assert!(z.abs() < 1e-3, "normalized mean {z}");
        // Divided by the standard deviation, not the variance.
        let zz: f64 = out
            .iter()
            .step_by(2)
            .map(|&v| (v as f64).powi(2))
            .sum::<f64>()
            / 100.0;
        assert!((zz - 1.0).abs() < 2e-3, "normalized variance {zz}");
    }

    #[test]
    fn normalize_is_z_score_clipped_at_clip() {
        // Mean 1, variance 4: 3 → 1, -1 → -1; 1e6 clips to exactly +clip.
        let n = RunningNorm::from_stats(vec![1.0], vec![4.0], 1.0);
        let mut out = [0.0f32; 3];
        n.normalize(&[3.0, -1.0, 1e6], &mut out);
        assert!(
            (out[0] - 1.0).abs() < 1e-6 && (out[1] + 1.0).abs() < 1e-6,
            "{out:?}"
        );
        assert_eq!(out[2], n.clip);
    }
}
