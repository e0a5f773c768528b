//! Behavioural tests of the robots: each asserts on simulated values.

use darl_sim::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn task(name: &str) -> Task {
    name.parse().expect("known task")
}

fn env(name: &str, dynamics: DynamicsParams) -> Env {
    EnvBuilder::new(task(name))
        .dynamics(dynamics)
        .build()
        .expect("valid env")
}

/// Steps with a constant action until the episode ends; returns (length, outcome).
fn run_constant(env: &mut Env, seed: u64, action: &[f32]) -> (u32, StepOutcome) {
    let mut obs = vec![0.0; env.task().obs_dim()];
    env.reset(seed, &mut obs).expect("reset");
    let mut n = 0;
    loop {
        let out = env.step(action, &mut obs).expect("step");
        n += 1;
        if out.terminated || out.truncated {
            return (n, out);
        }
    }
}

fn gravity(g: f32) -> DynamicsParams {
    DynamicsParams {
        gravity_scale: g,
        ..Default::default()
    }
}

#[test]
fn observation_and_action_sizes_per_task() {
    for name in Task::ALL_NAMES {
        let t = task(name);
        let mut e = env(name, DynamicsParams::default());
        let mut obs = vec![f32::NAN; t.obs_dim()];
        e.reset(0, &mut obs).expect("reset");
        assert!(
            obs.iter().all(|v| v.is_finite()),
            "{name}: reset obs not written"
        );
        let nq = match t.robot {
            Robot::Ant => 15,
            Robot::Humanoid => 24,
            _ => 3 + t.act_dim(),
        };
        assert_eq!(e.qpos().len(), nq, "{name}");
        assert_eq!(e.actuator_gears().len(), t.act_dim(), "{name}");
        let mut short = vec![0.0; t.obs_dim() - 1];
        assert!(matches!(
            e.step(&vec![0.0; t.act_dim()], &mut short),
            Err(SimError::BufferLength { .. })
        ));
        assert!(matches!(
            e.step(&[0.0], &mut obs),
            Err(SimError::ActionLength { .. })
        ));
    }
}

#[test]
fn zero_action_hopper_falls_and_terminates() {
    let mut lengths = Vec::new();
    for seed in 0..5 {
        let mut e = env("hopper", DynamicsParams::default());
        let (n, out) = run_constant(&mut e, seed, &[0.0; 3]);
        assert!(out.terminated && !out.truncated, "seed {seed}: {out:?}");
        let (z, pitch) = (e.qpos()[1], e.qpos()[2]);
        assert!(
            z <= 0.7 || pitch.abs() >= 0.2,
            "ended while healthy: z {z}, pitch {pitch}"
        );
        lengths.push(n);
    }
    let mean = lengths.iter().sum::<u32>() as f32 / lengths.len() as f32;
    // Gymnasium's Hopper-v4 falls in ~149 steps on average, ours in ~147 over 10 seeds
    // (docs/robots.md) and 149 over these 5: within a fifth of it.
    assert!(
        (120.0..180.0).contains(&mean),
        "mean fall length {mean}: {lengths:?}"
    );
}

#[test]
fn doubling_gravity_shortens_the_fall() {
    let mean_len = |g: f32| {
        (0..5)
            .map(|s| run_constant(&mut env("hopper", gravity(g)), s, &[0.0; 3]).0 as f32)
            .sum::<f32>()
            / 5.0
    };
    let (g1, g2) = (mean_len(1.0), mean_len(2.0));
    assert!(g2 < 0.9 * g1, "g=1: {g1} steps, g=2: {g2} steps");
}

#[test]
fn higher_joint_damping_lowers_joint_speed() {
    // Same square-wave torques on HalfCheetah (it never terminates) with 1x and 4x damping.
    let mean_speed = |d: f32| {
        let mut e = env(
            "halfcheetah",
            DynamicsParams {
                damping_scale: DampingScale::Scalar(d),
                ..Default::default()
            },
        );
        let mut obs = vec![0.0; 17];
        e.reset(3, &mut obs).expect("reset");
        let mut sum = 0.0;
        for t in 0..200 {
            let a = if (t / 4) % 2 == 0 { 0.8 } else { -0.8 };
            e.step(&[a; 6], &mut obs).expect("step");
            sum += e.qvel()[3..].iter().map(|v| v.abs()).sum::<f32>();
        }
        sum / 200.0
    };
    let (base, damped) = (mean_speed(1.0), mean_speed(4.0));
    assert!(
        damped < 0.8 * base,
        "mean |joint speed|: 1x {base}, 4x {damped}"
    );
}

