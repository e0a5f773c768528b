//! Runs the real `darl` binary and checks what it prints and writes.

mod common;

use common::{TempDir, darl, last_json};
use std::path::Path;
use std::process::Command;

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
fn bench_layers_times_every_layer_of_a_member_both_ways() {
    let (ok, out, err) = darl(&["bench", "layers", "--rows", "64", "--reps", "40"]);
    assert!(ok, "{err}");
    let lines: Vec<serde_json::Value> = out
        .lines()
        .map(|l| serde_json::from_str(l).expect("JSON lines"))
        .collect();
    assert_eq!(lines.len(), 10, "nine layers and the summary: {out}");
    let us = |v: &serde_json::Value, f: &str| v[f].as_f64().expect(f);
    let (gemm, kernel): (f64, f64) = lines[..9]
        .iter()
        .map(|l| (us(l, "gemm_us"), us(l, "kernel_us")))
        .fold((0.0, 0.0), |(a, b), (g, k)| (a + g, b + k));
    let total = &lines[9];
    assert!(gemm > 0.0 && kernel > 0.0);
    assert!(
        (us(total, "member_gemm_us") - gemm).abs() < 1e-6 * gemm,
        "{total}"
    );
    assert!(
        (us(total, "speedup") - gemm / kernel).abs() < 1e-6,
        "{total}"
    );
    assert_eq!(lines[8]["n"], 1);
}

#[test]
fn render_writes_a_png() {
    let tmp = TempDir::new("render");
    let dir = tmp.path().to_path_buf();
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
}

#[test]
fn bad_arguments_fail_with_a_message() {
    let (ok, _, err) = darl(&["rollout", "--task", "cartpole"]);
    assert!(!ok);
    assert!(err.contains("unknown task"), "{err}");
    let (ok, _, err) = darl(&["rollout", "--gravity-scale=-1"]);
    assert!(!ok);
    assert!(err.contains("gravity_scale"), "{err}");
}

#[cfg(target_os = "linux")]
#[test]
fn a_full_stdout_is_an_error_not_a_panic() {
    // /dev/full refuses every write: the JSON line cannot be printed.
    let full = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .expect("/dev/full");
    let out = Command::new(env!("CARGO_BIN_EXE_darl"))
        .args([
            "rollout",
            "--task",
            "hopper",
            "--policy",
            "zero",
            "--episodes",
            "1",
        ])
        .stdout(full)
        .output()
        .expect("spawn darl");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("darl: error: writing to stdout"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn an_expert_run_resumes_for_more_rounds() {
    let tmp = TempDir::new("expert-resume");
    let run = tmp.path().join("run");
    let run = run.to_str().expect("utf8");
    let base = [
        "expert", "--task", "hopper", "--scale", "tiny", "--seed", "2", "--quiet",
    ];
    let (ok, _, err) = darl(&[&base[..], &["--rounds", "3", "--out", run]].concat());
    assert!(ok, "{err}");
    // Refused: no --rounds, another task.
    let (ok, _, err) = darl(&[&base[..], &["--resume", "--out", run]].concat());
    assert!(!ok && err.contains("--rounds"), "{err}");
    let (ok, _, err) = darl(&[
        "expert", "--task", "walker2d", "--scale", "tiny", "--resume", "--rounds", "5", "--out",
        run,
    ]);
    assert!(!ok && err.contains("trains hopper"), "{err}");
    let (ok, out, err) = darl(&[&base[..], &["--resume", "--rounds", "5", "--out", run]].concat());
    assert!(ok, "{err}");
    assert_eq!(last_json(&out)["env_steps"], 5_000);
    let rounds: Vec<u64> = common::metrics(std::path::Path::new(run))
        .iter()
        .map(|m| m["iteration"].as_u64().expect("iteration"))
        .collect();
    assert_eq!(rounds, vec![1, 2, 3, 4, 5], "each round once");
}

#[test]
fn expert_then_demos_then_eval_policy_and_rollout_with_the_file() {
    let tmp = TempDir::new("expert");
    let dir = tmp.path().to_path_buf();
    let d = |name: &str| dir.join(name).to_str().expect("utf8").to_string();
    let (ok, out, err) = darl(&[
        "expert",
        "--task",
        "hopper",
        "--iterations",
        "2",
        "--seed",
        "1",
        "--out",
        &d("run"),
    ]);
    assert!(ok, "{err}");
    let summary = last_json(&out);
    assert_eq!(summary["env_steps"], 20_000);
    let policy = d("run/policy.bin");
    let metrics = std::fs::read_to_string(dir.join("run/metrics.jsonl")).expect("metrics written");
    assert_eq!(metrics.lines().count(), 2);
    // By default the expert trains through the bus, recorded and audited.
    let (ok, out, err) = darl(&["audit", &d("run/run.mcap")]);
    assert!(ok, "{err}");
    assert_eq!(last_json(&out)["topics"]["/darl/trajectory"], 4);
    assert!(
        std::fs::metadata(dir.join("run/learning_curve.png"))
            .expect("curve")
            .len()
            > 5_000
    );

    let (ok, out, err) = darl(&[
        "demos",
        "--task",
        "hopper",
        "--policy",
        &policy,
        "--episodes",
        "2",
        "--out",
        &d("demos.bin"),
        "--npz",
        &d("demos.npz"),
    ]);
    assert!(ok, "{err}");
    let demos = last_json(&out);
    let transitions = demos["transitions"].as_u64().expect("count") as usize;
    assert_eq!(demos["episodes"], 2);
    // The .npz holds the six arrays with .npy headers of the right shapes.
    let mut zip = zip::ZipArchive::new(std::fs::File::open(dir.join("demos.npz")).expect("npz"))
        .expect("zip");
    for (name, shape) in [
        ("obs", format!("({transitions}, 11)")),
        ("acts", format!("({transitions}, 3)")),
        ("rews", format!("({transitions},)")),
        ("terminated", format!("({transitions},)")),
    ] {
        let mut f = zip.by_name(&format!("{name}.npy")).expect("array present");
        let mut bytes = Vec::new();
        std::io::Read::read_to_end(&mut f, &mut bytes).expect("read");
        assert_eq!(&bytes[..6], b"\x93NUMPY");
        let header = String::from_utf8_lossy(
            &bytes[10..10 + u16::from_le_bytes([bytes[8], bytes[9]]) as usize],
        )
        .to_string();
        assert!(
            header.contains(&format!("'shape': {shape}")),
            "{name}: {header}"
        );
        assert_eq!((10 + header.len()) % 64, 0, "npy header not aligned");
    }

    let (ok, out, err) = darl(&[
        "eval-policy",
        "--task",
        "hopper",
        "--policy",
        &policy,
        "--episodes",
        "4",
        "--perturb",
        "gravity",
        "--seed",
        "2",
    ]);
    assert!(ok, "{err}");
    let eval = last_json(&out);
    assert_eq!(eval["perturb"], "gravity");
    assert_eq!(eval["xi"], 1.5);
    assert!(eval["std_return"].as_f64().expect("std") >= 0.0);
    let (ok, out, err) = darl(&[
        "rollout",
        "--task",
        "hopper",
        "--policy",
        &policy,
        "--episodes",
        "2",
    ]);
    assert!(ok, "{err}");
    assert!(last_json(&out)["mean_length"].as_f64().expect("length") > 0.0);
    // The wrong task for a policy file is an error, not a crash.
    let (ok, _, err) = darl(&["rollout", "--task", "ant", "--policy", &policy]);
    assert!(!ok && err.contains("trained on hopper"), "{err}");
    let (ok, _, err) = darl(&[
        "eval-policy",
        "--task",
        "hopper",
        "--policy",
        &d("demos.bin"),
    ]);
    assert!(!ok && err.contains("not a DARL"), "{err}");
}

#[test]
fn demo_runs_the_whole_story_learn_serve_transfer() {
    let tmp = TempDir::new("demo");
    let dir = tmp.path().to_path_buf();
    // From the repository root, as the README runs it (the demo reads the shipped demos).
    let o = Command::new(env!("CARGO_BIN_EXE_darl"))
        .args(["demo", "--out", dir.to_str().expect("utf8")])
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
        .output()
        .expect("darl demo runs");
    let (out, err) = (
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr),
    );
    assert!(o.status.success(), "{err}");
    // For a person: a line per stage, a summary naming the files to open; the JSON
    // in the run folder.
    for k in 1..=6 {
        assert!(err.contains(&format!("[{k}/6] ")), "stage {k}: {err}");
    }
    assert!(
        out.contains("reward consistency") && out.contains("learning_curve.png"),
        "{out}"
    );
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).expect("json"))
            .expect("summary.json");
    assert!(
        v["gravity_length_correlation"].as_f64().expect("corr") < -0.5,
        "{v}"
    );
    assert!(v["learned_members"].as_u64().expect("members") >= 1, "{v}");
    let rc = v["transfer_rc"].as_f64().expect("rc");
    assert!((0.0..=1.0).contains(&rc), "{v}");
    // Fresh PPO in the 20 perturbed envs improves on the true reward, and on the served
    // learned one (which rewards staying up like the demonstrations do).
    for k in ["oracle_returns", "transfer_returns"] {
        let first = v[k][0].as_f64().expect("first window");
        let last = v[k][1].as_f64().expect("last window");
        assert!(last > 1.5 * first, "{k}: {first} -> {last}");
    }
    for f in [
        "fall_length_vs_gravity.png",
        "robot.png",
        "bench_sim.json",
        "learn/reward.ensemble",
        "transfer-darl/transfer.json",
        "transfer-darl/run.mcap",
        "transfer-oracle/transfer.json",
    ] {
        assert!(dir.join(f).exists(), "{f} missing");
    }
}

