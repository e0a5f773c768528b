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
