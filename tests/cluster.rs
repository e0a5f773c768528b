//! Runs across hosts on one machine: hosts a, b and c are network namespaces
//! joined by veth pairs (a–b on 198.18.1.0/24, a–c on 198.18.2.0/24, addresses of
//! the benchmarking range), and each runs its roles under `unshare -m` with its
//! own tmpfs /dev/shm and /tmp, so that iceoryx2 and zenoh cannot meet through
//! shared memory and every byte between hosts crosses a link.
//!
//! Needs root, `ip` and `unshare`; elsewhere each test prints why it is skipped.
//! Every namespace and link is removed at the end, also when a test fails
//! (`darl_deploy::netns`, which `darl bench pipeline --remote` uses too).

use std::path::{Path, PathBuf};
use std::process::{Child, Output, Stdio};
use std::time::{Duration, Instant};

use darl_deploy::netns::Namespaces;

mod common;

/// Hosts a, b and c of one test (`darl_deploy::netns`), removed on drop.
struct Hosts(Namespaces);

impl Hosts {
    /// `None` (reason printed) where the machine cannot make them.
    fn new(test: &str) -> Option<Self> {
        if let Err(why) = Namespaces::available() {
            eprintln!("skipped {test}: {why}");
            return None;
        }
        // Short (link names have 15 bytes) and unique per test and process: the
        // tests of one binary run in parallel, so not from their names' letters.
        static NEXT: std::sync::atomic::AtomicU8 = std::sync::atomic::AtomicU8::new(0);
        let n = NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let tag = format!(
            "{:x}{}",
            std::process::id() % 0xfffff,
            char::from(b'a' + n % 26)
        );
        // Each host mounts its own /tmp, which would hide binaries built under it.
        if Path::new(env!("CARGO_BIN_EXE_darl")).starts_with("/tmp") {
            eprintln!("skipped {test}: the build is under /tmp, which each host replaces");
            return None;
        }
        match Namespaces::star(&tag, &["a", "b", "c"]) {
            Ok(n) => Some(Self(n)),
            Err(e) => {
                eprintln!("skipped {test}: {e:#}");
                None
            }
        }
    }

    /// Takes the b side of the a–b link down or up.
    fn link_b(&self, up: bool) {
        self.0.set_link("b", up).expect("link");
    }

    /// `darl run <topology> --host <host> --out <out> <extra>` inside `host`'s
    /// namespace.
    fn run_with(&self, host: &str, topology: &Path, out: &Path, extra: &[&str]) -> Child {
        let darl = env!("CARGO_BIN_EXE_darl");
        let mut args: Vec<&std::ffi::OsStr> = vec![
            "run".as_ref(),
            topology.as_os_str(),
            "--host".as_ref(),
            host.as_ref(),
            "--out".as_ref(),
            out.as_os_str(),
            "--quiet".as_ref(),
        ];
        args.extend(extra.iter().map(std::ffi::OsStr::new));
        use std::os::unix::process::CommandExt as _;
        self.0
            .command(host, darl.as_ref(), &args)
            // Its own process group, as a terminal gives a command: `kill -INT
            // -<pid>` is then a Ctrl-C on that host.
            .process_group(0)
            .env("DARL_BRIDGE", bridge_binary())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("ip netns exec runs")
    }
}

/// `darl-bridge`, built next to `darl` by `cargo test --workspace`.
fn bridge_binary() -> PathBuf {
    let p = Path::new(env!("CARGO_BIN_EXE_darl")).with_file_name("darl-bridge");
    assert!(
        p.exists(),
        "{} is not built: run the workspace's tests (cargo test --release --workspace) or `cargo build --release -p darl-bridge`",
        p.display()
    );
    p
}

/// A folder outside /tmp (each host mounts its own /tmp), removed on drop.
struct Dir(PathBuf);

