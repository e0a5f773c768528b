//! Reward learning in one process, on the shipped Hopper demonstrations: the same
//! `RewardLearner` the learner process runs, driven by `Collector` and `Ppo`.

use darl_learner::expert::Demos;
use darl_learner::{Algo, Collector, Ppo, PpoConfig, RewardConfig, RewardLearner, Rollout};
use darl_sim::{EnvBuilder, Robot, Task, VecEnv};
use std::path::PathBuf;

fn demos(task: &str) -> Demos {
    let p =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("../data/experts/{task}/demos.bin"));
    Demos::load(&p).expect("shipped demos")
}

/// Runs `iterations` iterations of Algorithm 2 with 8 envs x 64 steps per round.
fn learn(
    algo: Algo,
    iterations: usize,
    seed: u64,
) -> (RewardLearner, Vec<darl_learner::RewardStats>) {
    let mut rc = RewardConfig::paper(algo, Task::new(Robot::Hopper)).expect("config");
    rc.transition_steps = 10;
    learn_with(rc, iterations, seed)
}

/// [`learn`] with the reward config `rc` (of Hopper).
fn learn_with(
    rc: RewardConfig,
    iterations: usize,
    seed: u64,
) -> (RewardLearner, Vec<darl_learner::RewardStats>) {
    let (algo, task) = (rc.algo, Task::new(Robot::Hopper));
    let mut rl = RewardLearner::new(rc.clone(), task, &demos("hopper"), seed).expect("learner");
    let envs = (0..8)
        .map(|_| EnvBuilder::new(task).build())
        .collect::<Result<Vec<_>, _>>()
        .expect("envs");
    let mut collector = Collector::new(VecEnv::new(envs).expect("venv"), seed).expect("collector");
    let cfg = PpoConfig {
        samples_per_iter: 512,
        ..PpoConfig::default()
    };
    let mut ppo = Ppo::new(cfg, task.obs_dim(), task.act_dim(), seed).expect("ppo");
    let mut ro = Rollout::default();
    let mut stats = Vec::new();
    for _ in 0..iterations * rc.g_steps {
        collector
            .collect(&ppo.agent.policy, &ppo.agent.obs_norm, 64, &mut ro)
            .expect("collect");
        let true_rewards = ro.rewards.clone();
        let mean = rl.relabel(&mut ro).expect("relabel");
        assert!(mean.is_finite());
        if !matches!(algo, Algo::AirlSa | Algo::AirlSo) {
            assert!(mean > 0.0, "r = -log(1-D) is positive");
        }
        assert_ne!(ro.rewards, true_rewards, "PPO must see the learned reward");
        ppo.update(&ro);
        stats.extend(rl.after_round(&ro, &ppo.agent).expect("after round"));
    }
    (rl, stats)
}

/// Reward of the exported ensemble on the demos and on a zero-action rollout.
fn rewards_on_expert_and_idle(rl: &mut RewardLearner) -> (f64, f64, darl_reward::Ensemble) {
    let e = rl.export(vec!["test".into()]).expect("export");
    let d = demos("hopper");
    let mut r = vec![0.0; d.len()];
    e.rewards(&d.obs, &d.acts, &mut r).expect("rewards");
    let expert = r.iter().map(|&v| v as f64).sum::<f64>() / r.len() as f64;
    // A robot that does nothing: the same states with zero torques.
    let zeros = vec![0.0; d.acts.len()];
    e.rewards(&d.obs, &zeros, &mut r).expect("rewards");
    let idle = r.iter().map(|&v| v as f64).sum::<f64>() / r.len() as f64;
    (expert, idle, e)
}

#[test]
fn gail_separates_expert_from_learner_and_exports_one_member() {
    let (mut rl, stats) = learn(Algo::Gail, 6, 1);
    assert_eq!(stats.len(), 6, "one statistics line per iteration");
    let last = stats.last().expect("stats");
    assert!(
        last.d_expert > last.d_learner + 0.1,
        "D on expert {} vs learner {}",
        last.d_expert,
        last.d_learner
    );
    let (expert, idle, e) = rewards_on_expert_and_idle(&mut rl);
    assert_eq!(e.len(), 1);
    assert_eq!(e.algo(), "gail");
    assert!(
        expert > idle,
        "expert actions {expert} vs zero actions {idle}"
    );
}

#[test]
fn darl_snapshots_every_iteration_and_trains_its_transition_net() {
    let (mut rl, stats) = learn(Algo::Darl, 3, 2);
    assert_eq!(stats.len(), 3);
    assert_eq!(
        stats.last().expect("stats").members,
        3,
        "H = 1: one member per iteration"
    );
    assert!(stats.iter().all(|s| s.transition_mse.is_finite()));
    assert!(
        stats.iter().all(|s| s.mi.is_finite()),
        "the MI term is computed"
    );
    // g_steps = 5 for DARL on hopper: 15 rounds of 512 samples went into R.
    assert_eq!(stats.last().expect("stats").memory, 15 * 512);
    let (expert, _, e) = rewards_on_expert_and_idle(&mut rl);
    assert_eq!(e.len(), 3);
    // Eq. 8-11 with c = 0.5 bounds the reward by -log(1 - 0.5) = ln 2.
    assert!(
        expert > 0.0 && expert <= std::f64::consts::LN_2 + 1e-6,
        "{expert}"
    );
}

