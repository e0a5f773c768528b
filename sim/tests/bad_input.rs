//! Bad input never corrupts or panics: clipping, refusals, non-finite states, auto-reset.

use darl_sim::*;

fn hopper() -> Env {
    EnvBuilder::new("hopper".parse().expect("known"))
        .build()
        .expect("valid")
}

#[test]
fn out_of_range_actions_are_clipped() {
    let (mut a, mut b) = (hopper(), hopper());
    let (mut oa, mut ob) = (vec![0.0; 11], vec![0.0; 11]);
    a.reset(1, &mut oa).expect("reset");
    b.reset(1, &mut ob).expect("reset");
    let ra = a.step(&[5.0, -7.0, 1e6], &mut oa).expect("step");
    let rb = b.step(&[1.0, -1.0, 1.0], &mut ob).expect("step");
    assert_eq!(oa, ob);
    assert_eq!(ra, rb);
    assert!((ra.terms.ctrl_cost - 3e-3).abs() < 1e-7);
}

#[test]
fn non_finite_actions_are_refused_and_leave_the_state_alone() {
    let (mut a, mut b) = (hopper(), hopper());
    let (mut oa, mut ob) = (vec![0.0; 11], vec![0.0; 11]);
    a.reset(2, &mut oa).expect("reset");
    b.reset(2, &mut ob).expect("reset");
    for bad in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
        let err = a.step(&[0.1, bad, 0.0], &mut oa).expect_err("must refuse");
        assert!(
            matches!(err, SimError::NonFiniteAction { index: 1, .. }),
            "{err}"
        );
    }
    assert_eq!(a.elapsed_steps(), 0);
    let ra = a.step(&[0.3, 0.2, 0.1], &mut oa).expect("step");
    let rb = b.step(&[0.3, 0.2, 0.1], &mut ob).expect("step");
    assert_eq!((oa, ra), (ob, rb));
}

#[test]
fn stepping_a_finished_episode_asks_for_reset() {
    let mut e = hopper();
    let mut obs = vec![0.0; 11];
    assert_eq!(e.step(&[0.0; 3], &mut obs), Err(SimError::NeedsReset));
    e.reset(0, &mut obs).expect("reset");
    loop {
        let out = e.step(&[0.0; 3], &mut obs).expect("step");
        if out.terminated || out.truncated {
            break;
        }
    }
    assert_eq!(e.step(&[0.0; 3], &mut obs), Err(SimError::NeedsReset));
}

#[test]
fn a_state_that_blows_up_ends_the_episode_with_a_flag() {
    // Absurd gravity drives the state to infinity within a step or two.
    let mut e = EnvBuilder::new("hopper".parse().expect("known"))
        .dynamics(DynamicsParams {
            gravity_scale: 1e37,
            ..Default::default()
        })
        .build()
        .expect("finite parameters are accepted");
    let mut obs = vec![0.0; 11];
    e.reset(0, &mut obs).expect("reset");
    let mut flagged = None;
    for _ in 0..10 {
        let out = e.step(&[1.0, -1.0, 1.0], &mut obs).expect("step");
        assert!(
            obs.iter().all(|v| v.is_finite()),
            "non-finite obs leaked: {obs:?}"
        );
        assert!(out.reward.is_finite());
        if out.terminated {
            flagged = Some(out);
            break;
        }
    }
    let out = flagged.expect("episode must end");
    assert!(out.nonfinite, "{out:?}");
    assert_eq!(out.reward, 0.0);
}

#[test]
fn invalid_dynamics_are_refused() {
    let t: Task = "walker2d".parse().expect("known");
    for bad in [
        DynamicsParams {
            gravity_scale: f32::NAN,
            ..Default::default()
        },
        DynamicsParams {
            mass_scale: 0.0,
            ..Default::default()
        },
        DynamicsParams {
            damping_scale: DampingScale::PerDof(vec![1.0; 3]),
            ..Default::default()
        },
    ] {
        assert!(matches!(
            EnvBuilder::new(t).dynamics(bad).build(),
            Err(SimError::InvalidParam(_))
        ));
    }
    assert!("gravity+wind".parse::<Perturb>().is_err());
}

#[test]
fn vector_env_auto_resets_and_keeps_the_final_observation() {
    let t: Task = "hopper".parse().expect("known");
    let mut venv = VecEnv::from_params(t, &vec![DynamicsParams::default(); 4]).expect("venv");
    venv.reset(5).expect("reset");
    // Refuses a batch with a NaN anywhere, before any env moves.
    let before = venv.obs().to_vec();
    let mut bad = vec![0.0; 12];
    bad[10] = f32::NAN;
    assert!(venv.step(&bad).is_err());
    assert_eq!(venv.obs(), &before[..]);
    let mut seen_done = false;
    for _ in 0..400 {
        venv.step(&[0.0; 12]).expect("step");
        for i in 0..4 {
            if let Some((ret, len)) = venv.finished_episode(i) {
                seen_done = true;
                let fin = &venv.final_obs()[i * 11..(i + 1) * 11];
                let now = &venv.obs()[i * 11..(i + 1) * 11];
                // The final observation is the fallen state; the current one a fresh start.
                assert!(
                    fin[0] <= 0.7 || fin[1].abs() >= 0.2,
                    "final obs healthy: {fin:?}"
                );
                assert!(
                    (now[0] - 1.25).abs() < 0.01 && now[1].abs() < 0.01,
                    "not reset: {now:?}"
                );
                assert!(len > 20 && ret > 0.0);
            }
        }
    }
    assert!(seen_done, "no episode ended in 400 zero-action steps");
}