#[test]
fn expert_in_process_at_tiny_scale_trains_without_a_bus() {
    let tmp = TempDir::new("expert-ip");
    let dir = tmp.path().to_path_buf();
    let run = dir.join("run");
    let (ok, out, err) = darl(&[
        "expert",
        "--task",
        "hopper",
        "--scale",
        "tiny",
        "--iterations",
        "3",
        "--in-process",
        "--out",
        run.to_str().expect("utf8"),
    ]);
    assert!(ok, "{err}");
    assert_eq!(last_json(&out)["env_steps"], 3_000);
    assert!(run.join("policy.bin").exists());
    assert!(
        !run.join("run.mcap").exists(),
        "in-process runs record nothing"
    );
    // `darl ppo-health` reads the learner's metrics as the learner writes them.
    let health = dir.join("health");
    let (ok, out, err) = darl(&[
        "ppo-health",
        &format!("hopper={}", run.display()),
        "--window",
        "2",
        "--out",
        health.to_str().expect("utf8"),
    ]);
    assert!(ok, "{err}");
    let h = &last_json(&out)["runs"][0];
    assert_eq!(
        (h["label"].as_str(), h["rounds"].as_u64()),
        (Some("hopper"), Some(3))
    );
    let kl = h["median_kl_first"].as_f64().expect("a KL");
    assert!(kl.is_finite() && kl >= 0.0, "{h}");
    let json: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(health.join("ppo-health.json")).expect("ppo-health.json"),
    )
    .expect("json");
    assert_eq!(json["runs"][0]["windows"].as_array().map(Vec::len), Some(2));
    assert!(health.join("ppo-health.png").exists());
    // A folder with no learner's metrics is refused by name.
    let (ok, _, err) = darl(&["ppo-health", health.to_str().expect("utf8")]);
    assert!(!ok && err.contains("metrics.jsonl"), "{err}");
}

#[test]
fn bench_pipeline_reports_throughput_and_bus_share() {
    let tmp = TempDir::new("bench-pipe");
    let dir = tmp.path().to_path_buf();
    let (ok, out, err) = darl(&[
        "bench",
        "pipeline",
        "--rounds",
        "2",
        "--out",
        dir.to_str().expect("utf8"),
    ]);
    assert!(ok, "{err}");
    let j = last_json(&out);
    assert_eq!(j["samples_per_round"], 10_000);
    assert_eq!(j["rounds_timed"], 1);
    let f = j["bus_time_fraction"].as_f64().expect("fraction");
    assert!(f > 0.0 && f < 1.0, "{j}");
    assert!(j["env_steps_per_sec"].as_f64().expect("rate") > 0.0);
}

fn shipped_demos(task: &str) -> String {
    format!(
        "{}/../data/experts/{task}/demos.bin",
        env!("CARGO_MANIFEST_DIR")
    )
}

/// `darl <words>` followed by `--demos`, `--out`, `--learn-dir` and `--runs-dir`, each
/// path a whole argument (a checkout's path may hold spaces).
fn compare_argv(words: &str, demos: &str, out: &Path, learn: &Path, runs: &Path) -> Vec<String> {
    let mut v: Vec<String> = words.split_whitespace().map(String::from).collect();
    for (flag, path) in [
        ("--demos", Path::new(demos)),
        ("--out", out),
        ("--learn-dir", learn),
        ("--runs-dir", runs),
    ] {
        v.push(flag.into());
        v.push(path.to_str().expect("utf8").into());
    }
    v
}

/// [`darl`] with owned arguments.
fn darl_owned(args: &[String]) -> (bool, String, String) {
    darl(&args.iter().map(String::as_str).collect::<Vec<_>>())
}