#[test]
fn reward_equals_its_decomposition() {
    for name in [
        "hopper",
        "walker2d",
        "halfcheetah",
        "ant",
        "humanoid",
        "energylim-hopper",
        "energylim-ant",
    ] {
        let t = task(name);
        let mut e = env(name, DynamicsParams::default());
        let mut obs = vec![0.0; t.obs_dim()];
        e.reset(11, &mut obs).expect("reset");
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        for _ in 0..50 {
            // Include out-of-range actions: the cost is on the clipped action.
            let a: Vec<f32> = (0..t.act_dim())
                .map(|_| rng.random_range(-1.5..1.5))
                .collect();
            let x0 = e.forward_x();
            let out = e.step(&a, &mut obs).expect("step");
            // The cost is on the model's control: Humanoid's ctrl is 0.4 × action.
            let range = t.ctrl_range();
            let sq: f32 = a.iter().map(|v| (range * v.clamp(-1.0, 1.0)).powi(2)).sum();
            let terms = out.terms;
            let w = t.forward_reward_weight();
            assert!(
                (w * (e.forward_x() - x0) / t.control_dt() - terms.forward).abs() < 1e-3,
                "{name}"
            );
            assert_eq!(terms.healthy, t.healthy_reward());
            assert!(
                (terms.ctrl_cost - t.ctrl_cost_weight() * sq).abs() < 1e-5,
                "{name}"
            );
            let energy = if name.starts_with("energylim") {
                3.0 * sq
            } else {
                0.0
            };
            assert!((terms.energy_cost - energy).abs() < 1e-5, "{name}");
            let total = terms.forward + terms.healthy - terms.ctrl_cost - terms.energy_cost;
            assert!((out.reward - total).abs() < 1e-5, "{name}");
            if out.terminated || out.truncated {
                e.reset(12, &mut obs).expect("reset");
            }
        }
    }
}

fn trajectory(name: &str, seed: u64, steps: usize) -> Vec<u32> {
    let t = task(name);
    let mut e = env(name, DynamicsParams::default());
    let mut obs = vec![0.0; t.obs_dim()];
    e.reset(seed, &mut obs).expect("reset");
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut bits = Vec::new();
    for _ in 0..steps {
        let a: Vec<f32> = (0..t.act_dim())
            .map(|_| rng.random_range(-1.0..1.0))
            .collect();
        let out = e.step(&a, &mut obs).expect("step");
        bits.extend(obs.iter().map(|v| v.to_bits()));
        bits.push(out.reward.to_bits());
        if out.terminated || out.truncated {
            e.reset_next(&mut obs).expect("reset");
        }
    }
    bits
}

#[test]
fn same_seed_gives_bit_identical_trajectories() {
    for name in ["hopper", "walker2d", "halfcheetah", "ant", "humanoid"] {
        let (a, b) = (trajectory(name, 9, 300), trajectory(name, 9, 300));
        assert!(a == b, "{name}: trajectories differ");
        assert!(trajectory(name, 10, 300) != a, "{name}: seed has no effect");
    }
}

fn random_steps_stay_finite(name: &str) {
    random_steps_stay_finite_for(name, 100_000);
}

fn random_steps_stay_finite_for(name: &str, steps: usize) {
    let t = task(name);
    let mut venv = VecEnv::from_params(t, &vec![DynamicsParams::default(); 20]).expect("venv");
    venv.reset(1).expect("reset");
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let mut actions = vec![0.0; 20 * t.act_dim()];
    let (mut terminated, mut truncated) = (0, 0);
    for _ in 0..steps / 20 {
        actions
            .iter_mut()
            .for_each(|a| *a = rng.random_range(-1.0..1.0));
        venv.step(&actions).expect("step");
        assert!(
            venv.obs().iter().all(|v| v.is_finite()),
            "{name}: non-finite observation"
        );
        assert!(
            venv.rewards().iter().all(|v| v.is_finite()),
            "{name}: non-finite reward"
        );
        assert!(
            !venv.nonfinite().iter().any(|&f| f),
            "{name}: state became non-finite"
        );
        terminated += venv.terminated().iter().filter(|&&f| f).count();
        truncated += venv.truncated().iter().filter(|&&f| f).count();
    }
    if t.robot == Robot::HalfCheetah {
        assert_eq!(terminated, 0, "HalfCheetah terminated");
        assert_eq!(truncated, 100, "100k steps are 100 full episodes");
    } else {
        assert!(terminated > 0, "{name}: random actions never fell");
    }
}

#[test]
fn hopper_100k_random_steps_without_nan() {
    random_steps_stay_finite("hopper");
}
#[test]
fn walker2d_100k_random_steps_without_nan() {
    random_steps_stay_finite("walker2d");
}
#[test]
fn halfcheetah_100k_random_steps_without_nan_and_never_terminates() {
    random_steps_stay_finite("halfcheetah");
}
#[test]
fn ant_100k_random_steps_without_nan() {
    random_steps_stay_finite("ant");
}
#[test]
fn humanoid_20k_random_steps_without_nan() {
    // 20k: the Humanoid steps at a twentieth of the Hopper's rate (about 850 episodes).
    random_steps_stay_finite_for("humanoid", 20_000);
}

