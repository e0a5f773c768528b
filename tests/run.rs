//! End-to-end runs of `darl run`: real recorder, learner and actor processes on an
//! isolated bus.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::Duration;

mod common;

use common::{TempDir, darl};

fn topology(dir: &Path, iterations: u32, seed: u64) -> PathBuf {
    topology_with(dir, iterations, seed, "")
}

/// A tiny hopper topology (1,000 samples per round) plus `extra` TOML lines.
fn topology_with(dir: &Path, iterations: u32, seed: u64, extra: &str) -> PathBuf {
    std::fs::create_dir_all(dir).expect("tmp dir");
    let p = dir.join(format!("topology-{iterations}.toml"));
    std::fs::write(&p, format!("task = \"hopper\"\nactors = 2\nenvs_per_actor = 4\nsteps = 125\nrounds = {iterations}\nseed = {seed}\n{extra}")).expect("write topology");
    p
}

fn start(topo: &Path, out: &Path) -> Child {
    start_with(topo, out, &[])
}

fn start_with(topo: &Path, out: &Path, extra: &[&str]) -> Child {
    Command::new(env!("CARGO_BIN_EXE_darl"))
        .args([
            "run",
            topo.to_str().expect("utf8"),
            "--out",
            out.to_str().expect("utf8"),
            "--quiet",
        ])
        .args(extra)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("darl runs")
}

/// `darl audit` on a file: exit code and the JSON report (its last stdout line).
fn audit(file: &Path, repair: Option<&Path>) -> (i32, serde_json::Value) {
    let mut c = Command::new(env!("CARGO_BIN_EXE_darl"));
    c.args(["audit", file.to_str().expect("utf8")]);
    if let Some(r) = repair {
        c.args(["--repair", r.to_str().expect("utf8")]);
    }
    let out = c.output().expect("darl audit runs");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let last = stdout.lines().last().unwrap_or("null");
    (
        out.status.code().unwrap_or(-1),
        serde_json::from_str(last).unwrap_or(serde_json::Value::Null),
    )
}

fn wait_for_rounds(out: &Path, n: usize) {
    common::wait_for_rounds(out, n, Duration::from_secs(90));
}

fn pids(out: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(out.join("processes.json")).expect("pids"))
        .expect("json")
}

fn kill9(pid: u64) {
    assert!(common::signal(pid, "-9"));
}

fn finish(child: Child) -> serde_json::Value {
    let out = child.wait_with_output().expect("wait");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "darl run failed: {stderr}");
    let stdout = String::from_utf8_lossy(&out.stdout);
    serde_json::from_str(stdout.lines().last().expect("summary line")).expect("JSON summary")
}

#[test]
fn learner_and_two_actors_improve_the_true_return() {
    let tmp = TempDir::new("e2e-learn");
    let dir = tmp.path().to_path_buf();
    let summary = finish(start(&topology(&dir, 8, 0), &dir.join("run")));
    assert_eq!(summary["rounds"], 8);
    let m = common::metrics(&dir.join("run"));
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
        // The learner's own whole-episode sums (used for reward consistency) see the
        // same episodes as the actors' headers; on the true reward both sums agree.
        let ret = &r["returns"];
        assert_eq!(ret["episodes"], r["episodes"], "round {}", i + 1);
        if let Some(tr) = r["train_return"].as_f64() {
            let n = ret["episodes"].as_f64().expect("episodes");
            let mine = ret["true_return_sum"].as_f64().expect("sum") / n;
            assert!(
                (mine - tr).abs() < 1e-3 * tr.abs().max(1.0),
                "{mine} vs {tr}"
            );
            assert_eq!(ret["true_return_sum"], ret["learned_return_sum"]);
        }
    }
    assert!(dir.join("run/policy.bin").exists());
    // The recording: every policy, every chunk of both actors, every round's metrics.
    assert_eq!(summary["audit"]["ok"], true, "{summary}");
    let (code, rep) = audit(&dir.join("run/run.mcap"), None);
    assert_eq!(code, 0, "{rep}");
    assert_eq!(rep["complete"], true);
    assert_eq!(rep["topics"]["/darl/policy"], 8);
    assert_eq!(rep["topics"]["/darl/trajectory"], 16);
    assert_eq!(rep["topics"]["/darl/metrics"], 8);
    assert_eq!(rep["chunks_per_actor"]["0"], 8);
    assert_eq!(rep["chunks_per_actor"]["1"], 8);
    assert_eq!(rep["policy_versions"], serde_json::json!([1, 8]));
    assert!(
        rep["topics"]["/darl/control"]
            .as_u64()
            .expect("stop recorded")
            >= 1
    );
    assert!(
        rep["metadata"]["config"]["text"]
            .as_str()
            .expect("config stored")
            .contains("steps = 125")
    );
}

