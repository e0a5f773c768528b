//! Scratch: random steps of one task (for profiling).
use darl_sim::*;
fn main() {
    let name = std::env::args().nth(1).unwrap_or("halfcheetah".into());
    let task: Task = name.parse().unwrap();
    let mut env = EnvBuilder::new(task).build().unwrap();
    let mut obs = vec![0.0; task.obs_dim()];
    env.reset(1, &mut obs).unwrap();
    let mut rng = 1u64;
    let mut a = vec![0.0; task.act_dim()];
    let t0 = std::time::Instant::now();
    for _ in 0..50000 {
        for x in a.iter_mut() { rng ^= rng << 13; rng ^= rng >> 7; rng ^= rng << 17; *x = ((rng >> 40) as f32 / (1u64 << 24) as f32) * 2.0 - 1.0; }
        let o = env.step(&a, &mut obs).unwrap();
        if o.terminated || o.truncated { env.reset_next(&mut obs).unwrap(); }
    }
    println!("{:.0} steps/s", 50000.0 / t0.elapsed().as_secs_f64());
}
