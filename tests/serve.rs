//! The reward server as a process: answers like the file, refuses bad input and goes
//! on, survives clients and restarts, reports stats, and its traffic is auditable.

use darl_protocol::bus::{RewardReason, RewardRequestHeader, RewardStatus, WIRE_VERSION};
use darl_reward::Ensemble;
use darl_reward_server::{RewardClient, ServeError};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

const SERVICE: &str = "darl/reward";

mod common;

use common::Bus;

fn client(bus: &Bus, timeout_ms: u64) -> RewardClient {
    RewardClient::connect(SERVICE, bus.iso(), Duration::from_millis(timeout_ms))
        .expect("client connects")
}

fn synth(bus: &Bus, members: usize) -> (PathBuf, Ensemble) {
    let path = bus.root.join("synth.ensemble");
    let e = Ensemble::synth("hopper", 11, 3, members, 7).expect("synth");
    e.save(&path).expect("save");
    (path, e)
}

fn serve(bus: &Bus, ensemble: &Path, extra: &[&str]) -> Child {
    let ready = bus.root.join("ready");
    let _ = std::fs::remove_file(&ready);
    let iox = bus.root.join("iox");
    let child = Command::new(env!("CARGO_BIN_EXE_darl"))
        .args(["serve", "--ensemble", ensemble.to_str().expect("utf8")])
        .args([
            "--prefix",
            &bus.prefix,
            "--root",
            iox.to_str().expect("utf8"),
        ])
        .args(["--ready-file", ready.to_str().expect("utf8")])
        .args(extra)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("darl serve starts");
    let t0 = Instant::now();
    while !ready.exists() {
        assert!(t0.elapsed() < Duration::from_secs(30), "server not ready");
        std::thread::sleep(Duration::from_millis(10));
    }
    child
}