#[test]
fn same_seed_same_reward() {
    let (mut a, _) = learn(Algo::GailE, 2, 5);
    let (mut b, _) = learn(Algo::GailE, 2, 5);
    let (ea, ia, _) = rewards_on_expert_and_idle(&mut a);
    let (eb, ib, _) = rewards_on_expert_and_idle(&mut b);
    assert_eq!((ea, ia), (eb, ib));
}

#[test]
fn gail_e_from_gail_snapshots_is_gail_e_to_the_bit() {
    let task = Task::new(Robot::Hopper);
    let (h, iterations) = (2, 5);
    let config = |algo, keep_snapshots| {
        let mut rc = RewardConfig::paper(algo, task).expect("config");
        (rc.backup_interval, rc.keep_snapshots) = (h, keep_snapshots);
        rc
    };
    let (mut gail_e, _) = learn_with(config(Algo::GailE, false), iterations, 4);
    let (mut gail, _) = learn_with(config(Algo::Gail, true), iterations, 4);
    let (mut plain, _) = learn_with(config(Algo::Gail, false), iterations, 4);
    let digest = |rl: &mut RewardLearner| {
        let e = rl.export(vec![]).expect("export");
        (e.digest().expect("digest"), e.len())
    };
    // Keeping the snapshots changes nothing GAIL exports.
    assert_eq!(digest(&mut gail), digest(&mut plain));
    let snaps = gail.snapshots().expect("snapshots").expect("kept");
    assert_eq!(snaps.len(), 3, "iterations 1, 3 and 5 at H = 2");
    let derived = RewardLearner::gail_e_from_snapshots(
        &snaps,
        &config(Algo::GailE, false),
        vec!["derived".into()],
    )
    .expect("derived");
    let learned = gail_e.export(vec![]).expect("export");
    assert_eq!(derived.algo(), "gail-e");
    assert_eq!(derived.digest().expect("d"), learned.digest().expect("d"));
    assert_eq!(derived.provenance(), ["derived"]);
    // A plain GAIL reward, or a config of another method, is refused.
    let one = plain.export(vec![]).expect("export");
    let err = RewardLearner::gail_e_from_snapshots(&one, &config(Algo::GailE, false), vec![])
        .expect_err("not snapshots");
    assert!(err.to_string().contains("gail-snapshots"), "{err}");
    assert!(
        RewardLearner::gail_e_from_snapshots(&snaps, &config(Algo::Gail, false), vec![]).is_err()
    );
}

#[test]
fn demos_of_another_task_and_bad_configs_are_refused() {
    let task = Task::new(Robot::Hopper);
    let rc = RewardConfig::paper(Algo::Gail, task).expect("config");
    let err = RewardLearner::new(rc, task, &demos("walker2d"), 0).expect_err("wrong demos");
    assert!(err.to_string().contains("walker2d"), "{err}");
    let mut rc = RewardConfig::paper(Algo::Gail, task).expect("config");
    rc.eta = 0.1;
    let err = RewardLearner::new(rc, task, &demos("hopper"), 0).expect_err("eta for gail");
    assert!(err.to_string().contains("only darl uses eta"), "{err}");
}

#[test]
fn gail_b_and_gail_dac_learn_from_the_replay_buffer() {
    for algo in [Algo::GailB, Algo::GailDac] {
        let (mut rl, stats) = learn(algo, 4, 3);
        let last = stats.last().expect("stats");
        // d_steps = 2 on batches drawn from R, which holds every round so far.
        if algo == Algo::GailB {
            assert_eq!(last.memory, 4 * 512);
        } else {
            // A young hopper falls: every fall adds an absorbing row.
            assert!(last.memory > 4 * 512, "{}", last.memory);
        }
        assert!(last.d_expert > last.d_learner, "{algo}: {last:?}");
        let (expert, idle, e) = rewards_on_expert_and_idle(&mut rl);
        assert_eq!((e.len(), e.obs_dim()), (1, 11), "{algo}");
        assert!(
            expert > idle,
            "{algo}: expert {expert} vs zero actions {idle}"
        );
    }
}

#[test]
fn airl_and_vail_learn_and_export_their_transfer_rewards() {
    for algo in [Algo::AirlSo, Algo::AirlSa, Algo::Vail] {
        let (mut rl, stats) = learn(algo, 4, 4);
        let last = stats.last().expect("stats");
        assert!(last.d_expert > last.d_learner, "{algo}: {last:?}");
        let (expert, idle, e) = rewards_on_expert_and_idle(&mut rl);
        assert_eq!(e.len(), 1, "{algo}");
        match algo {
            // AIRL-SO's transfer reward g(s) cannot see the action.
            Algo::AirlSo => assert!((expert - idle).abs() < 1e-6, "{expert} vs {idle}"),
            _ => assert!(expert != idle, "{algo}: the reward reads the action"),
        }
        let form = format!("{:?}", e.form());
        if algo == Algo::Vail {
            assert!(form.contains("MeanProbability"), "{form}");
        } else {
            assert!(form.contains("MeanLogit"), "{form}");
        }
    }
}
