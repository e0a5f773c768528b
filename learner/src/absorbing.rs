//! GAIL-DAC's absorbing states (Kostrikov et al., 2019): a terminal transition
//! leads into an absorbing state `s_abs` that loops on itself forever. The
//! discriminator sees one extra input, the absorbing flag; each terminal step adds
//! one row `(s_abs, 0, s_abs)`, and the PPO reward of a terminal step gets the
//! discounted value of staying absorbed instead of a return cut to 0.

use crate::batch::Batch;
use crate::error::LearnerError;
use darl_reward::Discriminator;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// Appends one absorbing row per terminal transition: `s_abs` is all zeros with the
/// flag (the last of the `obs_dim + 1` state inputs) set, the action all zeros.
pub(crate) fn push_rows(b: &mut Batch, terminated: &[bool], obs_dim: usize, act_dim: usize) {
    let mut s_abs = vec![0.0; obs_dim + 1];
    s_abs[obs_dim] = 1.0;
    for _ in terminated.iter().filter(|&&t| t) {
        b.obs.extend_from_slice(&s_abs);
        b.next.extend_from_slice(&s_abs);
        b.act.extend(std::iter::repeat_n(0.0, act_dim));
        b.done.push(true);
        b.log_pi.push(0.0);
    }
}

/// Adds `γ r_abs / (1 − γ)`, the discounted reward of looping in the absorbing state
/// forever, to the reward of every terminal step.
pub(crate) fn add_value(rewards: &mut [f32], terminated: &[bool], r_abs: f32, gamma: f32) {
    let bonus = gamma * r_abs / (1.0 - gamma);
    for (r, &t) in rewards.iter_mut().zip(terminated) {
        if t {
            *r += bonus;
        }
    }
}

/// The discriminator without its absorbing-flag input: for real states the flag is
/// 0, so removing its row of the first weight matrix changes no output (what a
/// reward ensemble of real states needs).
pub(crate) fn drop_flag_input(
    disc: &Discriminator,
    obs_dim: usize,
) -> Result<Discriminator, LearnerError> {
    let head = disc.head();
    let sizes = head.sizes();
    let (inp, out0) = (sizes[0], sizes[1]);
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let mut net = darl_nn::Mlp::new(
        inp - 1,
        &sizes[1..sizes.len() - 1],
        sizes[sizes.len() - 1],
        head.activations(),
        1.0,
        &mut rng,
    )?;
    let src = head.params();
    // W_0 is [in, out] row-major: input row `obs_dim` is the flag (inputs are [s | flag | a]).
    let mut dst = Vec::with_capacity(net.n_params());
    dst.extend_from_slice(&src[..obs_dim * out0]);
    dst.extend_from_slice(&src[(obs_dim + 1) * out0..]);
    net.params_mut().copy_from_slice(&dst);
    Ok(Discriminator::from_nets(
        obs_dim,
        disc.act_dim(),
        net,
        None,
    )?)
}