/// The run of `topology_with(dir, rounds, seed, extra)` made twice: whole, in
/// `dir/whole`, and in `dir/part` stopped after round `stop` and resumed from its
/// checkpoint there. Checks that the resume started at `stop`, passed its audit and
/// logged the same rounds as the whole run; returns the two run folders.
fn whole_and_resumed(
    dir: &Path,
    rounds: u32,
    stop: u32,
    seed: u64,
    extra: &str,
) -> (PathBuf, PathBuf) {
    let whole = dir.join("whole");
    let w = finish(start(&topology_with(dir, rounds, seed, extra), &whole));
    assert_eq!(w["rounds"], rounds, "{w}");
    let part = dir.join("part");
    finish(start(&topology_with(dir, stop, seed, extra), &part));
    let resumed = finish(start_with(
        &topology_with(dir, rounds, seed, extra),
        &part,
        &["--resume"],
    ));
    assert_eq!(resumed["resumed_from"], stop, "{resumed}");
    assert_eq!(resumed["rounds"], rounds);
    assert_eq!(resumed["audit"]["ok"], true, "{resumed}");
    assert_eq!(
        common::fingerprint(&common::metrics(&whole)),
        common::fingerprint(&common::metrics(&part)),
        "resumed rounds differ from the uninterrupted run"
    );
    (whole, part)
}

#[test]
fn a_resumed_run_matches_an_uninterrupted_one() {
    let tmp = TempDir::new("e2e-resume");
    let (_, part) = whole_and_resumed(tmp.path(), 6, 4, 3, "checkpoint_every = 2\n");
    // --resume-round picks one of the kept rounds (4 and 6 now), and only those.
    let topo = topology_with(tmp.path(), 8, 3, "checkpoint_every = 2\n");
    let (topo, part_s) = (topo.to_str().expect("utf8"), part.to_str().expect("utf8"));
    let (ok, _, err) = common::darl(&["run", topo, "--out", part_s, "--resume-round", "5"]);
    assert!(!ok);
    assert!(
        err.contains("no complete checkpoint of round 5") && err.contains("[4, 6]"),
        "{err}"
    );
}

/// Reward learning resumes exactly too: DARL (g_steps 5) stopped at round 6, in the
/// middle of its second iteration, and continued to round 10 ends with the same
/// members, policy and rounds as a run never stopped.
#[test]
fn a_resumed_reward_learning_run_matches_an_uninterrupted_one() {
    let tmp = TempDir::new("e2e-learn-resume");
    let demos = Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/experts/hopper/demos.bin");
    let extra = format!(
        "checkpoint_every = 3\nalgo = \"darl\"\ndemos = \"{}\"\n",
        demos.display()
    );
    let (whole, part) = whole_and_resumed(tmp.path(), 10, 6, 5, &extra);
    // The files name their own command line (bus prefix, --resume-round): compare
    // what they hold, not their bytes.
    let members = |run: &Path| {
        darl_reward::Ensemble::load(&run.join("reward.ensemble"))
            .expect("ensemble")
            .with_provenance(Vec::new())
    };
    let (a, b) = (members(&whole), members(&part));
    assert_eq!(a.len(), 2, "one member per iteration");
    assert!(a == b, "the resumed run's members differ");
    let agent = |run: &Path| {
        darl_learner::PolicyFile::load(&run.join("policy.bin"))
            .expect("policy")
            .agent
    };
    assert!(
        agent(&whole) == agent(&part),
        "the resumed run's policy differs"
    );
}