fn stop(mut child: Child) -> serde_json::Value {
    let _ = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status();
    let t0 = Instant::now();
    while child.try_wait().expect("wait").is_none() {
        assert!(
            t0.elapsed() < Duration::from_secs(10),
            "server did not stop"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    let out = child.wait_with_output().expect("output");
    let text = String::from_utf8_lossy(&out.stdout);
    serde_json::from_str(text.lines().last().expect("stats line")).expect("JSON stats")
}

fn pairs(n: usize, seed: usize) -> (Vec<f32>, Vec<f32>) {
    (
        (0..n * 11)
            .map(|i| ((i * 13 + seed) as f32 * 0.07).sin())
            .collect(),
        (0..n * 3)
            .map(|i| ((i * 5 + seed) as f32 * 0.11).cos())
            .collect(),
    )
}

#[test]
fn a_served_ensemble_answers_like_the_file_for_several_clients() {
    let bus = Bus::new("same");
    let (path, e) = synth(&bus, 6);
    let server = serve(&bus, &path, &[]);
    std::thread::scope(|s| {
        for c in 0..3 {
            let (bus, e) = (&bus, &e);
            s.spawn(move || {
                let mut client = client(bus, 10_000);
                for n in [1, 37, 700] {
                    let (obs, act) = pairs(n, c);
                    let (mut got, mut pm) = (Vec::new(), Vec::new());
                    let reply = client
                        .rewards_per_member(&obs, &act, 11, 3, &mut got, &mut pm)
                        .expect("rewards");
                    let mut want = vec![0.0; n];
                    let mut want_pm = vec![0.0; n * 6];
                    e.evaluate(
                        &obs,
                        &act,
                        &mut want,
                        Some(&mut want_pm),
                        &mut Default::default(),
                    )
                    .expect("local");
                    // Coalesced with other clients' requests, a pair lands at another
                    // row of the batch; each row's sums run in one fixed order
                    // (darl_nn::matmul), so its reward is the same bit for bit.
                    let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                    assert_eq!(bits(&got), bits(&want), "{n} pairs: {got:?} vs {want:?}");
                    assert_eq!(bits(&pm), bits(&want_pm), "{n} pairs, per member");
                    assert_eq!(reply.members, 6);
                }
            });
        }
    });
    let stats = stop(server);
    assert_eq!(stats["answered"], 9, "{stats}");
    assert_eq!(stats["pairs"], 3 * (1 + 37 + 700), "{stats}");
    assert!(stats["p50_ms"].as_f64().expect("p50") >= 0.0);
}

#[test]
fn bad_input_gets_a_reason_and_the_server_goes_on() {
    let bus = Bus::new("bad");
    let (path, _) = synth(&bus, 2);
    let server = serve(&bus, &path, &["--max-pairs", "100"]);
    let mut c = client(&bus, 10_000);
    let good = |n: u32| RewardRequestHeader {
        wire_version: WIRE_VERSION,
        obs_dim: 11,
        act_dim: 3,
        count: n,
        flags: 0,
        reserved: 0,
        request_id: 1,
    };
    let (obs, act) = pairs(5, 0);
    let payload: Vec<f32> = obs.iter().chain(&act).copied().collect();
    let mut nan = payload.clone();
    nan[3] = f32::NAN;
    let mut inf = payload.clone();
    inf[60] = f32::INFINITY;
    let big = vec![0.0; 101 * 14];
    let cases: Vec<(RewardRequestHeader, &[f32], RewardReason)> = vec![
        (
            RewardRequestHeader {
                wire_version: 99,
                ..good(5)
            },
            &payload,
            RewardReason::WireVersion,
        ),
        (
            RewardRequestHeader {
                obs_dim: 17,
                ..good(5)
            },
            &payload,
            RewardReason::Dims,
        ),
        (good(0), &[], RewardReason::Empty),
        (good(101), &big, RewardReason::TooMany),
        (good(5), &nan, RewardReason::NonFinite),
        (good(5), &inf, RewardReason::NonFinite),
        (good(10), &payload, RewardReason::PayloadLength),
    ];
    for (h, p, want) in cases {
        let (resp, body) = c.raw(h, p).expect("an answer, not a crash");
        assert_eq!(resp.status, RewardStatus::Error as u32, "{want:?}");
        assert_eq!(RewardReason::from_u32(resp.reason), want);
        assert!(body.is_empty());
    }
    // A client that dies with a request in flight: send, then drop everything.
    {
        let mut dying = client(&bus, 1);
        let (obs, act) = pairs(100, 1);
        let _ = dying.rewards(&obs, &act, 11, 3, &mut Vec::new());
    }
    // The server still answers everyone.
    let (obs, act) = pairs(5, 0);
    let mut out = Vec::new();
    c.rewards(&obs, &act, 11, 3, &mut out)
        .expect("good request after bad ones");
    assert_eq!(out.len(), 5);
    // The client's own checks refuse what is not pairs.
    assert!(matches!(
        c.rewards(&obs[..10], &act, 11, 3, &mut out),
        Err(ServeError::Usage(_))
    ));
    let stats = stop(server);
    assert_eq!(stats["refused"]["non_finite"], 2, "{stats}");
    assert_eq!(stats["refused"]["dims"], 1);
    assert_eq!(stats["refused"]["too_many"], 1);
}

#[test]
fn clients_get_an_error_while_the_server_is_gone_then_reconnect() {
    let bus = Bus::new("restart");
    let (path, _) = synth(&bus, 3);
    let server = serve(&bus, &path, &[]);
    let mut c = client(&bus, 1000);
    let (obs, act) = pairs(8, 2);
    let mut first = Vec::new();
    c.rewards(&obs, &act, 11, 3, &mut first).expect("before");
    let mut server = server;
    server.kill().expect("kill -9");
    let _ = server.wait();
    let err = c
        .rewards(&obs, &act, 11, 3, &mut Vec::new())
        .expect_err("server gone");
    assert!(matches!(err, ServeError::Timeout { .. }), "{err}");
    let server = serve(&bus, &path, &[]);
    let mut again = Vec::new();
    let t0 = Instant::now();
    loop {
        match c.rewards(&obs, &act, 11, 3, &mut again) {
            Ok(_) => break,
            Err(e) => assert!(t0.elapsed() < Duration::from_secs(10), "no reconnect: {e}"),
        }
    }
    assert_eq!(first, again);
    stop(server);
}

#[test]
fn every_answered_request_has_its_recorded_response() {
    let bus = Bus::new("audit");
    let (path, _) = synth(&bus, 2);
    let mcap = bus.root.join("audit.mcap");
    let ready = bus.root.join("rec-ready");
    let iox = bus.root.join("iox");
    let recorder = Command::new(env!("CARGO_BIN_EXE_darl"))
        .args(["recorder", "--out", mcap.to_str().expect("utf8")])
        .args([
            "--prefix",
            &bus.prefix,
            "--root",
            iox.to_str().expect("utf8"),
        ])
        .args([
            "--reward-service",
            SERVICE,
            "--ready-file",
            ready.to_str().expect("utf8"),
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("recorder");
    let t0 = Instant::now();
    while !ready.exists() {
        assert!(t0.elapsed() < Duration::from_secs(30), "recorder not ready");
        std::thread::sleep(Duration::from_millis(10));
    }
    let server = serve(&bus, &path, &[]);
    let mut c = client(&bus, 10_000);
    for n in [3, 4, 5, 6] {
        let (obs, act) = pairs(n, n);
        c.rewards(&obs, &act, 11, 3, &mut Vec::new())
            .expect("rewards");
    }
    let (obs, act) = pairs(2, 0);
    let refused = c.rewards(&obs, &act[..2], 11, 1, &mut Vec::new());
    assert!(matches!(
        refused,
        Err(ServeError::Refused(RewardReason::Dims))
    ));
    std::thread::sleep(Duration::from_millis(300));
    stop(server);
    stop(recorder);
    let out = Command::new(env!("CARGO_BIN_EXE_darl"))
        .args(["audit", mcap.to_str().expect("utf8")])
        .output()
        .expect("audit");
    let text = String::from_utf8_lossy(&out.stdout);
    let rep: serde_json::Value =
        serde_json::from_str(text.lines().last().expect("report")).expect("JSON");
    assert!(out.status.success(), "{rep}");
    assert_eq!(rep["reward_requests"], 5, "{rep}");
    assert_eq!(rep["reward_responses"], 5);
}

/// The pairs of the Python package's command (`darl-reward`, `darl_reward/cli.py`):
/// the formulas of [`pairs`], but computed in f64 and then rounded to f32, as Python
/// does, so that both sides send the same bits.
fn py_pairs(n: usize, obs_dim: usize, act_dim: usize, seed: usize) -> (Vec<f32>, Vec<f32>) {
    (
        (0..n * obs_dim)
            .map(|i| (((i * 13 + seed) as f64) * 0.07).sin() as f32)
            .collect(),
        (0..n * act_dim)
            .map(|i| (((i * 5 + seed) as f64) * 0.11).cos() as f32)
            .collect(),
    )
}

/// The Python package's own tests (pytest: every refusal reason, reconnection after
/// a server restart, the Gymnasium wrappers), on this build's `darl`.
#[test]
fn python_package_installs_and_its_tests_pass() {
    let python = common::python_venv();
    let out = Command::new(&python)
        .args(["-m", "pytest", "-q", "-p", "no:cacheprovider"])
        .arg(format!("{}/tests", common::PY_PACKAGE))
        .env("DARL_BIN", env!("CARGO_BIN_EXE_darl"))
        .env("PYTHONDONTWRITEBYTECODE", "1")
        .output()
        .expect("pytest runs");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "pytest failed:\n{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // Not an empty run: the summary counts the tests that passed.
    let passed: usize = stdout
        .lines()
        .last()
        .and_then(|l| l.split_whitespace().next()?.parse().ok())
        .unwrap_or(0);
    assert!(passed >= 7, "{stdout}");
}

#[test]
fn python_client_gets_the_same_rewards_as_rust() {
    let t0 = Instant::now();
    let python = common::python_venv();
    let venv_s = t0.elapsed().as_secs_f64();
    let bus = Bus::new("py");
    let (path, _) = synth(&bus, 3);
    let server = serve(&bus, &path, &[]);
    let (n, seed) = (9, 4);
    let (obs, act) = py_pairs(n, 11, 3, seed);
    let mut want = Vec::new();
    let reply = client(&bus, 10_000)
        .rewards(&obs, &act, 11, 3, &mut want)
        .expect("Rust rewards");
    let iox = bus.root.join("iox");
    let cli = |obs_dim: &str| {
        Command::new(&python)
            .args(["-m", "darl_reward"])
            .args([
                "--prefix",
                &bus.prefix,
                "--root",
                iox.to_str().expect("utf8"),
            ])
            .args(["--obs-dim", obs_dim, "--act-dim", "3", "--timeout", "10"])
            .args(["--pairs", &n.to_string(), "--seed", &seed.to_string()])
            .env("PYTHONDONTWRITEBYTECODE", "1")
            .output()
            .expect("the Python client runs")
    };
    let out = cli("11");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "Python client failed:\n{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let got: serde_json::Value =
        serde_json::from_str(stdout.lines().last().expect("a JSON line")).expect("JSON");
    let rewards: Vec<f64> = got["rewards"]
        .as_array()
        .expect("rewards")
        .iter()
        .map(|v| v.as_f64().expect("a number"))
        .collect();
    assert_eq!(rewards.len(), n, "{got}");
    // Bit for bit: Python prints each f32 as the exact double it is.
    for (i, (p, r)) in rewards.iter().zip(&want).enumerate() {
        assert_eq!(
            p.to_bits(),
            (*r as f64).to_bits(),
            "pair {i}: Python {p}, Rust {r}"
        );
    }
    assert_eq!(got["members"], reply.members, "{got}");
    assert_eq!(got["ensemble_hash"], reply.ensemble_hash, "{got}");

    // A refused request raises its reason in Python.
    let out = cli("5");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "obs_dim 5 was answered: {stderr}");
    assert!(stderr.contains("dims"), "{stderr}");

    let stats = stop(server);
    assert_eq!(stats["answered"], 2, "{stats}");
    assert_eq!(stats["refused"]["dims"], 1, "{stats}");
    eprintln!(
        "python client test: venv {venv_s:.1} s, total {:.1} s",
        t0.elapsed().as_secs_f64()
    );
}

#[test]
fn a_fresh_policy_trains_on_a_served_reward_through_darl_run() {
    let bus = Bus::new("fresh");
    let (path, _) = synth(&bus, 3);
    let topo = bus.root.join("fresh.toml");
    std::fs::write(
        &topo,
        format!(
            "task = \"hopper\"\nactors = 2\nenvs_per_actor = 4\nsteps = 125\nrounds = 3\nreward_ensemble = \"{}\"\n",
            path.display()
        ),
    )
    .expect("topology");
    let run = |out: &Path, payloads: &str| -> serde_json::Value {
        let res = Command::new(env!("CARGO_BIN_EXE_darl"))
            .args(["run", topo.to_str().expect("utf8"), "--out"])
            .arg(out)
            .args(["--quiet", "--payloads", payloads])
            .output()
            .expect("darl run");
        assert!(
            res.status.success(),
            "{}",
            String::from_utf8_lossy(&res.stderr)
        );
        let text = String::from_utf8_lossy(&res.stdout);
        serde_json::from_str(text.lines().last().expect("summary")).expect("JSON")
    };
    let out = bus.root.join("run");
    let summary = run(&out, "full");
    assert_eq!(summary["rounds"], 3);
    assert_eq!(summary["audit"]["ok"], true, "{summary}");
    // Every round queried the server once: a request and a response each, recorded.
    assert_eq!(
        summary["audit"]["topics"]["/darl/reward/audit"], 6,
        "{summary}"
    );
    let metrics = std::fs::read_to_string(out.join("metrics.jsonl")).expect("metrics");
    for line in metrics.lines() {
        let m: serde_json::Value = serde_json::from_str(line).expect("JSON");
        let r = m["learned_reward"]
            .as_f64()
            .expect("the served reward was used");
        // The synthetic ensemble's Eq. 8-11 reward lies in [0, ln 2].
        assert!((0.0..=std::f64::consts::LN_2 + 1e-6).contains(&r), "{r}");
    }

    // The same run recording digests: the same messages pass the audit, the
    // trajectories and reward pairs take a few hundred bytes each, and the learning
    // is the same to the bit.
    let digest_out = bus.root.join("run-digest");
    let digest = run(&digest_out, "digest");
    assert_eq!(digest["audit"]["ok"], true, "{digest}");
    let topics = &digest["audit"]["topics"];
    assert_eq!(topics["/darl/reward/audit/digest"], 6, "{digest}");
    assert_eq!(topics["/darl/trajectory/digest"], 6, "{digest}");
    assert!(topics.get("/darl/trajectory").is_none(), "{digest}");
    assert_eq!(
        summary["audit"]["topics"]["/darl/trajectory"], 6,
        "{summary}"
    );
    assert_eq!(
        topics["/darl/policy"],
        summary["audit"]["topics"]["/darl/policy"]
    );
    let size = |d: &Path| {
        std::fs::metadata(d.join("run.mcap"))
            .expect("recording")
            .len()
    };
    // Policies are recorded whole either way (here the larger part: Hopper's policy
    // of about 36,000 parameters, once a round, against a round's 1,000 samples).
    assert!(
        size(&digest_out) * 4 < size(&out) * 3,
        "{} vs {} bytes",
        size(&digest_out),
        size(&out)
    );
    let learning = |d: &Path| -> Vec<(serde_json::Value, serde_json::Value)> {
        std::fs::read_to_string(d.join("metrics.jsonl"))
            .expect("metrics")
            .lines()
            .map(|l| {
                let m: serde_json::Value = serde_json::from_str(l).expect("JSON");
                (m["learned_reward"].clone(), m["returns"].clone())
            })
            .collect()
    };
    assert_eq!(learning(&digest_out), learning(&out));
}

#[test]
fn a_run_whose_reward_server_dies_stops_at_once_and_says_why() {
    let bus = Bus::new("srvdies");
    let (path, _) = synth(&bus, 3);
    let topo = bus.root.join("dies.toml");
    std::fs::write(
        &topo,
        format!(
            "task = \"hopper\"\nactors = 2\nenvs_per_actor = 4\nsteps = 125\nrounds = 1000\nreward_ensemble = \"{}\"\n",
            path.display()
        ),
    )
    .expect("topology");
    let out = bus.root.join("run");
    let run = Command::new(env!("CARGO_BIN_EXE_darl"))
        .args(["run", topo.to_str().expect("utf8"), "--out"])
        .arg(&out)
        .arg("--quiet")
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("darl run");
    // Once the learner has trained on a served reward, kill the server.
    let t0 = Instant::now();
    while std::fs::read_to_string(out.join("metrics.jsonl")).map_or(0, |m| m.lines().count()) < 1 {
        assert!(t0.elapsed() < Duration::from_secs(120), "no round done");
        std::thread::sleep(Duration::from_millis(50));
    }
    let pids: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("processes.json")).expect("pids"))
            .expect("JSON");
    let server = pids["reward_server"].as_u64().expect("reward server pid");
    let _ = Command::new("kill")
        .args(["-9", &server.to_string()])
        .status();
    let t_kill = Instant::now();
    let res = run.wait_with_output().expect("wait");
    let stderr = String::from_utf8_lossy(&res.stderr);
    assert!(!res.status.success(), "the run went on: {stderr}");
    assert!(stderr.contains("the reward server died"), "{stderr}");
    // Not the learner's ten-minute query timeout.
    assert!(
        t_kill.elapsed() < Duration::from_secs(30),
        "{:?}",
        t_kill.elapsed()
    );
}
