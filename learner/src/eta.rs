//! DARL's MI weight η in our state space.
//!
//! The paper tunes η per task against its transition loss `‖s' − s̃'‖² / Dim(s)` in
//! raw state units, and finds `η × loss` nearly constant across tasks (0.1-0.44).
//! Our transition net predicts *normalized* next states (expert statistics), so its
//! loss is O(1) whatever the task, and with `q`'s log-variance bounded by a tanh the
//! vCLUB term's scale follows the loss: the paper's η is then too weak where its raw
//! loss was large. In HalfCheetah (paper loss 16.4, ours 2.24) the paper's η = 0.02
//! let the vCLUB estimate grow to 5-11 nats during learning, and fresh policies on
//! the learned reward reached RC 0.49 ± 0.19 and a final true return of −722 ± 1343
//! (3 seeds; seed 0 ran backwards: that reward pays −3 m/s as well as +3 m/s), no
//! different from η = 0 (RC 0.53 ± 0.24): at the paper's η the MI term did nothing;
//! η = 0.02 × 16.415 / 2.24 = 0.1464 held it near 0-4 nats and gave RC 0.79 ± 0.12,
//! return 1385 ± 784 (results/diagnosis/halfcheetah, rows a and d). Not settled by
//! 3 seeds (seed 2 reversed), and the learning run's own policy does not learn to
//! run with it (−4 to −203): the ensemble transfers, its members one by one do not
//! teach.
//!
//! So DARL's default η keeps the paper's `η × loss` product in our space: the paper's
//! η × its loss / our measured loss, where we have measured it; elsewhere the
//! paper's η (`--eta` sets any, e.g. the paper's 0.02).
//!
//! Ant (results/diagnosis/ant-eta): our loss is 7.06 against the paper's 0.357, and
//! at the paper's η = 0.1 the MI term erased what tells the expert from the learner
//! (D's gap 0.02, the learner's own policy at −341 after 100 iterations); at
//! 0.1 × 0.357 / 7.06 ≈ 0.005 the learner reached 1,531 in 20 iterations and its
//! reward transferred with RC 0.58 and return 948 (paper η: 0.55, 117). One seed.

use darl_reward::paper;

/// Our mean transition loss per iteration (`transition_mse` of the learner's
/// metrics: `‖s' − μ(z)‖² / dim` on normalized states) in a paper-budget DARL run
/// with the paper's η, where measured. HalfCheetah: seed 0 of
/// results/diagnosis/halfcheetah row a (`darl learn --task halfcheetah --algo darl
/// --iterations 100 --seed 0`, mean over its 100 iterations: 2.24). Ant: seed 0 of
/// the campaign's Table 1 run (`runs/compare/ant-learn/darl-i100-s0`, the same
/// mean: 7.06; results/diagnosis/ant-eta).
pub fn measured_transition_loss(task: &str) -> Option<f32> {
    match task.to_ascii_lowercase().as_str() {
        "halfcheetah" => Some(2.2424),
        "ant" => Some(7.0553),
        _ => None,
    }
}

/// DARL's default η on `task`: the paper's `η × loss` over our loss where measured,
/// else the paper's η (`None` when the paper gives none).
pub fn default_eta(task: &str) -> Option<f32> {
    let eta = paper::eta(task)?;
    Some(
        match (paper::transition_loss(task), measured_transition_loss(task)) {
            (Some(theirs), Some(ours)) => round4(eta * theirs / ours),
            _ => eta,
        },
    )
}

/// Four significant digits, so the default prints as it was tested (0.1464).
fn round4(x: f32) -> f32 {
    let e = 10f32.powi(3 - x.abs().log10().floor() as i32);
    (x * e).round() / e
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn halfcheetah_gets_the_paper_product_over_our_loss_others_the_paper_eta() {
        // The η of row d of the diagnosis, where it was tested.
        let hc = default_eta("halfcheetah").expect("eta");
        assert_eq!(hc, 0.1464);
        assert_ne!(Some(hc), paper::eta("halfcheetah"));
        assert_eq!(default_eta("ant"), Some(0.00506));
        assert_eq!(default_eta("hopper"), paper::eta("hopper"));
        assert_eq!(default_eta("humanoid"), paper::eta("humanoid"));
        assert_eq!(default_eta("nope"), None);
        assert_eq!(round4(0.146_408_4), 0.1464);
    }

    #[test]
    fn the_house_defaults_depart_from_the_paper_only_in_darls_halfcheetah_and_ant_eta() {
        use crate::{Algo, RewardConfig};
        use darl_sim::{Robot, Task};
        let hc = Task::new(Robot::HalfCheetah);
        let d = RewardConfig::defaults(Algo::Darl, hc).expect("defaults");
        let p = RewardConfig::paper(Algo::Darl, hc).expect("paper");
        assert_eq!((d.eta, p.eta), (0.1464, 0.02));
        assert_eq!(d.departures(hc).expect("ok"), "-eta0.1464");
        let ant = Task::new(Robot::Ant);
        let d = RewardConfig::defaults(Algo::Darl, ant).expect("defaults");
        assert_eq!(d.departures(ant).expect("ok"), "-eta0.00506");
        let hopper = Task::new(Robot::Hopper);
        for (algo, task) in [(Algo::Darl, hopper), (Algo::GailE, hc), (Algo::Gail, hc)] {
            assert_eq!(
                RewardConfig::defaults(algo, task).expect("defaults"),
                RewardConfig::paper(algo, task).expect("paper")
            );
        }
    }
}