/// A fresh run in a folder with an older run's checkpoints starts by deleting them:
/// they must not outrank its own files or be resumed as its own.
#[test]
fn a_fresh_run_clears_an_older_runs_checkpoints() {
    let tmp = TempDir::new("e2e-fresh-clears");
    let dir = tmp.path().to_path_buf();
    let out = dir.join("run");
    let stale = out.join("checkpoints");
    std::fs::create_dir_all(&stale).expect("dir");
    for f in [
        "learner-000999.ckpt",
        "actor-0-000999.ckpt",
        "actor-1-000999.ckpt",
    ] {
        std::fs::write(stale.join(f), b"an older run's").expect("stale file");
    }
    let summary = finish(start(
        &topology_with(&dir, 4, 0, "checkpoint_every = 2\n"),
        &out,
    ));
    assert_eq!(summary["rounds"], 4);
    let mut names: Vec<String> = std::fs::read_dir(&stale)
        .expect("checkpoints")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(
        names,
        [
            "actor-0-000002.ckpt",
            "actor-0-000004.ckpt",
            "actor-1-000002.ckpt",
            "actor-1-000004.ckpt",
            "learner-000002.ckpt",
            "learner-000004.ckpt"
        ]
    );
}

#[test]
fn a_killed_learner_ends_the_run_naming_its_last_checkpoint() {
    let tmp = TempDir::new("e2e-learner-kill");
    let dir = tmp.path().to_path_buf();
    let out = dir.join("run");
    let child = start(&topology_with(&dir, 200, 0, "checkpoint_every = 2\n"), &out);
    wait_for_rounds(&out, 5);
    kill9(pids(&out)["learner"].as_u64().expect("learner pid"));
    let res = child.wait_with_output().expect("wait");
    assert!(!res.status.success());
    let err = String::from_utf8_lossy(&res.stderr);
    assert!(err.contains("the learner failed"), "{err}");
    assert!(err.contains("last checkpoint is round"), "{err}");
    assert!(err.contains("--resume"), "{err}");
}

#[test]
fn a_killed_recorder_leaves_a_file_that_audit_flags_and_repairs() {
    let tmp = TempDir::new("e2e-recorder-kill");
    let dir = tmp.path().to_path_buf();
    let out = dir.join("run");
    let child = start(&topology(&dir, 400, 0), &out);
    wait_for_rounds(&out, 3);
    // While the run lives, its shared memory is private to this user.
    let p = pids(&out);
    let prefix = p["bus_prefix"].as_str().expect("prefix").to_string();
    let mut segments = 0;
    for e in std::fs::read_dir("/dev/shm").expect("/dev/shm").flatten() {
        if e.file_name()
            .to_string_lossy()
            .starts_with(&format!("{prefix}_"))
        {
            use std::os::unix::fs::PermissionsExt;
            let mode = e.metadata().expect("stat").permissions().mode();
            assert_eq!(mode & 0o077, 0, "{:?} is mode {mode:o}", e.path());
            segments += 1;
        }
    }
    assert!(segments > 0, "no shared-memory segments found for {prefix}");
    // Let the recorder close a few one-second chunks, then kill it mid-run.
    std::thread::sleep(Duration::from_millis(2500));
    kill9(p["recorder"].as_u64().expect("recorder pid"));
    std::thread::sleep(Duration::from_millis(300));
    kill9(p["learner"].as_u64().expect("learner pid"));
    let _ = child.wait_with_output();
    let mcap = out.join("run.mcap");
    let (code, rep) = audit(&mcap, None);
    assert_eq!(code, 1, "a cut file must fail the audit: {rep}");
    assert_eq!(rep["complete"], false);
    let fixed = dir.join("repaired.mcap");
    let (code, rep) = audit(&mcap, Some(&fixed));
    assert_eq!(code, 0, "{rep}");
    assert_eq!(rep["complete"], true);
    let chunks = rep["topics"]["/darl/trajectory"]
        .as_u64()
        .expect("chunks kept");
    assert!(chunks >= 4, "only {chunks} chunks recovered");
    // The run's shared memory is gone once the launcher has exited.
    let left: Vec<_> = std::fs::read_dir("/dev/shm")
        .expect("/dev/shm")
        .flatten()
        .filter(|e| {
            e.file_name()
                .to_string_lossy()
                .starts_with(&format!("{prefix}_"))
        })
        .collect();
    assert!(left.is_empty(), "{} segments left behind", left.len());
}