impl Dir {
    fn new(name: &str) -> Self {
        let p = Path::new(env!("CARGO_TARGET_TMPDIR"))
            .join(format!("cluster-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&p);
        std::fs::create_dir_all(&p).expect("test folder");
        Self(p)
    }
}

impl Drop for Dir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// A tiny hopper run: 2 actors of 4 envs, 125 steps a round.
const TOPOLOGY: &str = "task = \"hopper\"\nactors = 2\nenvs_per_actor = 4\nsteps = 125\n";

/// A credentials file as the bridges want it: `text`, mode 0600.
fn write_secret(path: &Path, text: impl AsRef<[u8]>) {
    std::fs::write(path, text).expect("secret");
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(path, std::fs::Permissions::from_mode(0o600)).expect("chmod");
    }
}

/// The same run across hosts: learner on a, actor 0 on b, actor 1 on c.
fn cluster_topology(dir: &Path, rounds: u32, seed: u64, secret: &str) -> PathBuf {
    cluster_topology_with(dir, rounds, seed, secret, "")
}

/// [`cluster_topology`] with `extra` topology lines (`checkpoint_every = 2\n`, ...).
fn cluster_topology_with(dir: &Path, rounds: u32, seed: u64, secret: &str, extra: &str) -> PathBuf {
    let cred = dir.join(format!("secret-{secret}"));
    write_secret(&cred, format!("darl:{secret}\n"));
    let p = dir.join(format!("cluster-{secret}-{rounds}.toml"));
    std::fs::write(
        &p,
        format!(
            "{TOPOLOGY}{extra}rounds = {rounds}\nseed = {seed}\ncredentials = \"{}\"\n\
             [[hosts]]\nname = \"a\"\nendpoint = \"tcp/198.18.1.1:7447\"\n\
             [[hosts]]\nname = \"b\"\nendpoint = \"tcp/198.18.1.2:7447\"\n\
             [[hosts]]\nname = \"c\"\nendpoint = \"tcp/198.18.2.2:7447\"\n\
             [placement]\nlearner = \"a\"\nactors = [{{ host = \"b\", count = 1 }}, {{ host = \"c\", count = 1 }}]\n",
            cred.display()
        ),
    )
    .expect("topology");
    p
}

fn one_host_topology(dir: &Path, rounds: u32, seed: u64) -> PathBuf {
    let p = dir.join("one-host.toml");
    std::fs::write(&p, format!("{TOPOLOGY}rounds = {rounds}\nseed = {seed}\n")).expect("topology");
    p
}

fn finish(child: Child, what: &str) -> (Output, serde_json::Value) {
    let out = child.wait_with_output().expect("wait");
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        out.status.success(),
        "{what} failed: {}\n{stdout}",
        String::from_utf8_lossy(&out.stderr)
    );
    let json = common::last_json(&stdout);
    (out, json)
}

fn audit(file: &Path) -> serde_json::Value {
    let (ok, stdout, stderr) = common::darl(&["audit", file.to_str().expect("utf8")]);
    assert!(ok, "audit of {} failed: {stderr}\n{stdout}", file.display());
    common::last_json(&stdout)
}

/// Runs the cluster topology on a, b and c; `during` acts on the hosts while it runs.
/// Returns the learner's run folder and the summaries of b and c.
fn run_three(
    hosts: &Hosts,
    topo: &Path,
    dir: &Path,
    during: impl FnOnce(&Path),
) -> (PathBuf, serde_json::Value, serde_json::Value) {
    run_three_with(hosts, topo, dir, &[], during).0
}

/// [`run_three`] with `extra` arguments on every host; also returns a's summary.
fn run_three_with(
    hosts: &Hosts,
    topo: &Path,
    dir: &Path,
    extra: &[&str],
    during: impl FnOnce(&Path),
) -> (
    (PathBuf, serde_json::Value, serde_json::Value),
    serde_json::Value,
) {
    let outs = host_folders(dir);
    // The other hosts first: they wait for the learner's host.
    let b = hosts.run_with("b", topo, &outs[1], extra);
    let c = hosts.run_with("c", topo, &outs[2], extra);
    let a = hosts.run_with("a", topo, &outs[0], extra);
    during(&outs[0]);
    let (_, sa) = finish(a, "host a");
    let (_, sb) = finish(b, "host b");
    let (_, sc) = finish(c, "host c");
    assert_eq!(sb["actors"], serde_json::json!([0]), "{sb}");
    assert_eq!(sc["actors"], serde_json::json!([1]), "{sc}");
    assert_eq!(sa["audit"]["ok"], true, "{sa}");
    // Each remote bridge sent (at least) its actor's chunk of every round, and
    // ended on the stop.
    // (rounds counts the metrics' lines, which a resumed run continues).
    let rounds = sa["rounds"].as_u64().expect("rounds") - sa["resumed_from"].as_u64().unwrap_or(0);
    for s in [&sb, &sc] {
        assert!(s["bridge"]["chunks"].as_u64() >= Some(rounds), "{s}");
        assert_eq!(s["bridge"]["stopped"], true, "{s}");
    }
    eprintln!("bridges: b {} / c {}", sb["bridge"], sc["bridge"]);
    ((outs[0].clone(), sb, sc), sa)
}

