//! Runs the real `darl` binary and checks what it prints and writes.

use std::process::Command;

fn darl(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_darl"))
        .args(args)
        .output()
        .expect("the darl binary runs");
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn last_json(stdout: &str) -> serde_json::Value {
    let line = stdout.lines().last().expect("some output");
    serde_json::from_str(line).expect("last line is JSON")
}

#[test]
fn rollout_prints_a_json_summary_and_gravity_shortens_zero_action_episodes() {
    let run = |g: &str| {
        let (ok, out, err) = darl(&[
            "rollout",
            "--task",
            "hopper",
            "--policy",
            "zero",
            "--episodes",
            "3",
            "--seed",
            "1",
            "--gravity-scale",
            g,
        ]);
        assert!(ok, "{err}");
        last_json(&out)
    };
    let (normal, heavy) = (run("1"), run("2"));
    let len = |v: &serde_json::Value| v["mean_length"].as_f64().expect("mean_length");
    assert!(normal["mean_return"].as_f64().expect("mean_return") > 0.0);
    assert!(len(&heavy) < len(&normal), "{normal} vs {heavy}");
    assert_eq!(normal["episodes"], 3);
}

#[test]
fn bench_sim_reports_throughput() {
    let (ok, out, err) = darl(&[
        "bench",
        "sim",
        "--task",
        "halfcheetah",
        "--envs",
        "20",
        "--steps",
        "2000",
    ]);
    assert!(ok, "{err}");
    let v = last_json(&out);
    assert_eq!(v["task"], "halfcheetah");
    assert_eq!(v["envs"], 20);
    assert_eq!(v["steps"], 2000);
    assert!(v["steps_per_sec"].as_f64().expect("rate") > 0.0);
}

#[test]
fn render_writes_a_png() {
    let dir = std::env::temp_dir().join(format!("darl-render-{}", std::process::id()));
    let file = dir.join("walker.png");
    let (ok, out, err) = darl(&[
        "render",
        "--task",
        "walker2d",
        "--steps",
        "30",
        "--out",
        file.to_str().expect("utf8"),
    ]);
    assert!(ok, "{err}");
    let bytes = std::fs::read(&file).expect("png written");
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    assert!(bytes.len() > 10_000, "suspiciously small image");
    assert_eq!(last_json(&out)["task"], "walker2d");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn bad_arguments_fail_with_a_message() {
    let (ok, _, err) = darl(&["rollout", "--task", "humanoid"]);
    assert!(!ok);
    assert!(err.contains("unknown task"), "{err}");
    let (ok, _, err) = darl(&["rollout", "--gravity-scale=-1"]);
    assert!(!ok);
    assert!(err.contains("gravity_scale"), "{err}");
}
