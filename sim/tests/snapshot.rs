//! Snapshots rebuild a vector env's state exactly, by replay.

use darl_sim::{Robot, Task, TransferTask, VecEnv};

fn drive(v: &mut VecEnv, steps: usize, t0: usize) -> Vec<f32> {
    let ad = v.task().act_dim();
    let mut trace = Vec::new();
    for t in t0..t0 + steps {
        let a: Vec<f32> = (0..v.len() * ad)
            .map(|i| ((t * 31 + i * 7) as f32 * 0.37).sin())
            .collect();
        v.step(&a).expect("step");
        trace.extend_from_slice(v.obs());
        trace.extend_from_slice(v.rewards());
    }
    trace
}

#[test]
fn restored_vector_env_continues_bit_identically() {
    for task in [Task::new(Robot::Hopper), Task::new(Robot::Ant)] {
        let params = TransferTask::new(task, "gravity".parse().expect("valid"), 3)
            .sample()
            .expect("params");
        let mut a = VecEnv::from_params(task, &params[..4]).expect("venv");
        a.reset(9).expect("reset");
        // Long enough that some episodes end and auto-reset before the snapshot.
        drive(&mut a, 150, 0);
        let snap = a.snapshot().expect("snapshot");
        let mut b = VecEnv::from_params(task, &params[..4]).expect("venv");
        b.reset(1234).expect("reset");
        b.restore(&snap).expect("restore");
        assert_eq!(a.obs(), b.obs(), "{task}: observations after restore");
        let (ta, tb) = (drive(&mut a, 120, 150), drive(&mut b, 120, 150));
        assert!(ta == tb, "{task}: trajectories diverge after restore");
    }
}

#[test]
fn a_snapshot_for_other_dynamics_or_sizes_is_refused() {
    let mut a =
        VecEnv::from_params(Task::new(Robot::Hopper), &vec![Default::default(); 2]).expect("venv");
    a.reset(0).expect("reset");
    drive(&mut a, 10, 0);
    let snap = a.snapshot().expect("snapshot");
    let mut b =
        VecEnv::from_params(Task::new(Robot::Hopper), &vec![Default::default(); 3]).expect("venv");
    b.reset(0).expect("reset");
    assert!(b.restore(&snap).is_err());
    let mut c = VecEnv::from_params(Task::new(Robot::Walker2d), &vec![Default::default(); 2])
        .expect("venv");
    c.reset(0).expect("reset");
    assert!(c.restore(&snap).is_err());
    let heavier = darl_sim::DynamicsParams {
        mass_scale: 1.2,
        ..Default::default()
    };
    let mut d = VecEnv::from_params(Task::new(Robot::Hopper), &vec![heavier; 2]).expect("venv");
    d.reset(0).expect("reset");
    assert!(d.restore(&snap).is_err());
}