#[test]
fn learn_writes_an_ensemble_that_ensemble_info_describes() {
    let tmp = TempDir::new("learn");
    let dir = tmp.path().to_path_buf();
    let run = dir.join("run");
    let (ok, out, err) = darl(&[
        "learn",
        "--task",
        "hopper",
        "--algo",
        "darl",
        "--scale",
        "tiny",
        "--iterations",
        "2",
        "--demos",
        &shipped_demos("hopper"),
        "--out",
        run.to_str().expect("utf8"),
        "--quiet",
    ]);
    assert!(ok, "{err}");
    let s = last_json(&out);
    // DARL on hopper: g_steps = 5 PPO rounds per iteration, one member per iteration.
    assert_eq!(s["rounds"], 10);
    assert_eq!(s["iterations"], 2);
    assert_eq!(s["members"], 2);
    assert_eq!(s["audit_ok"], true);
    let ens = run.join("reward.ensemble");
    let (ok, out, err) = darl(&["ensemble", "info", ens.to_str().expect("utf8")]);
    assert!(ok, "{err}");
    let info = last_json(&out);
    assert_eq!(info["task"], "hopper");
    assert_eq!(info["algo"], "darl");
    assert_eq!(info["members"], 2);
    assert_eq!(
        (info["obs_dim"].clone(), info["act_dim"].clone()),
        (11.into(), 3.into())
    );
    assert_eq!(info["encoders"], true);
    // A truncated ensemble is refused with a message, not read.
    let bytes = std::fs::read(&ens).expect("ensemble");
    let cut = dir.join("cut.ensemble");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).expect("write");
    let (ok, _, err) = darl(&["ensemble", "info", cut.to_str().expect("utf8")]);
    assert!(!ok);
    assert!(err.contains("cut.ensemble"), "{err}");
}

/// The kernels sum in one order on every CPU: a reward learned with the portable copy
/// (what a CPU without AVX2 runs) is the one the fastest copy here learns, bit for bit
/// (its digest), through the whole multi-process run. A bad pin is refused.
#[test]
fn a_reward_is_the_same_whichever_copy_of_the_kernels_learns_it() {
    let tmp = TempDir::new("learn-isa");
    let learn = |isa: Option<&str>, name: &str| {
        let run = tmp.path().join(name);
        let mut cmd = Command::new(env!("CARGO_BIN_EXE_darl"));
        cmd.args([
            "learn", "--task", "hopper", "--algo", "gail", "--scale", "tiny",
        ])
        .args([
            "--iterations",
            "1",
            "--demos",
            &shipped_demos("hopper"),
            "--quiet",
        ])
        .arg("--out")
        .arg(&run)
        .env_remove("DARL_NN_ISA");
        if let Some(isa) = isa {
            cmd.env("DARL_NN_ISA", isa);
        }
        let out = cmd.output().expect("the darl binary runs");
        let err = String::from_utf8_lossy(&out.stderr).into_owned();
        assert!(out.status.success(), "{isa:?}: {err}");
        last_json(&String::from_utf8_lossy(&out.stdout))
    };
    let native = learn(None, "native");
    let portable = learn(Some("portable"), "portable");
    assert_eq!(portable["nn_isa"], "portable");
    assert_eq!(
        native["reward_digest"], portable["reward_digest"],
        "{native} vs {portable}"
    );
    assert_eq!(native["last_true_return"], portable["last_true_return"]);
    let out = Command::new(env!("CARGO_BIN_EXE_darl"))
        .args(["ensemble", "info", "x.ensemble"])
        .env("DARL_NN_ISA", "sse9")
        .output()
        .expect("the darl binary runs");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && err.contains("DARL_NN_ISA"),
        "{err}"
    );
}

#[test]
fn learn_refuses_demos_of_another_task_and_unknown_algos_without_leaving_output() {
    let tmp = TempDir::new("learn-bad");
    let dir = tmp.path().to_path_buf();
    let run = dir.join("run");
    let (ok, _, err) = darl(&[
        "learn",
        "--task",
        "hopper",
        "--scale",
        "tiny",
        "--demos",
        &shipped_demos("walker2d"),
        "--out",
        run.to_str().expect("utf8"),
    ]);
    assert!(!ok);
    assert!(err.contains("walker2d") && err.contains("hopper"), "{err}");
    assert!(!run.join("reward.ensemble").exists());
    let (ok, _, err) = darl(&["learn", "--task", "hopper", "--algo", "gial"]);
    assert!(!ok);
    assert!(err.contains("unknown algo 'gial'"), "{err}");
    // Same through a topology file.
    std::fs::create_dir_all(&dir).expect("dir");
    let topo = dir.join("t.toml");
    std::fs::write(
        &topo,
        format!(
            "task = \"hopper\"\nactors = 1\nsteps = 10\nrounds = 1\nalgo = \"gial\"\ndemos = \"{}\"\n",
            shipped_demos("hopper")
        ),
    )
    .expect("write");
    let (ok, _, err) = darl(&[
        "run",
        topo.to_str().expect("utf8"),
        "--out",
        run.to_str().expect("utf8"),
    ]);
    assert!(!ok);
    assert!(err.contains("unknown algo 'gial'"), "{err}");
}

/// GAIL-E's reward in a comparison is made from GAIL's run (which keeps its
/// snapshots): no learning of its own, and the reward `darl learn --algo gail-e` of
/// the same seed learns, to the bit.
#[test]
fn compare_makes_gail_e_from_gails_run_with_gail_e_s_own_reward() {
    let tmp = TempDir::new("gail-e");
    let dir = tmp.path().to_path_buf();
    let (res, learn) = (dir.join("res"), dir.join("learn"));
    let demos = shipped_demos("hopper");
    let path = |p: &std::path::Path| p.to_str().expect("utf8").to_string();
    let args = compare_argv(
        "compare --task hopper --perturb gravity --algos gail-e --seeds 1 --scale tiny \
         --learn-only --quiet",
        &demos,
        &res,
        &learn,
        &dir.join("runs"),
    );
    let (ok, out, err) = darl_owned(&args);
    assert!(ok, "{err}");
    let (gail, gail_e) = (learn.join("gail-i2-s0"), learn.join("gail-e-i2-s0"));
    assert_eq!(last_json(&out), serde_json::json!([&gail_e]));
    assert!(
        err.contains("learned gail seed 0") && !err.contains("learned gail-e"),
        "GAIL is learned, GAIL-E is not: {err}"
    );
    let read = |p: std::path::PathBuf| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(&p).expect("file")).expect("JSON")
    };
    let derived = read(gail_e.join("learn.json"));
    assert_eq!(derived["algo"], "gail-e");
    assert_eq!(derived["derived_from"], path(&gail));
    assert_eq!(derived["members"], 2, "H = 1 on Hopper: one per iteration");
    assert!(gail.join("snapshots.ensemble").exists());
    // The comparison's record keeps the (shared) run's course.
    let record = read(res.join("learn/gail-e-s0.json"));
    assert_eq!(
        record["reward_iterations"].as_array().map(Vec::len),
        Some(2)
    );
    // GAIL-E learned on its own: the same reward.
    let own = dir.join("own");
    let (ok, out, err) = darl(&[
        "learn",
        "--task",
        "hopper",
        "--algo",
        "gail-e",
        "--scale",
        "tiny",
        "--iterations",
        "2",
        "--seed",
        "0",
        "--demos",
        &demos,
        "--quiet",
        "--out",
        &path(&own),
    ]);
    assert!(ok, "{err}");
    let learned = last_json(&out);
    assert_eq!(learned["members"], 2);
    assert_eq!(learned["reward_digest"], derived["reward_digest"]);
    assert_eq!(learned["eval_true_return"], derived["eval_true_return"]);
    // Snapshots of another GAIL run beside GAIL's reward are refused, not exported.
    let other = dir.join("other");
    let (ok, _, err) = darl(&[
        "learn",
        "--task",
        "hopper",
        "--algo",
        "gail",
        "--scale",
        "tiny",
        "--iterations",
        "2",
        "--seed",
        "1",
        "--demos",
        &demos,
        "--quiet",
        "--out",
        &path(&other),
    ]);
    assert!(ok, "{err}");
    std::fs::copy(
        other.join("snapshots.ensemble"),
        gail.join("snapshots.ensemble"),
    )
    .expect("copy");
    std::fs::remove_dir_all(&gail_e).expect("remove");
    let (ok, _, err) = darl_owned(&args);
    assert!(!ok && err.contains("are of different runs"), "{err}");
    assert!(!gail_e.join("learn.json").exists());
}

