//! Records the commit the binary is built from (`DARL_COMMIT`; `unknown` outside a
//! git checkout), so that every result file can name the code that made it. A build
//! from a tree whose code differs from that commit (uncommitted changes in a crate,
//! the vendored dependencies or the lock file) is named `<commit>-dirty`: its results
//! cannot be traced to a commit, so experiments should not run from it.

use std::process::Command;

/// What decides the binary besides the workspace's crates (read from its Cargo.toml):
/// the patched dependencies and the manifests (results/, runs/ and docs are written by
/// experiments and never build into it).
const CODE: &[&str] = &["vendor", "Cargo.toml", "Cargo.lock"];

/// The `members` of the workspace manifest `text`: the quoted names of the array on the
/// line that starts with `members = [` (not `default-members`).
fn members(text: &str) -> Vec<String> {
    let key = "members = [";
    let Some((start, _)) = text
        .match_indices(key)
        .find(|(i, _)| *i == 0 || text.as_bytes()[i - 1] == b'\n')
    else {
        return Vec::new();
    };
    let rest = &text[start + key.len()..];
    let list = &rest[..rest.find(']').unwrap_or(rest.len())];
    list.split('"')
        .skip(1)
        .step_by(2)
        .map(str::to_string)
        .collect()
}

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
    // Tracked files changed against HEAD, or new files not ignored, under the crates and CODE.
    let manifest = std::fs::read_to_string(format!("{top}/Cargo.toml")).unwrap_or_default();
    let crates = members(&manifest);
    if crates.is_empty() {
        println!(
            "cargo:warning=no workspace members found in {top}/Cargo.toml: \
             uncommitted changes in the crates will not mark the build dirty"
        );
    }
    let paths: Vec<String> = crates
        .iter()
        .map(String::as_str)
        .chain(CODE.iter().copied())
        .map(|p| format!("{top}/{p}"))
        .collect();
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