#[test]
fn humanoid_terminates_outside_its_healthy_height() {
    // Gymnasium v4: healthy while 1.0 < torso z < 2.0; the reward pays 5 on every
    // step, the terminating one included.
    let t = task("humanoid");
    let mut e = env("humanoid", DynamicsParams::default());
    let mut obs = vec![0.0; t.obs_dim()];
    e.reset(3, &mut obs).expect("reset");
    assert!((obs[0] - 1.4).abs() < 0.011, "torso z {}", obs[0]);
    let (steps, last) = run_constant(&mut e, 3, &[0.0; 17]);
    assert!(last.terminated && !last.truncated);
    assert!(e.qpos()[2] <= 1.0, "ended at torso z {}", e.qpos()[2]);
    assert_eq!(last.terms.healthy, 5.0);
    // MuJoCo's unactuated Humanoid-v4 falls after 40.2 steps (10 seeds,
    // results/bench/sim_humanoid.jsonl); ours after 39.7.
    assert!((30..=50).contains(&steps), "fell after {steps} steps");
}

#[test]
fn disable_ant_back_legs_are_crippled() {
    let normal = env("ant", DynamicsParams::default());
    let mut crippled = env("disable-ant", DynamicsParams::default());
    let mut obs = vec![0.0; 27];
    crippled.reset(0, &mut obs).expect("reset");
    let mut n = env("ant", DynamicsParams::default());
    n.reset(0, &mut obs).expect("reset");
    assert_eq!(n.actuator_gears(), vec![150.0; 8]);
    let _ = normal;
    // Actuators in XML order: hip_4, ankle_4, hip_1, ankle_1, hip_2, ankle_2, hip_3, ankle_3;
    // legs 3 and 4 are the crippled ones.
    assert_eq!(
        crippled.actuator_gears(),
        vec![1.0, 1.0, 30.0, 30.0, 30.0, 30.0, 1.0, 1.0]
    );
    // Their links are half as long.
    let len = |c: &([f32; 3], [f32; 3], f32)| {
        (0..3)
            .map(|k| (c.0[k] - c.1[k]).powi(2))
            .sum::<f32>()
            .sqrt()
    };
    let mut lens: Vec<f32> = crippled
        .capsules()
        .iter()
        .map(len)
        .filter(|&l| l > 0.0)
        .collect();
    lens.sort_by(f32::total_cmp);
    let full: Vec<f32> = n.capsules().iter().map(len).filter(|&l| l > 0.0).collect();
    assert!(
        lens[0] < 0.15 && full.iter().all(|&l| l > 0.25),
        "{lens:?} vs {full:?}"
    );
    // Full torque on every hip: the crippled hips barely move.
    crippled.reset(0, &mut obs).expect("reset");
    let q0 = crippled.qpos().to_vec();
    for _ in 0..5 {
        crippled
            .step(&[1.0, 0.0, 1.0, 0.0, 1.0, 0.0, 1.0, 0.0], &mut obs)
            .expect("step");
    }
    let moved = |j: usize| (crippled.qpos()[7 + j] - q0[7 + j]).abs();
    // qpos joint order: hip_1, ankle_1, hip_2, ankle_2, hip_3, ankle_3, hip_4, ankle_4.
    let (working, broken) = (moved(0).min(moved(2)), moved(4).max(moved(6)));
    assert!(
        broken < 0.2 * working,
        "working hips moved {working}, crippled {broken}"
    );
}