/// `darl compare` at tiny scale: learn (darl, gail) → transfer on the served rewards,
/// the oracle and GAIL's transferred policy; then a rerun redoes nothing and a second
/// seed adds only seed 1. Also drives `darl dynamics-check` on the runs it left.
#[test]
fn compare_writes_its_summary_resumes_and_feeds_the_dynamics_check() {
    let tmp = TempDir::new("compare");
    let dir = tmp.path().to_path_buf();
    let (res, learn, runs) = (dir.join("res"), dir.join("learn"), dir.join("runs"));
    let demos = shipped_demos("hopper");
    let compare_args = |seeds: &str, budget: &str| {
        compare_argv(
            &format!(
                "compare --budget {budget} --task hopper --perturb gravity --algos darl,gail \
                 --seeds {seeds} --scale tiny --keep-run-files --quiet"
            ),
            &demos,
            &res,
            &learn,
            &runs,
        )
    };
    let compare_with = |seeds: &str, budget: &str| darl_owned(&compare_args(seeds, budget));
    let compare = |seeds: &str| compare_with(seeds, "paper");
    let (ok, out, err) = compare("1");
    assert!(ok, "{err}");
    let s = last_json(&out);
    assert_eq!(s["task"], "hopper");
    assert_eq!(s["perturb"], "gravity");
    assert_eq!(s["scale"], "tiny");
    let m = &s["methods"];
    for k in ["darl", "gail", "oracle", "transferred_policy"] {
        assert_eq!(m[k]["seeds"], serde_json::json!([0]), "{k}: {s}");
        assert!(m[k]["return_mean"].as_f64().expect("return").is_finite());
        let n = m[k]["normalized_return"].as_f64().expect("normalized");
        assert!((0.0..=1.0).contains(&n), "{k}: {n}");
    }
    // The oracle's J^r_hat is J^r: every improvement agrees with itself.
    assert_eq!(m["oracle"]["rc_mean"], 1.0);
    let rc = m["darl"]["rc_mean"].as_f64().expect("darl rc");
    assert!((0.0..=1.0).contains(&rc));
    assert!(m["transferred_policy"]["rc_mean"].is_null());
    // The paper's budget at tiny scale: 2 iterations for every method, each with its
    // own g_steps (DARL 5, GAIL 1) of 1,000-sample rounds; B = 8.
    assert_eq!(
        (s["budget"].clone(), s["transfer_rounds"].clone()),
        ("paper".into(), 8.into())
    );
    let b = |k: &str, f: &str| m[k]["budget"][f].clone();
    assert_eq!(
        [
            b("darl", "iterations"),
            b("darl", "ppo_rounds"),
            b("darl", "env_steps"),
            b("darl", "members")
        ],
        [2, 10, 10_000, 2].map(serde_json::Value::from)
    );
    assert_eq!(
        [b("gail", "ppo_rounds"), b("gail", "members")],
        [2, 1].map(serde_json::Value::from)
    );
    assert_eq!(
        [b("oracle", "iterations"), b("oracle", "transfer_rounds")],
        [0, 8].map(serde_json::Value::from)
    );
    assert_eq!(b("transferred_policy", "transfer_rounds"), 0);
    // Normalized as the paper: (return - worst) / (best - worst) per method.
    let methods = ["darl", "gail", "oracle", "transferred_policy"];
    let ret = |k: &str| m[k]["return_mean"].as_f64().expect("return");
    let (lo, hi) = methods
        .iter()
        .map(|k| ret(k))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), y| {
            (a.min(y), b.max(y))
        });
    assert!(hi > lo, "{s}");
    for k in methods {
        let n = m[k]["normalized_return"].as_f64().expect("n");
        assert!((n - (ret(k) - lo) / (hi - lo)).abs() < 1e-12, "{k}: {n}");
    }
    let md = std::fs::read_to_string(res.join("summary.md")).expect("table");
    assert!(md.contains("| darl |") && md.contains("| oracle |"), "{md}");
    for f in ["true_return.png", "learned_return.png", "summary.json"] {
        assert!(res.join(f).exists(), "{f}");
    }
    // A transfer run's report: J per window of >= window_steps finished steps, the
    // learned reward served (members known), a 20-episode evaluation.
    let darl_run: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(res.join("runs/darl-s0.json")).expect("per-run JSON"),
    )
    .expect("JSON");
    let w = darl_run["windows"].as_array().expect("windows");
    assert!(w.len() >= 2, "{darl_run}");
    // Its RC (and the summary's, one seed) is Eq. 12 over those windows.
    let windows: Vec<darl_deploy::consistency::Window> =
        serde_json::from_value(darl_run["windows"].clone()).expect("windows");
    let want = darl_deploy::consistency::reward_consistency(&windows).expect("two windows");
    assert_eq!(darl_run["rc"].as_f64(), Some(want));
    assert_eq!(rc, want);
    for x in w {
        assert!(
            x["steps"].as_u64().expect("steps") >= darl_run["window_steps"].as_u64().expect("ws")
        );
    }
    assert!(darl_run["members"].as_u64().expect("members") >= 1);
    // The run names the reward it used by its digest, as its learning run does.
    let learned: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(learn.join("darl-i2-s0/learn.json")).expect("learn.json"),
    )
    .expect("JSON");
    assert_eq!(darl_run["reward_digest"], learned["reward_digest"]);
    assert_eq!(learned["reward_digest"].as_str().map(str::len), Some(8));
    assert_eq!(
        darl_run["final_returns"].as_array().expect("eval").len(),
        20
    );
    assert_eq!(darl_run["audit_ok"], true);
    assert_eq!(darl_run["rounds_run"], 8, "a fresh run runs every round");
    // Every round's time split: the served reward's query and the PPO update, both
    // inside the update's time; the oracle's rounds have no reward query.
    let rounds = |run: &str| -> Vec<serde_json::Value> {
        std::fs::read_to_string(runs.join(run).join("metrics.jsonl"))
            .expect("metrics")
            .lines()
            .map(|l| serde_json::from_str(l).expect("JSON line"))
            .collect()
    };
    for r in rounds("darl-s0") {
        let (q, p, u) = (
            r["reward_seconds"].as_f64().expect("reward_seconds"),
            r["ppo_seconds"].as_f64().expect("ppo_seconds"),
            r["update_seconds"].as_f64().expect("update_seconds"),
        );
        assert!(q > 0.0 && p > 0.0 && q + p <= u, "{r}");
    }
    assert!(
        rounds("oracle-s0")
            .iter()
            .all(|r| r["reward_seconds"].is_null())
    );
    let oracle: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(res.join("runs/oracle-s0.json")).expect("oracle JSON"),
    )
    .expect("JSON");
    for x in oracle["windows"].as_array().expect("windows") {
        assert_eq!(x["true_return"], x["learned_return"]);
    }

    // Resume: nothing is redone.
    let stamp = |p: &std::path::Path| {
        std::fs::metadata(p)
            .and_then(|m| m.modified())
            .expect("mtime")
    };
    let before = stamp(&res.join("runs/darl-s0.json"));
    let (ok, _, err) = compare("1");
    assert!(ok, "{err}");
    assert!(
        !err.contains("learned"),
        "a finished reward was learned again: {err}"
    );
    assert_eq!(stamp(&res.join("runs/darl-s0.json")), before);
    // A second seed adds seed 1 and leaves seed 0 alone.
    let (ok, out, err) = compare("2");
    assert!(ok, "{err}");
    assert_eq!(
        last_json(&out)["methods"]["darl"]["seeds"],
        serde_json::json!([0, 1])
    );
    assert_eq!(stamp(&res.join("runs/darl-s0.json")), before);
    assert!(!err.contains("seed 0"), "seed 0 was run again: {err}");
    // A run whose checkpoints no longer load (an older binary's, say) starts over
    // instead of stopping the comparison.
    std::fs::remove_file(res.join("runs/oracle-s1.json")).expect("remove");
    // The last round's checkpoints go (a finished run is not resumed), the earlier
    // ones are spoiled: their names say "resume from round 7", their contents fail.
    let ckpts = runs.join("oracle-s1/checkpoints");
    for e in std::fs::read_dir(&ckpts).expect("checkpoints") {
        let path = e.expect("entry").path();
        if path.to_string_lossy().contains("-000008") {
            std::fs::remove_file(&path).expect("remove");
        } else {
            std::fs::write(&path, b"not a checkpoint").expect("spoil");
        }
    }
    let (ok, _, err) = compare("2");
    assert!(ok, "{err}");
    assert!(err.contains("starting it afresh"), "{err}");
    assert!(res.join("runs/oracle-s1.json").exists());
    // Another budget on the same result folder is refused, naming the file.
    let (ok, _, err) = compare_with("1", "equal-steps");
    assert!(!ok);
    assert!(
        err.contains("darl-s0.json") && err.contains("give it its own --out"),
        "{err}"
    );
    // A reward no transfer run needs any more, but gone (a fresh checkout: runs/ is
    // not committed), comes back with --learn-only, the same reward (learning is
    // seeded; the file's provenance names the process, so compare what it scores), and
    // no transfer run is made.
    // `darl ensemble score` of an ensemble on 100 pairs of the darl run's rounds 1 and 8.
    let score_pairs = |ens: &std::path::Path, csv: &std::path::Path| {
        darl(&[
            "ensemble",
            "score",
            ens.to_str().expect("utf8"),
            "--run",
            runs.join("darl-s0").to_str().expect("utf8"),
            "--rounds",
            "1,8",
            "--rows",
            "100",
            "--out",
            csv.to_str().expect("utf8"),
        ])
    };
    let gail = learn.join("gail-i2-s0");
    let score = |csv: &str| {
        let csv = dir.join(csv);
        let (ok, _, err) = score_pairs(&gail.join("reward.ensemble"), &csv);
        assert!(ok, "{err}");
        std::fs::read_to_string(csv).expect("csv")
    };
    let eval_return = || {
        let j: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(gail.join("learn.json")).expect("learn.json"),
        )
        .expect("JSON");
        (j["eval_true_return"].as_f64(), j["reward_digest"].clone())
    };
    let (scored, returned) = (score("gail-a.csv"), eval_return());
    std::fs::remove_dir_all(&gail).expect("remove");
    let mut args = compare_args("1", "paper");
    args.push("--learn-only".into());
    let (ok, out, err) = darl_owned(&args);
    assert!(ok, "{err}");
    assert_eq!(
        last_json(&out),
        serde_json::json!([learn.join("darl-i2-s0"), &gail]),
        "{err}"
    );
    assert!(
        err.contains("learned gail seed 0") && !err.contains("learned darl"),
        "{err}"
    );
    assert!(
        score("gail-b.csv") == scored && eval_return() == returned,
        "the same binary, seed and settings learn the same reward"
    );
    assert_eq!(stamp(&res.join("runs/darl-s0.json")), before);
    assert!(
        !res.join("learn/replaced").exists(),
        "the same reward's record stays"
    );
    // One seed alone (seed 1, learned above by the 2-seed comparison: nothing to
    // learn); a seed outside the comparison's is refused, naming the range.
    let mut args = compare_args("2", "paper");
    args.extend(["--learn-only", "--only-seed", "1"].map(String::from));
    let (ok, out, err) = darl_owned(&args);
    assert!(ok && !err.contains("learned"), "{err}");
    assert_eq!(
        last_json(&out),
        serde_json::json!([learn.join("darl-i2-s1"), learn.join("gail-i2-s1")])
    );
    *args.last_mut().expect("seed") = "2".into();
    let (ok, _, err) = darl_owned(&args);
    assert!(
        !ok && err.contains("seed 2 is not one of the comparison's 0..2"),
        "{err}"
    );

    // Per-member diagnostics of the DARL reward on its transfer run's first round, and
    // the same members in logit space.
    let ens = learn.join("darl-i2-s0/reward.ensemble");
    let (ok, out, err) = darl(&[
        "ensemble",
        "members",
        ens.to_str().expect("utf8"),
        "--run",
        runs.join("darl-s0").to_str().expect("utf8"),
        "--rounds",
        "1,8",
        "--demos",
        &demos,
        "--out",
        dir.join("members").to_str().expect("utf8"),
    ]);
    assert!(ok, "{err}");
    let r = last_json(&out);
    assert_eq!(r["members"].as_array().expect("members").len(), 2);
    assert_eq!(
        r["floor"], r["d_min"],
        "probability space: the floor is D^min"
    );
    for d in r["rounds"].as_array().expect("rounds") {
        let share = d["floor_share"].as_f64().expect("share");
        assert!(
            (0.0..=1.0).contains(&share) && d["rows"].as_u64() > Some(0),
            "{d}"
        );
        assert_eq!(
            d["floor_share_per_member"]
                .as_array()
                .expect("per member")
                .len(),
            2
        );
    }
    assert!(dir.join("members/members.png").exists());
    // The expert reference: the demonstrations score above the fresh policy's start.
    let expert = &r["expert"];
    assert!(expert["rows"].as_u64() > Some(0), "{r}");
    assert!(
        expert["reward_mean"].as_f64() > r["rounds"][0]["reward_mean"].as_f64(),
        "{r}"
    );
    // The same pairs' rewards as CSV: a header, then 2 rounds' rows.
    let csv = dir.join("pairs.csv");
    let (ok, out, err) = score_pairs(&ens, &csv);
    assert!(ok, "{err}");
    let n = last_json(&out)["rows"].as_u64().expect("rows") as usize;
    let text = std::fs::read_to_string(&csv).expect("csv");
    let lines: Vec<&str> = text.lines().collect();
    assert!(lines[0].starts_with("round,reward,obs_0,") && lines[0].ends_with(",act_2"));
    assert_eq!(lines.len(), n + 1);
    assert!(n >= 100, "{n}");
    // Two rewards on the same pairs, per bin of Hopper's height (feature 0): the
    // same ensemble twice gives the same curve, and every pair lands in a bin.
    let label = |l: &str| format!("{l}={}", ens.display());
    let (ok, out, err) = darl(&[
        "ensemble",
        "by-feature",
        "--reward",
        &label("a"),
        "--reward",
        &label("b"),
        "--data",
        &format!("{}:1,8", runs.join("darl-s0").display()),
        "--rows",
        "100",
        "--feature",
        "0",
        "--bin-width",
        "0.1",
        "--min-pairs",
        "1",
        "--out",
        dir.join("by_height").to_str().expect("utf8"),
    ]);
    assert!(ok, "{err}");
    let c = last_json(&out);
    assert_eq!(c[0]["bins"], c[1]["bins"]);
    let pairs: u64 = c[0]["bins"]
        .as_array()
        .expect("bins")
        .iter()
        .map(|b| b[2].as_u64().expect("n"))
        .sum();
    assert_eq!(pairs as usize, n, "{c}");
    assert!(dir.join("by_height.png").exists());
    let logit = dir.join("logit.ensemble");
    let (ok, out, err) = darl(&[
        "ensemble",
        "reform",
        ens.to_str().expect("utf8"),
        "--space",
        "logit",
        "--out",
        logit.to_str().expect("utf8"),
    ]);
    assert!(ok, "{err}");
    assert_eq!(last_json(&out)["form"]["Normalized"]["space"], "logit");

    // The dynamics check on the oracle run's checkpoints; the darl reward against
    // itself must give identical spreads (the check compares like with like).
    let (ok, out, err) = darl(&[
        "dynamics-check",
        "--task",
        "hopper",
        "--run",
        runs.join("oracle-s0").to_str().expect("utf8"),
        "--with-mi",
        ens.to_str().expect("utf8"),
        "--without-mi",
        ens.to_str().expect("utf8"),
        "--band",
        "0.5",
        "--out",
        dir.join("dc").to_str().expect("utf8"),
    ]);
    assert!(ok, "{err}");
    let r = last_json(&out);
    assert_eq!(r["spread_with_mi"], r["spread_without_mi"]);
    assert!(r["bins"].as_array().expect("bins").len() >= 2);
    assert!(dir.join("dc/dynamics_check.png").exists());
    // Bad input: a missing reward file is named.
    let (ok, _, err) = darl(&[
        "transfer",
        "--task",
        "hopper",
        "--reward",
        "/nonexistent/reward.ensemble",
        "--quiet",
        "--out",
        dir.join("bad").to_str().expect("utf8"),
    ]);
    assert!(!ok);
    assert!(err.contains("/nonexistent/reward.ensemble"), "{err}");
}