/// Each host's folder of a test's run: a's is the run folder.
fn host_folders(dir: &Path) -> Vec<PathBuf> {
    ["a", "b", "c"]
        .iter()
        .map(|h| dir.join(format!("run-{h}")))
        .collect()
}

#[test]
fn a_run_across_three_hosts_matches_the_one_host_run_round_by_round() {
    let Some(hosts) = Hosts::new("same") else {
        return;
    };
    let dir = Dir::new("same");
    let (ok, stdout, stderr) = common::darl(&[
        "run",
        one_host_topology(&dir.0, 5, 3).to_str().expect("utf8"),
        "--out",
        dir.0.join("one").to_str().expect("utf8"),
        "--quiet",
    ]);
    assert!(ok, "one-host run: {stderr}\n{stdout}");
    let topo = cluster_topology(&dir.0, 5, 3, "s3cret");
    let (a, sb, sc) = run_three(&hosts, &topo, &dir.0, |_| {});
    for s in [&sb, &sc] {
        assert_eq!(s["actor_restarts"].as_u64(), Some(0), "{s}");
        assert_eq!(
            s["bridge"]["chunks"].as_u64(),
            Some(5),
            "exactly one chunk a round: {s}"
        );
    }
    let (one, three) = (common::metrics(&dir.0.join("one")), common::metrics(&a));
    assert_eq!(three.len(), 5);
    assert_eq!(common::fingerprint(&one), common::fingerprint(&three));
    // The recording on a holds every chunk of both remote actors, once.
    let rep = audit(&a.join("run.mcap"));
    assert_eq!(rep["ok"], true, "{rep}");
    assert_eq!(
        rep["chunks_per_actor"],
        serde_json::json!({"0": 5, "1": 5}),
        "{rep}"
    );
    assert_eq!(rep["duplicate_chunks"], 0, "{rep}");
}

#[test]
fn a_link_down_for_5_s_loses_and_doubles_no_chunk() {
    let Some(hosts) = Hosts::new("link") else {
        return;
    };
    let dir = Dir::new("link");
    let rounds = 12;
    let (ok, stdout, stderr) = common::darl(&[
        "run",
        one_host_topology(&dir.0, rounds, 5).to_str().expect("utf8"),
        "--out",
        dir.0.join("one").to_str().expect("utf8"),
        "--quiet",
    ]);
    assert!(ok, "one-host run: {stderr}\n{stdout}");
    let topo = cluster_topology(&dir.0, rounds, 5, "s3cret");
    let (a, _, _) = run_three(&hosts, &topo, &dir.0, |a_out| {
        // Down at round 3, for 5 s: b's chunks and a's policies meet a dead link.
        common::wait_for_rounds(a_out, 3, Duration::from_secs(120));
        hosts.link_b(false);
        std::thread::sleep(Duration::from_secs(5));
        hosts.link_b(true);
    });
    let three = common::metrics(&a);
    assert_eq!(three.len(), rounds as usize);
    for r in &three {
        assert_eq!(
            (r["stale_chunks"].as_u64(), r["duplicate_chunks"].as_u64()),
            (Some(0), Some(0)),
            "{r}"
        );
    }
    assert_eq!(
        common::fingerprint(&common::metrics(&dir.0.join("one"))),
        common::fingerprint(&three)
    );
    let rep = audit(&a.join("run.mcap"));
    assert_eq!(
        rep["chunks_per_actor"],
        serde_json::json!({"0": rounds, "1": rounds}),
        "{rep}"
    );
    assert_eq!(rep["duplicate_chunks"], 0, "{rep}");
}

