//! Records the commit the binary is built from (`DARL_COMMIT`; `unknown` outside a
//! git checkout), so that every result file can name the code that made it. A build
//! from a tree whose code differs from that commit (uncommitted changes in a crate,
//! the vendored dependencies or the lock file) is named `<commit>-dirty`: its results
//! cannot be traced to a commit, so experiments should not run from it.

use std::process::Command;

/// What decides the binary: the workspace's crates, the patched dependencies, the lock
/// file (results/, runs/ and docs are written by experiments and never build into it).
const CODE: &[&str] = &[
    "protocol",
    "sim",
    "nn",
    "reward",
    "actor",
    "learner",
    "recorder",
    "reward-server",
    "bridge",
    "deploy",
    "vendor",
    "Cargo.toml",
    "Cargo.lock",
];

fn git(args: &[&str]) -> Option<String> {
    let out = Command::new("git").args(args).output().ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

fn main() {
    let Some(top) = git(&["rev-parse", "--show-toplevel"]) else {
        println!("cargo:rustc-env=DARL_COMMIT=unknown");
        return;
    };
    let commit = git(&["rev-parse", "--short", "HEAD"]).unwrap_or_else(|| "unknown".into());
    // Tracked files changed against HEAD, or new files not ignored, under CODE.
    let paths: Vec<String> = CODE.iter().map(|p| format!("{top}/{p}")).collect();
    let mut status = vec!["status", "--porcelain", "--"];
    status.extend(paths.iter().map(String::as_str));
    let dirty = git(&status).is_some_and(|s| !s.is_empty());
    let name = if dirty {
        format!("{commit}-dirty")
    } else {
        commit
    };
    println!("cargo:rustc-env=DARL_COMMIT={name}");
    // Rebuild when HEAD moves (HEAD itself, the branch it names, packed refs) and when
    // the code changes, so that the name stays true.
    if let Some(dir) = git(&["rev-parse", "--absolute-git-dir"]) {
        println!("cargo:rerun-if-changed={dir}/HEAD");
        println!("cargo:rerun-if-changed={dir}/packed-refs");
        if let Some(r) = git(&["symbolic-ref", "-q", "HEAD"]) {
            println!("cargo:rerun-if-changed={dir}/{r}");
        }
    }
    for p in &paths {
        println!("cargo:rerun-if-changed={p}");
    }
}
