//! The memory buffer `R` of Algorithm 2: every generated transition, up to a capacity
//! (then the oldest are overwritten), for the transition net and for GAIL-B's replay.

use rand::Rng;
use serde::{Deserialize, Serialize};

/// A ring buffer of `(s, a, s')` rows, stored as the discriminator sees them
/// (normalized states, clipped actions).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Memory {
    obs_dim: usize,
    act_dim: usize,
    capacity: usize,
    /// `[len, obs_dim]`.
    obs: Vec<f32>,
    /// `[len, act_dim]`.
    act: Vec<f32>,
    /// `[len, obs_dim]`.
    next_obs: Vec<f32>,
    /// Next row to overwrite once full.
    head: usize,
}

impl Memory {
    /// An empty buffer of at most `capacity` rows.
    pub fn new(obs_dim: usize, act_dim: usize, capacity: usize) -> Self {
        Self {
            obs_dim,
            act_dim,
            capacity: capacity.max(1),
            obs: Vec::new(),
            act: Vec::new(),
            next_obs: Vec::new(),
            head: 0,
        }
    }

    /// Rows held.
    pub fn len(&self) -> usize {
        self.act.len() / self.act_dim.max(1)
    }

    /// Whether it holds nothing.
    pub fn is_empty(&self) -> bool {
        self.act.is_empty()
    }

    /// Appends rows (`[n, obs_dim]`, `[n, act_dim]`, `[n, obs_dim]`).
    pub fn push(&mut self, obs: &[f32], act: &[f32], next_obs: &[f32]) {
        let (od, ad) = (self.obs_dim, self.act_dim);
        for i in 0..act.len() / ad {
            let (o, a, n) = (
                &obs[i * od..(i + 1) * od],
                &act[i * ad..(i + 1) * ad],
                &next_obs[i * od..(i + 1) * od],
            );
            if self.len() < self.capacity {
                self.obs.extend_from_slice(o);
                self.act.extend_from_slice(a);
                self.next_obs.extend_from_slice(n);
            } else {
                let h = self.head;
                self.obs[h * od..(h + 1) * od].copy_from_slice(o);
                self.act[h * ad..(h + 1) * ad].copy_from_slice(a);
                self.next_obs[h * od..(h + 1) * od].copy_from_slice(n);
                self.head = (h + 1) % self.capacity;
            }
        }
    }

    /// Appends the newest `n` rows (fewer if it holds fewer), oldest first, to the
    /// three outputs.
    pub fn newest_into(
        &self,
        n: usize,
        obs: &mut Vec<f32>,
        act: &mut Vec<f32>,
        next_obs: &mut Vec<f32>,
    ) {
        let (od, ad, len) = (self.obs_dim, self.act_dim, self.len());
        let n = n.min(len);
        // Once full, row `head` is the oldest; before that, rows are in push order.
        let end = if len < self.capacity {
            len
        } else {
            self.head + len
        };
        for k in end - n..end {
            let i = k % len;
            obs.extend_from_slice(&self.obs[i * od..(i + 1) * od]);
            act.extend_from_slice(&self.act[i * ad..(i + 1) * ad]);
            next_obs.extend_from_slice(&self.next_obs[i * od..(i + 1) * od]);
        }
    }

    /// Appends `n` rows drawn uniformly (with replacement) to the three outputs.
    pub fn sample_into(
        &self,
        n: usize,
        rng: &mut impl Rng,
        obs: &mut Vec<f32>,
        act: &mut Vec<f32>,
        next_obs: &mut Vec<f32>,
    ) {
        let (od, ad, len) = (self.obs_dim, self.act_dim, self.len());
        if len == 0 {
            return;
        }
        for _ in 0..n {
            let i = rng.random_range(0..len);
            obs.extend_from_slice(&self.obs[i * od..(i + 1) * od]);
            act.extend_from_slice(&self.act[i * ad..(i + 1) * ad]);
            next_obs.extend_from_slice(&self.next_obs[i * od..(i + 1) * od]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn newest_rows_come_oldest_first_before_and_after_wrapping() {
        let mut m = Memory::new(1, 1, 3);
        m.push(&[1.0, 2.0], &[10.0, 20.0], &[1.5, 2.5]);
        let (mut o, mut a, mut n) = (Vec::new(), Vec::new(), Vec::new());
        m.newest_into(5, &mut o, &mut a, &mut n);
        assert_eq!(
            (o, a, n),
            (vec![1.0, 2.0], vec![10.0, 20.0], vec![1.5, 2.5])
        );
        m.push(&[3.0, 4.0], &[30.0, 40.0], &[3.5, 4.5]);
        let (mut o, mut a, mut n) = (Vec::new(), Vec::new(), Vec::new());
        m.newest_into(2, &mut o, &mut a, &mut n);
        assert_eq!(
            (o, a, n),
            (vec![3.0, 4.0], vec![30.0, 40.0], vec![3.5, 4.5])
        );
        let mut all = Vec::new();
        m.newest_into(3, &mut all, &mut Vec::new(), &mut Vec::new());
        assert_eq!(all, vec![2.0, 3.0, 4.0]);
    }

    #[test]
    fn keeps_the_newest_rows_once_full() {
        let mut m = Memory::new(1, 1, 3);
        m.push(&[1.0, 2.0], &[10.0, 20.0], &[1.5, 2.5]);
        m.push(&[3.0, 4.0], &[30.0, 40.0], &[3.5, 4.5]);
        assert_eq!(m.len(), 3);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
        let (mut o, mut a, mut n) = (Vec::new(), Vec::new(), Vec::new());
        m.sample_into(200, &mut rng, &mut o, &mut a, &mut n);
        // Row 1 was overwritten by row 4; rows stay aligned.
        assert!(!o.contains(&1.0) && o.contains(&4.0) && o.contains(&2.0));
        for (x, y) in o.iter().zip(&a) {
            assert_eq!(*y, x * 10.0);
        }
        for (x, y) in o.iter().zip(&n) {
            assert_eq!(*y, x + 0.5);
        }
    }
}
