//! Generalized advantage estimation over a time-major `[T, N]` rollout.

/// Fills `advantages` and `returns` (`[T, N]`, time-major) by GAE(γ, λ).
///
/// `next_values[t, i]` is `V(s'_{t,i})`, the value of the state the transition led
/// to (the final observation when the episode ended there). `terminated` cuts the
/// bootstrap (`δ = r - V(s)`); `done` (terminated or truncated) cuts the advantage
/// recursion, so a truncated step still bootstraps from `V(s')`.
#[allow(clippy::too_many_arguments)]
pub fn gae(
    rewards: &[f32],
    values: &[f32],
    next_values: &[f32],
    terminated: &[bool],
    done: &[bool],
    n_envs: usize,
    gamma: f32,
    lambda: f32,
    advantages: &mut [f32],
    returns: &mut [f32],
) {
    let steps = rewards.len() / n_envs;
    for i in 0..n_envs {
        let mut last = 0.0f32;
        for t in (0..steps).rev() {
            let k = t * n_envs + i;
            let bootstrap = if terminated[k] {
                0.0
            } else {
                gamma * next_values[k]
            };
            let delta = rewards[k] + bootstrap - values[k];
            let carry = if done[k] { 0.0 } else { gamma * lambda * last };
            last = delta + carry;
            advantages[k] = last;
            returns[k] = last + values[k];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(
        r: &[f32],
        v: &[f32],
        nv: &[f32],
        term: &[bool],
        done: &[bool],
        g: f32,
        l: f32,
    ) -> Vec<f32> {
        let mut a = vec![0.0; r.len()];
        let mut ret = vec![0.0; r.len()];
        gae(r, v, nv, term, done, 1, g, l, &mut a, &mut ret);
        for k in 0..r.len() {
            assert!((ret[k] - a[k] - v[k]).abs() < 1e-6);
        }
        a
    }

    #[test]
    fn lambda_one_gives_discounted_returns_minus_values() {
        let r = [1.0, 2.0, 3.0];
        let v = [0.5, 0.25, 0.125];
        let nv = [0.25, 0.125, 10.0];
        let a = run(&r, &v, &nv, &[false; 3], &[false; 3], 0.9, 1.0);
        let g0 = 1.0 + 0.9 * 2.0 + 0.81 * 3.0 + 0.729 * 10.0;
        assert!((a[0] - (g0 - 0.5)).abs() < 1e-5, "{a:?}");
    }

    #[test]
    fn termination_cuts_the_bootstrap_and_truncation_keeps_it() {
        let r = [1.0, 1.0];
        let v = [0.0, 0.0];
        let nv = [5.0, 5.0];
        // Step 0 ends its episode: terminated -> no bootstrap, truncated -> bootstrap V(s').
        let term = run(&r, &v, &nv, &[true, false], &[true, false], 0.5, 0.9);
        let trunc = run(&r, &v, &nv, &[false, false], &[true, false], 0.5, 0.9);
        assert!((term[0] - 1.0).abs() < 1e-6, "{term:?}");
        assert!((trunc[0] - (1.0 + 0.5 * 5.0)).abs() < 1e-6, "{trunc:?}");
        // Neither leaks advantage across the episode boundary.
        assert_eq!(term[1], trunc[1]);
    }

    #[test]
    fn envs_interleaved_time_major_are_each_their_own_column() {
        // Two envs of 3 steps, [T, N] time-major: env 0 ends an episode at step 1.
        let (r0, r1) = ([1.0, 2.0, 3.0], [-1.0, 0.5, 4.0]);
        let (v0, v1) = ([0.5, 0.25, 0.125], [0.1, 0.2, 0.3]);
        let (nv0, nv1) = ([0.25, 7.0, 10.0], [0.2, 0.3, -2.0]);
        let (t0, t1) = ([false, true, false], [false; 3]);
        let mix =
            |a: &[f32], b: &[f32]| -> Vec<f32> { (0..3).flat_map(|t| [a[t], b[t]]).collect() };
        let mixb =
            |a: &[bool], b: &[bool]| -> Vec<bool> { (0..3).flat_map(|t| [a[t], b[t]]).collect() };
        let (mut adv, mut ret) = (vec![0.0; 6], vec![0.0; 6]);
        gae(
            &mix(&r0, &r1),
            &mix(&v0, &v1),
            &mix(&nv0, &nv1),
            &mixb(&t0, &t1),
            &mixb(&t0, &t1),
            2,
            0.9,
            0.8,
            &mut adv,
            &mut ret,
        );
        let a0 = run(&r0, &v0, &nv0, &t0, &t0, 0.9, 0.8);
        let a1 = run(&r1, &v1, &nv1, &t1, &t1, 0.9, 0.8);
        assert_eq!(adv, mix(&a0, &a1));
        // Env 0's episode end at step 1 does not cut env 1's recursion.
        assert!((a1[0] - (r1[0] + 0.9 * nv1[0] - v1[0] + 0.9 * 0.8 * a1[1])).abs() < 1e-6);
    }

    #[test]
    fn one_step_matches_hand_computation() {
        // δ0 = 1 + 0.99*2 - 1.5 = 1.48; δ1 = 0.5 + 0.99*3 - 2 = 1.47; A0 = δ0 + 0.99*0.95*δ1.
        let a = run(
            &[1.0, 0.5],
            &[1.5, 2.0],
            &[2.0, 3.0],
            &[false; 2],
            &[false; 2],
            0.99,
            0.95,
        );
        assert!((a[1] - 1.47).abs() < 1e-5);
        assert!((a[0] - (1.48 + 0.99 * 0.95 * 1.47)).abs() < 1e-5);
    }
}