/// A tiny-scale campaign file in `dir` (reports under `dir/res`, runs under
/// `dir/runs`, the plan in `dir/res/README.md`) with these `[[comparison]]` tables;
/// `{d}` in them stands for `dir`.
fn campaign_file(dir: &std::path::Path, comparisons: &str) -> std::path::PathBuf {
    let d = dir.display().to_string();
    let file = dir.join("campaign.toml");
    let head = format!(
        "report_dir = \"{d}/res\"\nplan_in = \"{d}/res/README.md\"\nruns = \"{d}/runs\"\nscale = \"tiny\"\n"
    );
    std::fs::write(&file, head + &comparisons.replace("{d}", &d)).expect("campaign file");
    std::fs::create_dir_all(dir.join("res")).expect("res");
    std::fs::write(dir.join("res/README.md"), "# Results\n").expect("readme");
    file
}

/// `darl campaign` at tiny scale: an rc-table, a return-grid and a scale comparison that
/// share their learned rewards; the plan lists what is missing, `run` makes it and
/// rewrites the plan block, a second plan finds nothing, `report` writes the tables,
/// the bar grids and the scale check's curves.
#[test]
fn campaign_plans_runs_and_reports_three_comparisons_on_one_set_of_rewards() {
    let tmp = TempDir::new("campaign");
    let dir = tmp.path().to_path_buf();
    let file = campaign_file(
        &dir,
        r#"[[comparison]]
name = "table1"
report = "rc-table"
tasks = ["hopper"]
perturbs = ["gravity"]
methods = ["darl", "gail"]
seeds = 2
transfer_rounds = 4
out = "{d}/res/table1"
[[comparison]]
name = "fig3"
report = "return-grid"
tasks = ["hopper"]
perturbs = ["none", "gravity"]
methods = ["darl"]
seeds = 1
transfer_rounds = 3
out = "{d}/res"
[[comparison]]
name = "scale"
report = "scale"
baseline = "table1"
tasks = ["hopper"]
perturbs = ["gravity"]
methods = ["darl"]
seeds = 1
transfer_rounds = 6
out = "{d}/res/scale"
"#,
    );
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/..");
    let campaign = |args: &[&str]| {
        let o = Command::new(env!("CARGO_BIN_EXE_darl"))
            .arg("campaign")
            .args(args)
            .arg(&file)
            .current_dir(root)
            .output()
            .expect("darl campaign runs");
        let err = String::from_utf8_lossy(&o.stderr).into_owned();
        assert!(o.status.success(), "{args:?}: {err}");
        (last_json(&String::from_utf8_lossy(&o.stdout)), err)
    };
    let (plan, _) = campaign(&["plan"]);
    // Rewards (darl, gail) learned once per seed for both comparisons: table1 has
    // 2 seeds, fig3 1; transfer runs: table1 darl, gail and the oracle per seed, fig3
    // darl and the oracle per setting, the scale check darl and the oracle at its B.
    assert_eq!(plan["missing_runs"], 2 * 2 + 3 * 2 + 2 * 2 + 2, "{plan}");
    let rows = plan["rows"].as_array().expect("rows");
    assert_eq!(rows.len(), 4);
    assert_eq!(
        (rows[0]["learn"].clone(), rows[0]["transfer"].clone()),
        (4.into(), 6.into())
    );
    assert_eq!(
        (rows[1]["learn"].clone(), rows[1]["transfer"].clone()),
        (0.into(), 2.into())
    );
    assert_eq!(
        rows[0]["wanted"], 8,
        "darl, gail, oracle, transferred policy"
    );
    assert_eq!(plan["unestimated"], 16, "nothing done yet to estimate from");

    let (after, err) = campaign(&["run", "--quiet"]);
    assert_eq!(after["missing_runs"], 0, "{err}");
    assert_eq!(err.matches("learned darl seed 0").count(), 1, "{err}");
    assert_eq!(err.matches("learned darl seed 1").count(), 1, "{err}");
    // Seed by seed: every comparison's seed 0 before any seed 1.
    let at = |what: &str| err.find(what).unwrap_or_else(|| panic!("{what}: {err}"));
    assert!(
        at("campaign: table1 hopper gravity seed 0") < at("campaign: fig3 hopper none seed 0")
            && at("campaign: fig3 hopper gravity seed 0")
                < at("campaign: table1 hopper gravity seed 1"),
        "{err}"
    );
    // The first block has nothing to estimate from; seed 1's blocks have seed 0's runs.
    let line = |what: &str| {
        let from = at(what);
        err[from..].lines().next().unwrap_or_default().to_string()
    };
    assert!(
        !line("campaign: table1 hopper gravity seed 0").contains("by the runs done"),
        "{err}"
    );
    assert!(
        line("campaign: table1 hopper gravity seed 1").contains("by the runs done (until about"),
        "{err}"
    );
    let readme = std::fs::read_to_string(dir.join("res/README.md")).expect("readme");
    assert!(readme.starts_with("# Results\n"), "{readme}");
    assert!(readme.contains("0 runs missing"), "{readme}");
    for p in [
        "res/table1/hopper-gravity/summary.json",
        "res/hopper-none/summary.json",
    ] {
        assert!(dir.join(p).exists(), "{p}");
    }
    // A reward's record keeps the learner's statistics of each iteration.
    let record: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.join("res/table1/hopper-gravity/learn/darl-s0.json"))
            .expect("learn record"),
    )
    .expect("json");
    let iterations = record["reward_iterations"]
        .as_array()
        .expect("reward_iterations");
    assert_eq!(
        Some(iterations.len() as u64),
        record["iterations"].as_u64(),
        "{record}"
    );
    assert!(
        iterations[0]["bce"].as_f64().is_some_and(f64::is_finite),
        "{record}"
    );
    // The run folders were pruned: no checkpoints, no recording (audit passed).
    let darl_run = dir.join("runs/hopper-gravity-paper-b4/darl-s0");
    assert!(darl_run.join("policy.bin").exists());
    assert!(!darl_run.join("checkpoints").exists() && !darl_run.join("run.mcap").exists());
    // The finished runs now estimate each other: a fresh plan has times, no gaps.
    let (again, _) = campaign(&["plan"]);
    assert_eq!(again["missing_runs"], 0);
    // A selection's plan estimates from every comparison's runs: with fig3's DARL
    // results gone, `--only fig3` times them by table1's DARL runs of the robot.
    let fig3_darl = [
        "res/hopper-none/runs/darl-s0.json",
        "res/hopper-gravity/runs/darl-s0.json",
    ]
    .map(|p| dir.join(p));
    let saved = fig3_darl.clone().map(|p| std::fs::read(&p).expect("run"));
    for p in &fig3_darl {
        std::fs::remove_file(p).expect("remove");
    }
    let (only, _) = campaign(&["plan", "--only", "fig3"]);
    assert_eq!(only["rows"].as_array().map(Vec::len), Some(2), "{only}");
    assert_eq!(
        (only["missing_runs"].clone(), only["unestimated"].clone()),
        (2.into(), 0.into()),
        "{only}"
    );
    for (p, b) in fig3_darl.iter().zip(&saved) {
        std::fs::write(p, b).expect("restore");
    }

    let (files, _) = campaign(&["report"]);
    let files: Vec<String> = serde_json::from_value(files).expect("file list");
    for png in ["fig3.png", "table1.png", "scale.png"] {
        assert!(files.iter().any(|f| f.ends_with(png)), "{files:?}");
        let head = std::fs::read(dir.join("res").join(png)).expect("png");
        assert!(head.starts_with(b"\x89PNG"), "{png}");
    }
    let t1: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.join("res/table1.json")).expect("table1.json"),
    )
    .expect("JSON");
    let cells = t1["rows"][0]["cells"].as_array().expect("cells");
    assert_eq!(cells.len(), 2);
    let rc = cells[0]["ours"]["mean"].as_f64().expect("darl rc");
    assert!((0.0..=1.0).contains(&rc), "{t1}");
    assert_eq!(cells[0]["paper"], serde_json::json!([0.94, 0.01]));
    assert_eq!(t1["claims"][0]["ours"][1], 1, "one robot with DARL's RC");
    let md = std::fs::read_to_string(dir.join("res/table1.md")).expect("table1.md");
    assert!(
        md.contains("| hopper |") && md.contains("[0.94 ± 0.01]"),
        "{md}"
    );
    let g: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.join("res/fig3.json")).expect("fig3.json"),
    )
    .expect("JSON");
    let tasks = g["tasks"].as_array().expect("tasks");
    assert_eq!(tasks.len(), 2);
    for t in tasks {
        let norm: Vec<f64> = t["methods"]
            .as_array()
            .expect("methods")
            .iter()
            .map(|m| m["normalized"].as_f64().expect("normalized"))
            .collect();
        assert_eq!(norm.len(), 3, "darl, oracle, transferred policy: {t}");
        assert!(norm.contains(&1.0) && norm.contains(&0.0), "{norm:?}");
    }
    assert_eq!(
        g["claims"][0]["ours"][1], 0,
        "DARL alone: no other learned reward"
    );
    assert_eq!(
        g["claims"][3]["ours"][1], 2,
        "DARL against the transferred policy in both"
    );
    assert_eq!(g["mixed_rewards"][0]["mixed"], 0, "{}", g["mixed_rewards"]);
    // The scale check pairs each method's seed-0 run at B = 6 with table1's at B = 4,
    // on the one reward they share, and the B = 6 run began as the B = 4 one.
    let sc: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.join("res/scale.json")).expect("scale.json"),
    )
    .expect("JSON");
    assert_eq!(sc["transfer_rounds"], serde_json::json!([4, 6]), "{sc}");
    let pairs: Vec<(String, bool, bool)> = sc["rows"]
        .as_array()
        .expect("rows")
        .iter()
        .map(|r| {
            let w = |i: usize| r["windows"][i].as_u64().unwrap_or(0);
            assert!(0 < w(0) && w(0) < w(1), "more windows at B = 6: {r}");
            (
                r["method"].as_str().unwrap_or("?").into(),
                r["same_reward"] == true,
                r["same_start"] == true,
            )
        })
        .collect();
    assert_eq!(
        pairs,
        [("darl".into(), true, true), ("oracle".into(), true, true)],
        "{sc}"
    );

    // A result made on another reward than its method and seed's in the other
    // setting (as after a reward lost and learned again): the plan counts both of the
    // group's results, the report names them, and --redo-mixed makes that one again.
    let none_run = dir.join("res/hopper-none/runs/darl-s0.json");
    let mut run: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&none_run).expect("run")).expect("JSON");
    let digest = run["reward_digest"].clone();
    assert_eq!(digest.as_str().map(str::len), Some(8), "{run}");
    run["reward_digest"] = "0badcafe".into();
    std::fs::write(&none_run, run.to_string()).expect("patch");
    let (mixed, _) = campaign(&["plan"]);
    assert_eq!(mixed["mixed"], 2, "{mixed}");
    assert_eq!(
        mixed["redo"], 1,
        "only the one not on the reward there now: {mixed}"
    );
    assert_eq!(
        (
            mixed["rows"][1]["mixed"].clone(),
            mixed["rows"][0]["mixed"].clone()
        ),
        (1.into(), 0.into())
    );
    campaign(&["report"]);
    let md = std::fs::read_to_string(dir.join("res/fig3.md")).expect("fig3.md");
    assert!(md.contains(": hopper 2 of 4;"), "{md}");
    let (redone, err) = campaign(&["run", "--quiet", "--redo-mixed"]);
    assert_eq!(
        (
            redone["mixed"].clone(),
            redone["redo"].clone(),
            redone["missing_runs"].clone()
        ),
        (0.into(), 0.into(), 0.into()),
        "{err}"
    );
    assert_eq!(err.matches("kept aside as").count(), 1, "{err}");
    let kept = dir.join("res/hopper-none/runs/replaced/darl-s0-0badcafe.json");
    assert!(kept.exists(), "{err}");
    let remade: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&none_run).expect("run")).expect("JSON");
    assert_eq!(remade["reward_digest"], digest);
    assert!(
        dir.join("runs/hopper-none-paper-b3/replaced/darl-s0-0badcafe")
            .is_dir()
    );
    // Two stale results in one block: each is set aside just before it is made again,
    // so a campaign stopped in between lacks one result at most.
    let policy_run = dir.join("res/hopper-none/runs/transferred_policy-s0.json");
    for p in [&none_run, &policy_run] {
        let mut run: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(p).expect("run")).expect("JSON");
        run["reward_digest"] = "0badf00d".into();
        std::fs::write(p, run.to_string()).expect("patch");
    }
    let (_, err) = campaign(&["run", "--quiet", "--redo-mixed", "--only", "fig3"]);
    let (first, last) = (err.find("kept aside as"), err.rfind("kept aside as"));
    let (Some(first), Some(last)) = (first, last) else {
        panic!("{err}")
    };
    assert!(first < last, "two set aside: {err}");
    let between = &err[first..last];
    assert!(
        between.contains("darl seed 0: RC") || between.contains("transferred_policy seed 0: final"),
        "the first made again before the second is set aside: {err}"
    );

    // --stop-after skips a block that would not end in time and goes on to a later
    // one that would: DARL's transfer runs made to look slow (a run's seconds feed the
    // estimates), its none result removed; the transferred policy of gravity removed
    // (an evaluation: no time).
    let slow = dir.join("res/hopper-gravity/runs/darl-s0.json");
    let mut run: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&slow).expect("run")).expect("JSON");
    run["seconds"] = 1e6.into();
    std::fs::write(&slow, run.to_string()).expect("patch");
    std::fs::remove_file(&none_run).expect("remove");
    let policy = dir.join("res/hopper-gravity/runs/transferred_policy-s0.json");
    std::fs::remove_file(&policy).expect("remove");
    let (after, err) = campaign(&["run", "--quiet", "--only", "fig3", "--stop-after", "10m"]);
    assert!(
        err.contains("campaign: skipping fig3 hopper none seed 0")
            && err.contains("1 block(s) skipped"),
        "{err}"
    );
    assert!(policy.exists() && !none_run.exists(), "{err}");
    assert_eq!(after["missing_runs"], 1, "{err}");
}

