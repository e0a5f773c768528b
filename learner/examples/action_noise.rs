//! How much of a learned discriminator's verdict is the learner's exploration noise:
//! its mean `D` on the expert's own states with the expert's actions, and with those
//! actions plus Gaussian noise of std `σ` (clipped to [-1, 1], as every action a
//! discriminator sees). The expert's demonstrations come from its deterministic policy,
//! the learner's rows from a Gaussian one (σ = e^-0.5 ≈ 0.61 at the start): if `D`
//! falls to the learner's level at the learner's σ, the reward pays mostly for less
//! noise, not for the expert's behaviour (results/diagnosis/learners/README.md). One
//! JSON line per σ, averaged over the ensemble's members:
//!
//! ```sh
//! target/release/examples/action_noise data/experts/hopper/demos.bin \
//!   runs/compare/hopper-learn/gail-i100-s0/reward.ensemble 0,0.05,0.1,0.2,0.3,0.61
//! ```

use anyhow::{Context, Result, bail};
use darl_learner::expert::Demos;
use darl_reward::{Ensemble, EnsembleScratch};
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use std::path::Path;

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let [_, demos, ensemble, sigmas] = &args[..] else {
        bail!("usage: action_noise <demos.bin> <reward.ensemble> <σ,σ,...>");
    };
    let demos = Demos::load(Path::new(demos)).with_context(|| format!("reading {demos}"))?;
    let e = Ensemble::load_for(
        Path::new(ensemble),
        &demos.task,
        demos.obs_dim,
        demos.act_dim,
    )
    .with_context(|| format!("reading {ensemble}"))?;
    let sigmas: Vec<f32> = sigmas
        .split(',')
        .map(|s| s.trim().parse().with_context(|| format!("σ {s:?}")))
        .collect::<Result<_>>()?;
    let (n, m) = (demos.len(), e.len());
    let mut d = vec![0.0f32; n * m];
    let mut scratch = EnsembleScratch::default();
    for sigma in sigmas {
        if !(sigma.is_finite() && sigma >= 0.0) {
            bail!("σ must be a finite number >= 0, not {sigma}");
        }
        // The same noise draws for every σ, so the curve is smooth in σ.
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
        let act: Vec<f32> = demos
            .acts
            .iter()
            .map(|a| {
                let eps: f32 = StandardNormal.sample(&mut rng);
                (a + sigma * eps).clamp(-1.0, 1.0)
            })
            .collect();
        e.member_probabilities(&demos.obs, &act, &mut d, &mut scratch)?;
        let mean_d = d.iter().map(|&x| f64::from(x)).sum::<f64>() / d.len() as f64;
        // GAIL's reward −log(1 − D), per row and member, as the learner is paid it.
        let mean_r = d
            .iter()
            .map(|&x| -(1.0 - f64::from(x)).max(1e-12).ln())
            .sum::<f64>()
            / d.len() as f64;
        let clipped = act.iter().filter(|a| a.abs() >= 1.0).count() as f64 / act.len() as f64;
        println!(
            "{}",
            serde_json::json!({
                "sigma": sigma,
                "rows": n,
                "members": m,
                "mean_d": mean_d,
                "mean_gail_reward": mean_r,
                "clipped_share": clipped,
            })
        );
    }
    Ok(())
}
