//! The reward server as a process: answers like the file, refuses bad input and goes
//! on, survives clients and restarts, reports stats, and its traffic is auditable.

use darl_protocol::bus::{RewardReason, RewardRequestHeader, RewardStatus, WIRE_VERSION};
use darl_reward::Ensemble;
use darl_reward_server::{RewardClient, ServeError};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

const SERVICE: &str = "darl/reward";

struct Bus {
    prefix: String,
    root: PathBuf,
}

impl Bus {
    fn new(name: &str) -> Self {
        let prefix = format!("t{}{name}", std::process::id());
        let root = std::env::temp_dir().join(format!("darl-serve-{prefix}"));
        let _ = std::fs::remove_dir_all(&root);
        std::fs::create_dir_all(&root).expect("tmp");
        Self { prefix, root }
    }
    fn iso(&self) -> Option<(String, PathBuf)> {
        Some((self.prefix.clone(), self.root.join("iox")))
    }
    fn client(&self, timeout_ms: u64) -> RewardClient {
        RewardClient::connect(SERVICE, self.iso(), Duration::from_millis(timeout_ms))
            .expect("client connects")
    }
}

impl Drop for Bus {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.root);
    }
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
                let mut client = bus.client(10_000);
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
                    assert_eq!(got, want, "{n} pairs");
                    assert_eq!(pm, want_pm);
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
    let mut c = bus.client(10_000);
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
        let mut dying = bus.client(1);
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
    let mut c = bus.client(1000);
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
    let mut c = bus.client(10_000);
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