#[test]
fn a_killed_remote_actor_is_restarted_by_its_own_host() {
    let Some(hosts) = Hosts::new("kill") else {
        return;
    };
    let dir = Dir::new("kill");
    let rounds = 8;
    let topo = cluster_topology(&dir.0, rounds, 2, "s3cret");
    let (a, sb, sc) = run_three(&hosts, &topo, &dir.0, |a_out| {
        common::wait_for_rounds(a_out, 3, Duration::from_secs(120));
        // Actor 1 runs on c: its launcher must notice and restart it.
        let c_out = a_out.with_file_name("run-c");
        let pids: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(c_out.join("processes.json")).expect("c's processes.json"),
        )
        .expect("json");
        let pid = pids["actors"][0].as_u64().expect("actor pid");
        assert!(common::signal(pid, "-9"));
    });
    let m = common::metrics(&a);
    assert_eq!(
        m.len(),
        rounds as usize,
        "every round done after the restart"
    );
    common::assert_rounds_whole(&m, 1000);
    assert_eq!(sc["actor_restarts"].as_u64(), Some(1), "{sc}");
    assert_eq!(sb["actor_restarts"].as_u64(), Some(0), "{sb}");
}

/// A run across hosts continues from its checkpoints with `--resume` on every host
/// (each host keeps its own processes' files) and ends as the one-host run that was
/// never stopped; hosts resumed from different rounds refuse to go on, and say from
/// which round to resume them all.
#[test]
fn a_run_across_hosts_resumed_on_every_host_matches_the_one_host_run() {
    let Some(hosts) = Hosts::new("resume") else {
        return;
    };
    let dir = Dir::new("resume");
    let (rounds, stop, seed) = (6, 4, 4);
    let (ok, stdout, stderr) = common::darl(&[
        "run",
        one_host_topology(&dir.0, rounds, seed)
            .to_str()
            .expect("utf8"),
        "--out",
        dir.0.join("one").to_str().expect("utf8"),
        "--quiet",
    ]);
    assert!(ok, "one-host run: {stderr}\n{stdout}");
    let every_2 = "checkpoint_every = 2\n";
    let part = cluster_topology_with(&dir.0, stop, seed, "s3cret", every_2);
    run_three(&hosts, &part, &dir.0, |_| {});
    let outs = host_folders(&dir.0);
    // Each host holds only its own processes' files.
    let files = |out: &Path| {
        let mut v: Vec<String> = std::fs::read_dir(out.join("checkpoints"))
            .expect("checkpoints")
            .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    };
    assert_eq!(
        files(&outs[0]),
        ["learner-000002.ckpt", "learner-000004.ckpt"]
    );
    assert_eq!(
        files(&outs[1]),
        ["actor-0-000002.ckpt", "actor-0-000004.ckpt"]
    );
    assert_eq!(
        files(&outs[2]),
        ["actor-1-000002.ckpt", "actor-1-000004.ckpt"]
    );

    let whole = cluster_topology_with(&dir.0, rounds, seed, "s3cret", every_2);
    let ((a, sb, sc), sa) = run_three_with(&hosts, &whole, &dir.0, &["--resume"], |_| {});
    assert_eq!(sa["resumed_from"], stop, "{sa}");
    assert_eq!(sa["rounds"], rounds, "{sa}");
    for s in [&sb, &sc] {
        assert_eq!(s["resumed_from"], stop, "{s}");
        assert_eq!(
            s["bridge"]["chunks"].as_u64(),
            Some(u64::from(rounds - stop)),
            "{s}"
        );
    }
    assert_eq!(
        common::fingerprint(&common::metrics(&dir.0.join("one"))),
        common::fingerprint(&common::metrics(&a)),
        "the resumed run across hosts differs from the one-host run"
    );

    // Now a at round 4 and b and c at their newest, 6: their actors meet policy 5
    // instead of 7, refuse to go on, and name the round every host still holds;
    // a hears no more heartbeats from them and ends too.
    let longer = cluster_topology_with(
        &dir.0,
        rounds + 2,
        seed,
        "s3cret",
        "checkpoint_every = 2\nheartbeat_timeout_s = 5\n",
    );
    let b = hosts.run_with("b", &longer, &outs[1], &["--resume"]);
    let c = hosts.run_with("c", &longer, &outs[2], &["--resume"]);
    let a = hosts.run_with("a", &longer, &outs[0], &["--resume-round", "4"]);
    for (child, host) in [(b, "b"), (c, "c"), (a, "a")] {
        let out = child.wait_with_output().expect("wait");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            !out.status.success(),
            "host {host} went on out of step: {err}"
        );
        eprintln!("host {host}: {}", err.trim());
        let want = if host == "a" {
            "has sent no heartbeat"
        } else {
            "start every host with `--resume-round 4`"
        };
        assert!(err.contains(want), "host {host}: {err}");
    }

    // A host started afresh (without --resume) sets its checkpoints aside, so that
    // the run's files survive the slip.
    let mut b = hosts.run_with("b", &longer, &outs[1], &[]);
    let kept = outs[1].join("checkpoints.prev/actor-0-000006.ckpt");
    let t0 = Instant::now();
    while !kept.exists() {
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "no {}",
            kept.display()
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    ctrl_c(&b);
    let _ = b.wait();
}