#[test]
fn transfer_task_parameters_follow_the_protocol() {
    let t = task("hopper");
    let perturb: Perturb = "gravity+dof_damping".parse().expect("valid");
    let tt = TransferTask::new(t, perturb, 42);
    let envs = tt.sample().expect("sample");
    assert_eq!(envs.len(), TRANSFER_ENVS);
    assert_eq!(
        envs,
        tt.sample().expect("sample"),
        "not reproducible from the seed"
    );
    assert_ne!(
        envs,
        TransferTask::new(t, perturb, 43).sample().expect("sample")
    );
    let xi = tt.xi;
    assert_eq!(xi, 1.5);
    let mut exps = Vec::new();
    for p in &envs {
        assert_eq!(
            (p.mass_scale, p.friction_scale),
            (1.0, 1.0),
            "unperturbed parameters moved"
        );
        exps.push(p.gravity_scale.ln() / PERTURB_BASE.ln());
        let DampingScale::PerDof(d) = &p.damping_scale else {
            panic!("per-dof damping expected")
        };
        assert_eq!(d.len(), 3);
        exps.extend(d.iter().map(|v| v.ln() / PERTURB_BASE.ln()));
    }
    // Exponents are U(-xi, xi): inside the range, centred, and spread over thirds of it.
    assert!(exps.iter().all(|u| u.abs() <= xi + 1e-5));
    let mean = exps.iter().sum::<f32>() / exps.len() as f32;
    assert!(mean.abs() < 0.35, "mean exponent {mean}");
    for k in 0..3 {
        let lo = -xi + k as f32 * 2.0 * xi / 3.0;
        let frac = exps
            .iter()
            .filter(|&&u| u >= lo && u < lo + 2.0 * xi / 3.0)
            .count() as f32
            / exps.len() as f32;
        assert!((0.15..0.52).contains(&frac), "third {k}: {frac}");
    }
    // Adding a parameter leaves the others' draws alone.
    let g_only = TransferTask::new(t, "gravity".parse().expect("valid"), 42)
        .sample()
        .expect("sample");
    let g = |v: &[DynamicsParams]| v.iter().map(|p| p.gravity_scale).collect::<Vec<_>>();
    assert_eq!(g(&g_only), g(&envs));
    // Each env's parameters can be read out of the vector env.
    let venv = VecEnv::from_params(t, &envs).expect("venv");
    let row = &venv.params_flat()[flat_len(3)..2 * flat_len(3)];
    assert_eq!(row[0], envs[1].gravity_scale);
    assert_eq!(row[3], envs[1].damping_scale.get(0));
    assert_eq!(
        TransferTask::new(task("energylim-hopper"), perturb, 0).xi,
        0.5
    );
}

#[test]
fn energylim_tasks_use_the_smaller_xi() {
    for name in [
        "energylim-hopper",
        "energylim-walker2d",
        "energylim-halfcheetah",
        "energylim-ant",
    ] {
        assert_eq!(task(name).default_xi(), 0.5);
    }
}

/// `reset_noise(0)` starts every episode at the model's exact initial state (Hopper:
/// torso at 1.25 m, everything else 0), `reset_noise(1)` is the default bit for bit,
/// and a negative or non-finite scale is refused.
#[test]
fn reset_noise_scales_the_start_and_zero_gives_the_exact_initial_state() {
    let task: Task = "hopper".parse().expect("task");
    let mut obs = vec![0.0; task.obs_dim()];
    let mut quiet = EnvBuilder::new(task).reset_noise(0.0).build().expect("env");
    quiet.reset(7, &mut obs).expect("reset");
    assert_eq!(obs[0], 1.25);
    assert!(obs[1..].iter().all(|v| *v == 0.0), "{obs:?}");
    let (mut a, mut b) = (obs.clone(), obs.clone());
    EnvBuilder::new(task)
        .build()
        .expect("env")
        .reset(7, &mut a)
        .expect("reset");
    EnvBuilder::new(task)
        .reset_noise(1.0)
        .build()
        .expect("env")
        .reset(7, &mut b)
        .expect("reset");
    assert_eq!(a, b);
    assert_ne!(a, obs, "the default start is noisy");
    for bad in [-1.0, f32::NAN] {
        assert!(EnvBuilder::new(task).reset_noise(bad).build().is_err());
    }
}

#[test]
fn joint_limits_hold_under_full_torque_both_ways() {
    // HalfCheetah's hinge ranges (half_cheetah.xml, radians), qpos[3..9]. Full torque one
    // way, then the other, drives every joint into a limit; the soft limit overshoots by
    // up to 0.1 rad here but must hold, and every joint must reach its range's end (limits engaged).
    let ranges = [
        [-0.52, 1.05],
        [-0.785, 0.785],
        [-0.4, 0.785],
        [-1.0, 0.7],
        [-1.2, 0.87],
        [-0.5, 0.5],
    ];
    let mut e = env("halfcheetah", DynamicsParams::default());
    let mut obs = vec![0.0; 17];
    e.reset(5, &mut obs).expect("reset");
    let (mut lo, mut hi) = ([f32::MAX; 6], [f32::MIN; 6]);
    for t in 0..400 {
        let a = if (t / 100) % 2 == 0 { 1.0 } else { -1.0 };
        e.step(&[a; 6], &mut obs).expect("step");
        for (j, q) in e.qpos()[3..9].iter().enumerate() {
            lo[j] = lo[j].min(*q);
            hi[j] = hi[j].max(*q);
        }
    }
    for (j, r) in ranges.iter().enumerate() {
        assert!(
            lo[j] > r[0] - 0.15 && hi[j] < r[1] + 0.15,
            "joint {j}: reached [{}, {}], range {r:?}",
            lo[j],
            hi[j]
        );
        assert!(
            lo[j] < r[0] + 0.1 || hi[j] > r[1] - 0.1,
            "joint {j}: [{}, {}] never reached an end of {r:?}",
            lo[j],
            hi[j]
        );
    }
}
