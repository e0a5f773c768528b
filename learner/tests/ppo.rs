//! PPO end to end in one process: determinism and learning on the real Hopper.

use darl_learner::expert::{ExpertConfig, collect_demos, evaluate, train};
use darl_learner::{PolicyFile, Provenance, expert::Demos};
use darl_sim::{DynamicsParams, Task};

fn tiny(task: Task, iterations: u32, seed: u64) -> ExpertConfig {
    let mut cfg = ExpertConfig::new(task, iterations, seed);
    cfg.ppo.samples_per_iter = 4000;
    cfg.eval_every = 1000;
    cfg.eval_episodes = 2;
    cfg
}

#[test]
fn same_seed_gives_the_same_agent() {
    let task: Task = "hopper".parse().expect("known");
    let (a, _, la) = train(&tiny(task, 2, 3), |_| {}).expect("train");
    let (b, _, lb) = train(&tiny(task, 2, 3), |_| {}).expect("train");
    assert_eq!(a, b, "same seed, different agents");
    assert_eq!(la[1].train_return, lb[1].train_return);
    let (c, _, _) = train(&tiny(task, 2, 4), |_| {}).expect("train");
    assert_ne!(a, c, "the seed has no effect");
}

#[test]
fn ppo_improves_the_hopper_return() {
    let task: Task = "hopper".parse().expect("known");
    let (_, _, logs) = train(&tiny(task, 6, 0), |_| {}).expect("train");
    let first = logs[0].train_return.expect("episodes finished");
    let last = logs[5].train_return.expect("episodes finished");
    assert!(
        last > 1.5 * first,
        "return went from {first:.1} to {last:.1}"
    );
}

#[test]
fn policy_and_demo_files_round_trip() {
    let task: Task = "halfcheetah".parse().expect("known");
    let (agent, _, _) = train(&tiny(task, 1, 0), |_| {}).expect("train");
    let dir = std::env::temp_dir().join(format!("darl-learner-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("tmp dir");
    let pf = PolicyFile {
        task: task.name().into(),
        obs_dim: 17,
        act_dim: 6,
        agent: agent.clone(),
        provenance: Provenance::default(),
    };
    pf.save(&dir.join("policy.bin")).expect("save");
    assert_eq!(PolicyFile::load(&dir.join("policy.bin")).expect("load"), pf);
    // A file whose checksum holds but whose agent does not fit its own header (or
    // whose normalizer clip would make `clamp` panic) is refused at load.
    for broken in [
        PolicyFile {
            act_dim: 5,
            ..pf.clone()
        },
        {
            let mut b = pf.clone();
            b.agent.obs_norm.clip = f32::NAN;
            b
        },
        {
            let mut b = pf.clone();
            b.agent.policy.log_std.pop();
            b
        },
    ] {
        broken.save(&dir.join("broken.bin")).expect("save");
        let err = PolicyFile::load(&dir.join("broken.bin")).expect_err("must refuse");
        assert!(err.to_string().contains("does not fit"), "{err}");
    }
    // Demos hold whole episodes whose rewards sum to the recorded returns, and the
    // deterministic evaluation of the same policy and seed sees the same returns.
    let d = collect_demos(&agent, task, 2, 9, "abc", "test").expect("demos");
    assert_eq!(d.episode_lengths, vec![1000, 1000]);
    assert!(d.truncated[999] && !d.terminated.iter().any(|&t| t));
    let sum: f64 = d.rews[..1000].iter().map(|&r| r as f64).sum();
    assert!((sum - d.episode_returns[0]).abs() < 1e-2);
    // next_obs of step t is obs of step t + 1 within an episode.
    assert_eq!(&d.next_obs[..17], &d.obs[17..34]);
    let e = evaluate(&agent, task, &[DynamicsParams::default()], 2, 9).expect("eval");
    assert!(
        (e.returns[0] - d.episode_returns[0]).abs() < 1e-3,
        "{:?} vs {:?}",
        e.returns,
        d.episode_returns
    );
    d.save(&dir.join("demos.bin")).expect("save");
    assert_eq!(Demos::load(&dir.join("demos.bin")).expect("load"), d);
    // A truncated file is refused with a clear error.
    let bytes = std::fs::read(dir.join("demos.bin")).expect("read");
    std::fs::write(dir.join("cut.bin"), &bytes[..bytes.len() / 2]).expect("write");
    let err = Demos::load(&dir.join("cut.bin"))
        .expect_err("must refuse")
        .to_string();
    assert!(err.contains("checksum"), "{err}");
    let _ = std::fs::remove_dir_all(dir);
}