/// SIGINT to `child`'s process group ([`Hosts::run_with`] gives it its own), as a
/// terminal's Ctrl-C: the launcher and every role it started hear it.
fn ctrl_c(child: &Child) {
    let group = format!("-{}", child.id());
    let ok = std::process::Command::new("kill")
        .args(["-INT", "--", &group])
        .status()
        .expect("kill runs")
        .success();
    assert!(ok, "kill -INT -- {group}");
}

/// Ctrl-C on the learner's host (SIGINT to its whole process group, bridge
/// included) stops the other hosts too: its bridge passes a stop on before it ends.
#[test]
fn ctrl_c_on_the_learners_host_stops_every_host() {
    let Some(hosts) = Hosts::new("ctrlc") else {
        return;
    };
    let dir = Dir::new("ctrlc");
    let topo = cluster_topology(&dir.0, 1000, 1, "s3cret");
    let outs = host_folders(&dir.0);
    let b = hosts.run_with("b", &topo, &outs[1], &[]);
    let c = hosts.run_with("c", &topo, &outs[2], &[]);
    let a = hosts.run_with("a", &topo, &outs[0], &[]);
    common::wait_for_rounds(&outs[0], 2, Duration::from_secs(120));
    ctrl_c(&a);
    let t0 = Instant::now();
    for (mut child, host) in [(b, "b"), (c, "c")] {
        // Their bridges would otherwise wait 300 s for the learner's host.
        while child.try_wait().expect("wait").is_none() {
            assert!(
                t0.elapsed() < Duration::from_secs(60),
                "host {host} did not stop after a Ctrl-C on a"
            );
            std::thread::sleep(Duration::from_millis(100));
        }
        let (_, summary) = finish(child, host);
        assert_eq!(summary["bridge"]["stopped"], true, "{summary}");
    }
    let out = a.wait_with_output().expect("a");
    assert!(!out.status.success(), "a was interrupted");
}

/// `darl-reward-gateway`, built next to `darl` like the bridge.
fn gateway_binary() -> PathBuf {
    bridge_binary().with_file_name("darl-reward-gateway")
}