#[test]
fn a_killed_actor_is_restarted_and_no_round_is_lost_or_doubled() {
    let tmp = TempDir::new("e2e-kill");
    let dir = tmp.path().to_path_buf();
    let out = dir.join("run");
    let child = start(&topology(&dir, 40, 1), &out);
    // Wait until a few rounds are done, then SIGKILL actor 0.
    wait_for_rounds(&out, 3);
    kill9(pids(&out)["actors"][0].as_u64().expect("actor pid"));
    let summary = finish(child);
    assert!(
        summary["actor_restarts"].as_u64().expect("restarts") >= 1,
        "{summary}"
    );
    assert_eq!(summary["rounds"], 40);
    common::assert_rounds_whole(&common::metrics(&out), 1000);
    // The recording holds both actors' chunks, the restarted one's included.
    assert_eq!(summary["audit"]["ok"], true, "{summary}");
}

#[test]
fn an_actor_restarted_after_the_binary_was_replaced_runs_the_parents_build() {
    // A rebuild under a long run replaces the binary's file: the supervisor must
    // restart a role from its own (now unlinked) binary, not fail on the path or
    // start whatever the path now holds (here a script that would exit 3).
    let tmp = TempDir::new("e2e-replaced-binary");
    let dir = tmp.path().to_path_buf();
    let bin = dir.join("bin");
    std::fs::create_dir_all(&bin).expect("bin dir");
    let exe = bin.join("darl");
    std::fs::copy(env!("CARGO_BIN_EXE_darl"), &exe).expect("copy darl");
    let out = dir.join("run");
    let child = Command::new(&exe)
        .args(["run", topology(&dir, 30, 2).to_str().expect("utf8")])
        .args(["--out", out.to_str().expect("utf8"), "--quiet"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("darl runs");
    wait_for_rounds(&out, 3);
    let impostor = bin.join("darl.new");
    std::fs::write(&impostor, "#!/bin/sh\nexit 3\n").expect("script");
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&impostor, std::fs::Permissions::from_mode(0o755)).expect("chmod");
    std::fs::rename(&impostor, &exe).expect("replace the binary");
    kill9(pids(&out)["actors"][0].as_u64().expect("actor pid"));
    let summary = finish(child);
    assert!(
        summary["actor_restarts"].as_u64().expect("restarts") >= 1,
        "{summary}"
    );
    assert_eq!(summary["rounds"], 30);
    assert_eq!(summary["audit"]["ok"], true, "{summary}");
}

#[test]
fn two_runs_in_parallel_do_not_interfere() {
    let tmp = TempDir::new("e2e-parallel");
    let dir = tmp.path().to_path_buf();
    let topo_a = topology(&dir.join("a"), 5, 7);
    let alone = finish(start(&topo_a, &dir.join("alone")));
    assert_eq!(alone["rounds"], 5);
    let topo_b = topology(&dir.join("b"), 5, 8);
    let (a, b) = (
        start(&topo_a, &dir.join("a-run")),
        start(&topo_b, &dir.join("b-run")),
    );
    let (sa, sb) = (finish(a), finish(b));
    assert_eq!(
        (sa["rounds"].clone(), sb["rounds"].clone()),
        (5.into(), 5.into())
    );
    // Same seed, same numbers, whether or not another run shares the machine and bus.
    assert_eq!(
        common::fingerprint(&common::metrics(&dir.join("alone"))),
        common::fingerprint(&common::metrics(&dir.join("a-run")))
    );
    assert_ne!(
        common::fingerprint(&common::metrics(&dir.join("a-run"))),
        common::fingerprint(&common::metrics(&dir.join("b-run")))
    );
}

#[test]
fn a_second_run_on_a_folder_in_use_is_refused_and_the_first_finishes() {
    let tmp = TempDir::new("e2e-lock");
    let dir = tmp.path().to_path_buf();
    let topo = topology(&dir, 20, 3);
    let out = dir.join("run");
    let first = start(&topo, &out);
    wait_for_rounds(&out, 1);
    let (ok, _, err) = darl(&[
        "run",
        topo.to_str().expect("utf8"),
        "--out",
        out.to_str().expect("utf8"),
        "--quiet",
    ]);
    assert!(!ok);
    assert!(err.contains("is in use by another run (pid "), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(finish(first)["rounds"], 20);
    assert_eq!(
        common::metrics_len(&out),
        20,
        "the refused run touched the first one's metrics"
    );
}

/// A tmpfs mounted for a test, unmounted (and its folder removed) on drop.
struct SmallDisk(PathBuf);

impl SmallDisk {
    /// A tmpfs with mount `options` at `<tmp>/darl-<pid>-<name>`; `None` (with the
    /// reason printed) where tmpfs cannot be mounted, e.g. not root.
    fn mount(name: &str, options: &str) -> Option<Self> {
        let dir = std::env::temp_dir().join(format!("darl-{}-{name}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("mount point");
        let ok = Command::new("mount")
            .args(["-t", "tmpfs", "-o", options, "tmpfs"])
            .arg(&dir)
            .stderr(Stdio::null())
            .status()
            .is_ok_and(|s| s.success());
        if !ok {
            eprintln!(
                "skipped: cannot mount a tmpfs at {} (needs root)",
                dir.display()
            );
            let _ = std::fs::remove_dir_all(&dir);
            return None;
        }
        Some(Self(dir))
    }
}

impl Drop for SmallDisk {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.0).status();
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

#[test]
fn a_full_disk_ends_the_run_with_the_cause_and_leaves_no_temporary_file() {
    let Some(disk) = SmallDisk::mount("full-disk", "size=600k") else {
        return;
    };
    let out = disk.0.join("run");
    let out_s = out.to_str().expect("utf8");
    let (ok, _, err) = darl(&[
        "expert",
        "--task",
        "hopper",
        "--scale",
        "tiny",
        "--iterations",
        "3",
        "--out",
        out_s,
    ]);
    assert!(!ok);
    assert!(
        err.contains("No space left on device") || err.contains("is full"),
        "the cause is not named: {err}"
    );
    assert!(
        !err.contains("panicked") && !err.contains("exit status: 101"),
        "{err}"
    );
    let leftovers: Vec<_> = walk(&out)
        .into_iter()
        .filter(|p| p.extension().is_some_and(|e| e == "tmp"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
    assert!(
        !out.join("policy.bin").exists(),
        "a result that looks complete"
    );
}

fn walk(dir: &Path) -> Vec<PathBuf> {
    let mut v = Vec::new();
    for e in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        let p = e.path();
        if p.is_dir() {
            v.extend(walk(&p));
        } else {
            v.push(p);
        }
    }
    v
}

#[test]
fn a_read_only_run_folder_is_named_in_the_error() {
    let Some(disk) = SmallDisk::mount("ro-disk", "ro,size=100k") else {
        return;
    };
    let out = disk.0.join("run");
    for args in [
        &[
            "expert",
            "--task",
            "hopper",
            "--scale",
            "tiny",
            "--iterations",
            "3",
        ][..],
        &[
            "transfer", "--task", "hopper", "--reward", "true", "--iters", "2", "--quiet",
        ][..],
    ] {
        let out_s = out.to_str().expect("utf8");
        let (ok, _, err) = darl(&[args, &["--out", out_s]].concat());
        assert!(!ok);
        assert!(
            err.contains("Read-only file system") && err.contains(out.to_str().expect("utf8")),
            "{args:?}: {err}"
        );
        assert!(!err.contains("panicked"), "{err}");
    }
}

/// Whether a process of this pid is alive (`kill -0`).
fn alive(pid: u64) -> bool {
    common::signal(pid, "-0")
}

#[test]
fn ctrl_c_and_sigterm_stop_every_process_and_keep_the_checkpoints() {
    let tmp = TempDir::new("e2e-signal");
    let dir = tmp.path().to_path_buf();
    for (signal, why) in [("-INT", "Ctrl-C"), ("-TERM", "SIGTERM")] {
        let out = dir.join(format!("run{signal}"));
        let child = start(&topology_with(&dir, 400, 0, "checkpoint_every = 2\n"), &out);
        wait_for_rounds(&out, 5);
        let p = pids(&out);
        let roles: Vec<u64> = ["learner", "recorder"]
            .iter()
            .map(|r| p[r].as_u64().expect("pid"))
            .chain(
                p["actors"]
                    .as_array()
                    .expect("actors")
                    .iter()
                    .map(|a| a.as_u64().expect("pid")),
            )
            .collect();
        assert!(common::signal(child.id().into(), signal));
        let res = child.wait_with_output().expect("wait");
        assert!(!res.status.success(), "{signal}: the run claimed success");
        let err = String::from_utf8_lossy(&res.stderr);
        assert!(err.contains(&format!("interrupted ({why})")), "{err}");
        for pid in roles {
            assert!(!alive(pid), "{signal}: role process {pid} outlived the run");
        }
        let kept = std::fs::read_dir(out.join("checkpoints"))
            .expect("the checkpoints stay")
            .count();
        assert!(kept > 0, "{signal}: no checkpoint left");
    }
}
