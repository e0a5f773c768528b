//! End-to-end runs of `darl run`: real learner and actor processes on an isolated bus.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

fn tmp(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("darl-e2e-{}-{name}", std::process::id()))
}

fn topology(dir: &Path, iterations: u32, seed: u64) -> PathBuf {
    std::fs::create_dir_all(dir).expect("tmp dir");
    let p = dir.join("topology.toml");
    std::fs::write(&p, format!("task = \"hopper\"\nactors = 2\nenvs_per_actor = 4\nsteps = 125\niterations = {iterations}\nseed = {seed}\n")).expect("write topology");
    p
}

fn start(topo: &Path, out: &Path) -> Child {
    Command::new(env!("CARGO_BIN_EXE_darl"))
        .args([
            "run",
            topo.to_str().expect("utf8"),
            "--out",
            out.to_str().expect("utf8"),
            "--quiet",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("darl runs")
}

fn finish(child: Child) -> serde_json::Value {
    let out = child.wait_with_output().expect("wait");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "darl run failed: {stderr}");
    let stdout = String::from_utf8_lossy(&out.stdout);
    serde_json::from_str(stdout.lines().last().expect("summary line")).expect("JSON summary")
}

fn metrics(out: &Path) -> Vec<serde_json::Value> {
    std::fs::read_to_string(out.join("metrics.jsonl"))
        .expect("metrics written")
        .lines()
        .map(|l| serde_json::from_str(l).expect("JSON line"))
        .collect()
}

/// Per-round training return and policy loss: what must not depend on anything but the seed.
fn fingerprint(m: &[serde_json::Value]) -> Vec<(Option<f64>, f64)> {
    m.iter()
        .map(|r| {
            (
                r["train_return"].as_f64(),
                r["ppo"]["policy_loss"].as_f64().expect("loss"),
            )
        })
        .collect()
}

#[test]
fn learner_and_two_actors_improve_the_true_return() {
    let dir = tmp("learn");
    let summary = finish(start(&topology(&dir, 8, 0), &dir.join("run")));
    assert_eq!(summary["iterations"], 8);
    let m = metrics(&dir.join("run"));
    let first = m[0]["train_return"].as_f64().expect("episodes in round 1");
    let last = m[7]["train_return"].as_f64().expect("episodes in round 8");
    assert!(last > 1.5 * first, "return {first:.1} -> {last:.1}");
    for (i, r) in m.iter().enumerate() {
        assert_eq!(r["iteration"], i as u64 + 1);
        assert_eq!(
            r["env_steps"],
            (i as u64 + 1) * 1000,
            "a round lost or gained samples"
        );
    }
    assert!(dir.join("run/policy.bin").exists());
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_killed_actor_is_restarted_and_no_round_is_lost_or_doubled() {
    let dir = tmp("kill");
    let out = dir.join("run");
    let child = start(&topology(&dir, 40, 1), &out);
    // Wait until a few rounds are done, then SIGKILL actor 0.
    let t0 = Instant::now();
    while metrics_len(&out) < 3 {
        assert!(t0.elapsed() < Duration::from_secs(60), "run did not start");
        std::thread::sleep(Duration::from_millis(50));
    }
    let pids: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("processes.json")).expect("pids"))
            .expect("json");
    let victim = pids["actors"][0].as_u64().expect("actor pid");
    let status = Command::new("kill")
        .args(["-9", &victim.to_string()])
        .status()
        .expect("kill");
    assert!(status.success());
    let summary = finish(child);
    assert!(
        summary["actor_restarts"].as_u64().expect("restarts") >= 1,
        "{summary}"
    );
    assert_eq!(summary["iterations"], 40);
    let m = metrics(&out);
    for (i, r) in m.iter().enumerate() {
        assert_eq!(r["iteration"], i as u64 + 1, "rounds out of order");
        assert_eq!(
            r["env_steps"],
            (i as u64 + 1) * 1000,
            "round {} lost or doubled samples",
            i + 1
        );
    }
    let _ = std::fs::remove_dir_all(dir);
}

fn metrics_len(out: &Path) -> usize {
    std::fs::read_to_string(out.join("metrics.jsonl"))
        .map(|t| t.lines().count())
        .unwrap_or(0)
}

#[test]
fn two_runs_in_parallel_do_not_interfere() {
    let dir = tmp("parallel");
    let topo_a = topology(&dir.join("a"), 5, 7);
    let alone = finish(start(&topo_a, &dir.join("alone")));
    assert_eq!(alone["iterations"], 5);
    let topo_b = topology(&dir.join("b"), 5, 8);
    let (a, b) = (
        start(&topo_a, &dir.join("a-run")),
        start(&topo_b, &dir.join("b-run")),
    );
    let (sa, sb) = (finish(a), finish(b));
    assert_eq!(
        (sa["iterations"].clone(), sb["iterations"].clone()),
        (5.into(), 5.into())
    );
    // Same seed, same numbers, whether or not another run shares the machine and bus.
    assert_eq!(
        fingerprint(&metrics(&dir.join("alone"))),
        fingerprint(&metrics(&dir.join("a-run")))
    );
    assert_ne!(
        fingerprint(&metrics(&dir.join("a-run"))),
        fingerprint(&metrics(&dir.join("b-run")))
    );
    let _ = std::fs::remove_dir_all(dir);
}