fn wait_for(file: &Path, what: &str, child: &mut Child) {
    let t0 = Instant::now();
    while !file.exists() {
        if let Ok(Some(st)) = child.try_wait() {
            let mut err = String::new();
            if let Some(mut e) = child.stderr.take() {
                use std::io::Read;
                let _ = e.read_to_string(&mut err);
            }
            panic!("{what} exited ({st}) before it was ready: {err}");
        }
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "{what} was not ready within 60 s"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
}

#[test]
fn a_reward_server_on_a_answers_queries_from_b_in_rust_and_in_python() {
    let Some(hosts) = Hosts::new("reward") else {
        return;
    };
    let dir = Dir::new("reward");
    let ens = dir.0.join("r.ensemble");
    let (ok, _, err) = common::darl(&[
        "ensemble",
        "synth",
        "--task",
        "hopper",
        "--members",
        "8",
        "--seed",
        "4",
        "--out",
        ens.to_str().expect("utf8"),
    ]);
    assert!(ok, "synth: {err}");
    let cred = dir.0.join("secret");
    write_secret(&cred, "darl:gate-secret\n");
    let (served, local, listening) = (
        dir.0.join("served"),
        dir.0.join("local.json"),
        dir.0.join("listening"),
    );
    // On a: the server, a query on a's own bus (the reference), then the gateway.
    let darl = env!("CARGO_BIN_EXE_darl");
    let gw = gateway_binary();
    let script = format!(
        "({darl} serve --ensemble {ens} --ready-file {served} > {log} 2>&1 &) && \
         while [ ! -e {served} ]; do sleep 0.05; done && \
         {gw} query --obs-dim 11 --act-dim 3 --count 64 --seed 7 > {local} && \
         exec {gw} serve --listen tcp/198.18.1.1:7448 --credentials {cred} --ready-file {listening}",
        ens = ens.display(),
        served = served.display(),
        log = dir.0.join("serve.log").display(),
        gw = gw.display(),
        local = local.display(),
        cred = cred.display(),
        listening = listening.display(),
    );
    let mut a = hosts
        .0
        .shell("a", &script)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("ip netns exec runs");
    wait_for(&listening, "the gateway on a", &mut a);
    let reference: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&local).expect("local query")).expect("json");
    // From b, the Rust client.
    let out = hosts
        .0
        .command_net("b", gw.as_os_str())
        .args(["query", "--connect", "tcp/198.18.1.1:7448", "--credentials"])
        .arg(&cred)
        .args([
            "--obs-dim",
            "11",
            "--act-dim",
            "3",
            "--count",
            "64",
            "--seed",
            "7",
        ])
        .output()
        .expect("query runs");
    assert!(
        out.status.success(),
        "remote query: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let remote = common::last_json(&String::from_utf8_lossy(&out.stdout));
    assert_eq!(
        remote["rewards"], reference["rewards"],
        "the remote answer is the local one"
    );
    assert_eq!(remote["ensemble_hash"], reference["ensemble_hash"]);
    assert_eq!(remote["members"], 8);
    // From b, the Python client, on the same pairs.
    let python = common::python_venv();
    let check = format!(
        r#"
import json, numpy as np
from darl_reward.remote import RemoteRewardClient
ref = json.load(open("{local}"))
obs = np.array(ref["obs"], dtype=np.float32).reshape(-1, 11)
act = np.array(ref["act"], dtype=np.float32).reshape(-1, 3)
with RemoteRewardClient("tcp/198.18.1.1:7448", credentials="{cred}") as c:
    r, reply = c.rewards(obs, act)
want = np.array(ref["rewards"], dtype=np.float32)
assert reply.members == 8, reply
assert np.array_equal(r, want), (r[:4], want[:4])
# The `darl-reward` command over --connect: its deterministic pairs, answered as the
# client answers them.
import contextlib, io
from darl_reward.cli import deterministic_pairs, main
buf = io.StringIO()
with contextlib.redirect_stdout(buf):
    code = main(["--connect", "tcp/198.18.1.1:7448", "--credentials", "{cred}", "--pairs", "5", "--seed", "2"])
assert code == 0, code
cli = json.loads(buf.getvalue().strip().splitlines()[-1])
o, a = deterministic_pairs(5, 11, 3, 2)
with RemoteRewardClient("tcp/198.18.1.1:7448", credentials="{cred}") as c:
    r2, reply2 = c.rewards(o, a, 11, 3)
assert cli["rewards"] == list(r2) and len(r2) == 5, (cli, r2)
assert cli["members"] == 8 and cli["ensemble_hash"] == reply2.ensemble_hash, cli
print(json.dumps({{"pairs": len(r), "hash": hex(reply.ensemble_hash)}}))
"#,
        local = local.display(),
        cred = cred.display()
    );
    let out = hosts
        .0
        .command_net("b", python.as_os_str())
        .args(["-c", &check])
        .output()
        .expect("python runs");
    assert!(
        out.status.success(),
        "python remote client: {}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    // A client with another password gets no answer.
    let wrong = dir.0.join("wrong");
    write_secret(&wrong, "darl:not-it\n");
    let out = hosts
        .0
        .command_net("b", gw.as_os_str())
        .args(["query", "--connect", "tcp/198.18.1.1:7448", "--credentials"])
        .arg(&wrong)
        .args(["--obs-dim", "11", "--act-dim", "3", "--count", "4"])
        .output()
        .expect("query runs");
    assert!(!out.status.success(), "the wrong password got an answer");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("credentials"), "{err}");
    let _ = a.kill();
}