/// Ctrl-C during a campaign's transfer run ends the campaign: the run is not started
/// afresh, no later comparison starts, and the run's checkpoints stay for the resume.
/// (300 tiny rounds checkpoint every 60, a few seconds apart; the signal comes after
/// the first.)
#[test]
fn ctrl_c_ends_a_campaign_and_keeps_the_runs_checkpoints() {
    let tmp = TempDir::new("campaign-int");
    let dir = tmp.path().to_path_buf();
    let file = campaign_file(
        &dir,
        r#"[[comparison]]
name = "long"
report = "rc-table"
tasks = ["hopper"]
perturbs = ["gravity"]
methods = ["darl"]
seeds = 1
transfer_rounds = 300
out = "{d}/res/long"
[[comparison]]
name = "after"
report = "rc-table"
tasks = ["walker2d"]
perturbs = ["gravity"]
methods = ["darl"]
seeds = 1
transfer_rounds = 3
out = "{d}/res/after"
"#,
    );
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/..");
    let child = Command::new(env!("CARGO_BIN_EXE_darl"))
        .args(["campaign", "run", "--quiet"])
        .arg(&file)
        .current_dir(root)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("darl campaign runs");
    // The first transfer run with a checkpoint in its folder (darl first, then the
    // oracle; whichever is running).
    let runs = dir.join("runs/hopper-gravity-paper-b300");
    let has_checkpoint = |run: &std::path::Path| {
        std::fs::read_dir(run.join("checkpoints"))
            .map(|mut d| d.next().is_some())
            .unwrap_or(false)
    };
    let t0 = std::time::Instant::now();
    let checkpointed = loop {
        let found = ["darl-s0", "oracle-s0"]
            .into_iter()
            .find(|r| has_checkpoint(&runs.join(r)));
        if let Some(r) = found {
            break runs.join(r);
        }
        assert!(
            t0.elapsed() < std::time::Duration::from_secs(240),
            "no transfer run checkpointed"
        );
        std::thread::sleep(std::time::Duration::from_millis(100));
    };
    assert!(common::signal(child.id().into(), "-INT"));
    let out = child.wait_with_output().expect("wait");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success(),
        "an interrupted campaign claimed success: {err}"
    );
    assert!(
        err.contains("campaign stopped") && err.contains("interrupted (Ctrl-C)"),
        "{err}"
    );
    assert!(
        !err.contains("afresh") && !err.contains("going on"),
        "{err}"
    );
    assert!(
        !err.contains("campaign: after walker2d"),
        "a later comparison started: {err}"
    );
    assert!(
        has_checkpoint(&checkpointed),
        "the checkpoints of {} are gone",
        checkpointed.display()
    );
}
