//! What GAIL-DAC's learned reward pays for dying, from a learner checkpoint: the
//! absorbing state's reward `r_abs` (a terminal step is paid `γ r_abs / (1 − γ)` on
//! top of its own reward, `absorbing::add_value`) against the rewards of the expert's
//! real steps, relabelled by the checkpoint's own discriminator. Dying at once beats
//! imitating the expert forever when `γ r_abs / (1 − γ) > r_expert / (1 − γ)`, that
//! is when `γ r_abs > r_expert`. One JSON line per checkpoint
//! (results/diagnosis/halfcheetah-dac/README.md, "On Hopper too"):
//!
//! ```sh
//! target/release/examples/absorbing_value data/experts/hopper/demos.bin \
//!   runs/compare/hopper-learn/gail-dac-i100-gp10-s0/checkpoints 100
//! ```

use anyhow::{Context, Result, bail};
use darl_learner::checkpoint::LearnerCheckpoint;
use darl_learner::expert::Demos;
use darl_learner::rollout::Rollout;
use std::path::Path;

/// PPO's discount, as the learner pays the absorbing value with it.
const GAMMA: f64 = 0.99;

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let [_, demos, dir, round] = &args[..] else {
        bail!("usage: absorbing_value <demos.bin> <checkpoints dir> <round>");
    };
    let demos = Demos::load(Path::new(demos)).with_context(|| format!("reading {demos}"))?;
    let round: u32 = round.parse().with_context(|| format!("round {round}"))?;
    let ckpt = LearnerCheckpoint::load(Path::new(dir), round)
        .with_context(|| format!("reading the learner checkpoint of round {round} in {dir}"))?;
    let mut rl = ckpt
        .reward
        .with_context(|| format!("{dir}: round {round} has no reward learner"))?;
    if rl.config().algo != darl_learner::algo::Algo::GailDac {
        bail!("{dir}: a {:?} run has no absorbing state", rl.config().algo);
    }
    // The expert's steps as a rollout: once as they are (no terminal step), once with
    // every step terminal; the difference per step is the absorbing value alone.
    let n = demos.len();
    let mut ro = Rollout {
        n_envs: 1,
        steps: n,
        obs: demos.obs.clone(),
        next_obs: demos.next_obs.clone(),
        obs_norm: demos.obs.clone(),
        actions: demos.acts.clone(),
        logp: vec![0.0; n],
        rewards: vec![0.0; n],
        terminated: vec![false; n],
        done: vec![false; n],
    };
    let r_expert = rl.relabel(&mut ro)?;
    let plain = ro.rewards.clone();
    // The episodes' first steps: the states a policy that dies at once sees.
    let mut starts = Vec::new();
    let mut t = 0usize;
    for &len in &demos.episode_lengths {
        starts.push(t);
        t += len as usize;
    }
    let r_start = starts.iter().map(|&i| plain[i] as f64).sum::<f64>() / starts.len() as f64;
    ro.terminated.fill(true);
    ro.done.fill(true);
    rl.relabel(&mut ro)?;
    let bonus = ro.rewards[0] as f64 - plain[0] as f64;
    let r_abs = bonus * (1.0 - GAMMA) / GAMMA;
    println!(
        "{{\"checkpoint\":\"{dir}\",\"round\":{round},\"iteration\":{},\"r_abs\":{r_abs:.4},\"terminal_bonus\":{bonus:.3},\
\"r_expert_mean\":{r_expert:.4},\"r_episode_start_mean\":{r_start:.4},\"dying_beats_imitating\":{}}}",
        rl.iteration(),
        GAMMA * r_abs > r_expert
    );
    Ok(())
}
