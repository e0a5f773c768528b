//! What every end-to-end test binary shares: the `darl` binary, its JSON output, a
//! temporary folder removed on drop (also when the test fails), an isolated bus.
// Each test binary uses part of this module.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Command;

/// Runs `darl` with `args`: success, stdout, stderr.
pub fn darl(args: &[&str]) -> (bool, String, String) {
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

/// The last line of `stdout`, parsed as JSON (every `darl` command ends with one).
pub fn last_json(stdout: &str) -> serde_json::Value {
    let line = stdout.lines().last().expect("some output");
    serde_json::from_str(line).expect("last line is JSON")
}

pub fn metrics(out: &Path) -> Vec<serde_json::Value> {
    std::fs::read_to_string(out.join("metrics.jsonl"))
        .expect("metrics written")
        .lines()
        .map(|l| serde_json::from_str(l).expect("JSON line"))
        .collect()
}
/// Per-round training return, policy loss and the learner's episode sums: what must
/// not depend on anything but the seed.
pub fn fingerprint(m: &[serde_json::Value]) -> Vec<(Option<f64>, f64, String)> {
    m.iter()
        .map(|r| {
            (
                r["train_return"].as_f64(),
                r["ppo"]["policy_loss"].as_f64().expect("loss"),
                r["returns"].to_string(),
            )
        })
        .collect()
}
pub fn metrics_len(out: &Path) -> usize {
    std::fs::read_to_string(out.join("metrics.jsonl"))
        .map(|t| t.lines().count())
        .unwrap_or(0)
}

/// Waits until the run in `out` has written `n` rounds of metrics; fails after `limit`.
pub fn wait_for_rounds(out: &Path, n: usize, limit: std::time::Duration) {
    let t0 = std::time::Instant::now();
    while metrics_len(out) < n {
        assert!(t0.elapsed() < limit, "the run did not reach round {n}");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
}

/// Every round of `m` in order, each adding exactly `samples` env steps: no round
/// lost or doubled (after a restart, a link down, ...).
pub fn assert_rounds_whole(m: &[serde_json::Value], samples: u64) {
    for (i, r) in m.iter().enumerate() {
        assert_eq!(r["iteration"], i as u64 + 1, "rounds out of order");
        assert_eq!(
            r["env_steps"],
            (i as u64 + 1) * samples,
            "round {} lost or doubled samples",
            i + 1
        );
    }
}

/// `kill <sig> <pid>` (`sig` as `-9`, `-INT`, `-0`): whether it was delivered.
pub fn signal(pid: u64, sig: &str) -> bool {
    Command::new("kill")
        .args([sig, &pid.to_string()])
        .stderr(std::process::Stdio::null())
        .status()
        .expect("kill runs")
        .success()
}

/// A fresh folder `<tmp>/darl-<pid>-<name>`, removed when dropped.
pub struct TempDir(PathBuf);

impl TempDir {
    /// Creates it (removing a stale one of the same name first).
    pub fn new(name: &str) -> Self {
        let p = std::env::temp_dir().join(format!("darl-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&p);
        std::fs::create_dir_all(&p).expect("temporary folder");
        Self(p)
    }

    /// Its path.
    pub fn path(&self) -> &Path {
        &self.0
    }

    /// A path inside it.
    pub fn join(&self, p: impl AsRef<Path>) -> PathBuf {
        self.0.join(p)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// An isolated bus for processes a test starts by hand: a service-name prefix and
/// a root folder of its own, removed on drop.
pub struct Bus {
    /// Prefix of every service name.
    pub prefix: String,
    /// Folder of its config and shared-memory bookkeeping.
    pub root: TempDir,
}

impl Bus {
    /// A bus named after the test.
    pub fn new(name: &str) -> Self {
        Self {
            prefix: format!("t{}{name}", std::process::id()),
            root: TempDir::new(&format!("bus-{name}")),
        }
    }

    /// `(prefix, iceoryx2 root)` as the clients take it.
    pub fn iso(&self) -> Option<(String, PathBuf)> {
        Some((self.prefix.clone(), self.root.join("iox")))
    }
}

/// The Python package's folder.
pub const PY_PACKAGE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../reward-server/python");

/// A venv with the Python package installed as a user would, `pip install
/// "reward-server/python[test,remote]"` (made once, reinstalled when the package's
/// files change; one venv for every test binary). Panics with the reason when
/// python3, venv or pip fail.
pub fn python_venv() -> PathBuf {
    // The tests of this binary run in parallel: one of them builds the venv.
    static VENV: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    VENV.get_or_init(build_python_venv).clone()
}

fn build_python_venv() -> PathBuf {
    let dir = option_env!("CARGO_TARGET_TMPDIR")
        .map(PathBuf::from)
        .unwrap_or_else(std::env::temp_dir)
        .join("darl-py-venv");
    // The stamp: every file of the package (pyproject.toml, src/), so an edit reinstalls.
    let mut want = String::new();
    let mut files = vec![PathBuf::from(PY_PACKAGE).join("pyproject.toml")];
    let mut stack = vec![PathBuf::from(PY_PACKAGE).join("src")];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap_or_else(|e| panic!("{}: {e}", d.display())) {
            let p = e.expect("entry").path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "py" || x == "typed") {
                files.push(p);
            }
        }
    }
    files.sort();
    for f in &files {
        want += &format!("{}\n", f.display());
        want += &std::fs::read_to_string(f).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
    }
    let python = dir.join("bin").join("python");
    let stamp = dir.join("darl-package.stamp");
    if python.exists() && std::fs::read_to_string(&stamp).is_ok_and(|s| s == want) {
        return python;
    }
    if !python.exists() {
        let _ = std::fs::remove_dir_all(&dir);
        let out = Command::new("python3")
            .args(["-m", "venv"])
            .arg(&dir)
            .output()
            .unwrap_or_else(|e| {
                panic!("the Python package tests need python3 on PATH (with venv): {e}")
            });
        assert!(
            out.status.success(),
            "python3 -m venv {} failed (on Debian: apt-get install python3-venv):\n{}",
            dir.display(),
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let pip = |args: &[&str]| {
        let out = Command::new(&python)
            .args(["-m", "pip", "install", "--disable-pip-version-check", "-q"])
            .args(args)
            .output()
            .unwrap_or_else(|e| panic!("running {}: {e}", python.display()));
        assert!(
            out.status.success(),
            "pip install {args:?} failed (needs PyPI):\n{}\n{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
    };
    // The package itself afresh (its version does not change with its files), then
    // its dependencies and the test extra.
    pip(&["--force-reinstall", "--no-deps", PY_PACKAGE]);
    pip(&[&format!("{PY_PACKAGE}[test,remote]")]);
    std::fs::write(&stamp, want).expect("venv stamp");
    python
}
