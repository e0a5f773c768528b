//! Scratch probe: fall times, episode lengths, speed.
use darl_sim::*;
use std::time::Instant;
fn main() {
    for name in ["hopper", "walker2d", "halfcheetah", "ant"] {
        let task: Task = name.parse().unwrap();
        for g in [1.0f32, 2.0] {
            let mut env = EnvBuilder::new(task).dynamics(DynamicsParams { gravity_scale: g, ..Default::default() }).build().unwrap();
            let mut obs = vec![0.0; task.obs_dim()];
            env.reset(0, &mut obs).unwrap();
            let zero = vec![0.0; task.act_dim()];
            let mut n = 0; let mut ret = 0.0;
            loop { let o = env.step(&zero, &mut obs).unwrap(); n += 1; ret += o.reward; if o.terminated || o.truncated { break; } }
            println!("{name} g={g} zero-action steps={n} ret={ret:.1} qpos={:?}", &env.qpos()[..4]);
        }
        // random
        let mut rng = 1u64;
        let mut rnd = || { rng ^= rng << 13; rng ^= rng >> 7; rng ^= rng << 17; ((rng >> 40) as f32 / (1u64<<24) as f32) * 2.0 - 1.0 };
        let mut env = EnvBuilder::new(task).build().unwrap();
        let mut obs = vec![0.0; task.obs_dim()];
        env.reset(1, &mut obs).unwrap();
        let mut eps = 0; let mut steps = 0; let t0 = Instant::now(); let mut a = vec![0.0; task.act_dim()];
        let mut maxabs = 0.0f32;
        while steps < 20000 { for x in a.iter_mut() { *x = rnd(); } let o = env.step(&a, &mut obs).unwrap(); steps += 1; for v in &obs { maxabs = maxabs.max(v.abs()); } if o.terminated || o.truncated { eps += 1; env.reset_next(&mut obs).unwrap(); } }
        let dt = t0.elapsed().as_secs_f64();
        println!("{name} random: mean len {:.1}, {:.0} steps/s, max|obs| {maxabs:.1}", steps as f64 / eps.max(1) as f64, steps as f64 / dt);
    }
}
