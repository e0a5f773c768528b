//! Several "hosts" on one machine, for tests and benchmarks of runs across hosts:
//! network namespaces joined to a hub by veth pairs, each role started inside
//! one under `unshare -m` with its own tmpfs /dev/shm and /tmp, so that iceoryx2
//! and zenoh cannot meet through shared memory and every byte crosses a link.
//!
//! The hub is the first host; link `k` (to host `k`) is 198.18.k.0/24 with the hub
//! at .1 and the host at .2 (the benchmarking range 198.18.0.0/15). The hub's
//! endpoint is its address on link 1, reachable from every host by a route. Needs
//! root, `ip` and `unshare`; everything is removed on drop, also after a failure.
//! Binaries and folders the roles use must not be under /tmp, which each host
//! replaces.

use anyhow::{Result, bail};
use std::ffi::OsStr;
use std::process::{Command, Stdio};

/// Namespaces of one test or bench, removed on drop.
pub struct Namespaces {
    tag: String,
    hosts: Vec<String>,
}

impl Namespaces {
    /// Whether this machine can make them (root, `ip`, `unshare`), or why not.
    pub fn available() -> Result<(), String> {
        let root = Command::new("id")
            .arg("-u")
            .output()
            .is_ok_and(|o| String::from_utf8_lossy(&o.stdout).trim() == "0");
        let have = |tool: &str| {
            Command::new(tool)
                .arg("--version")
                .stdout(Stdio::null())
                .stderr(Stdio::null())
                .status()
                .is_ok()
        };
        if root && have("ip") && have("unshare") {
            Ok(())
        } else {
            Err("needs root, `ip` and `unshare`".into())
        }
    }

    /// `hosts[0]` as the hub and a link from it to each other host. `tag` (at most
    /// 8 ASCII letters or digits) keeps concurrent users apart: interface names are
    /// `<tag><hub><host>`, at most 15 bytes.
    pub fn star(tag: &str, hosts: &[&str]) -> Result<Self> {
        if let Err(why) = Self::available() {
            bail!("network namespaces: {why}");
        }
        anyhow::ensure!(
            (2..=9).contains(&hosts.len())
                && tag.len() <= 8
                && tag.bytes().all(|b| b.is_ascii_alphanumeric())
                && hosts.iter().all(|h| h.len() == 1),
            "2-9 hosts of one letter each and a tag of at most 8 letters or digits"
        );
        let n = Self {
            tag: tag.to_string(),
            hosts: hosts.iter().map(|h| h.to_string()).collect(),
        };
        let t = tag;
        let hub = hosts[0];
        let mut cmds = Vec::new();
        for h in hosts {
            cmds.push(format!("netns add {t}{h}"));
            cmds.push(format!("-n {t}{h} link set lo up"));
        }
        for (k, h) in hosts.iter().enumerate().skip(1) {
            let (a, b) = (format!("{t}{hub}{h}"), format!("{t}{h}{hub}"));
            cmds.extend([
                format!("link add {a} type veth peer name {b}"),
                format!("link set {a} netns {t}{hub}"),
                format!("link set {b} netns {t}{h}"),
                format!("-n {t}{hub} addr add 198.18.{k}.1/24 dev {a}"),
                format!("-n {t}{h} addr add 198.18.{k}.2/24 dev {b}"),
                format!("-n {t}{hub} link set {a} up"),
                format!("-n {t}{h} link set {b} up"),
            ]);
            if k > 1 {
                // The hub's endpoint is its address on link 1.
                cmds.push(format!("-n {t}{h} route add 198.18.1.1/32 dev {b}"));
            }
        }
        for c in &cmds {
            if !ip(c) {
                bail!("`ip {c}` failed");
            }
        }
        Ok(n)
    }

    /// The namespace of `host`.
    pub fn ns(&self, host: &str) -> String {
        format!("{}{host}", self.tag)
    }

    /// The hub's endpoint address.
    pub fn hub_address(&self) -> &'static str {
        "198.18.1.1"
    }

    /// Host `host`'s address on its link (the hub's: [`Self::hub_address`]).
    pub fn address(&self, host: &str) -> String {
        match self.hosts.iter().position(|h| h == host) {
            Some(0) | None => self.hub_address().into(),
            Some(k) => format!("198.18.{k}.2"),
        }
    }

    /// `program args` inside `host`'s namespace with a private /dev/shm and /tmp.
    pub fn command(&self, host: &str, program: &OsStr, args: &[&OsStr]) -> Command {
        let mut c = self.shell(host, "exec \"$0\" \"$@\"");
        c.arg(program).args(args);
        c
    }

    /// `sh -c <script>` inside `host`'s namespace with a private /dev/shm and /tmp
    /// (every process the script starts shares them). Arguments added to the
    /// command are the script's `$0`, `$1`, ...
    pub fn shell(&self, host: &str, script: &str) -> Command {
        let mut c = Command::new("ip");
        c.args([
            "netns",
            "exec",
            &self.ns(host),
            "unshare",
            "-m",
            "--propagation",
            "private",
            "sh",
            "-c",
        ])
        .arg(format!(
            "mount -t tmpfs none /dev/shm && mount -t tmpfs none /tmp && {script}"
        ));
        c
    }

    /// `program args` inside `host`'s network namespace only (the machine's mounts).
    pub fn command_net(&self, host: &str, program: &OsStr) -> Command {
        let mut c = Command::new("ip");
        c.args(["netns", "exec", &self.ns(host)]).arg(program);
        c
    }

    fn link_of(&self, host: &str) -> Result<String> {
        anyhow::ensure!(
            self.hosts.iter().skip(1).any(|h| h == host),
            "'{host}' is not a host behind the hub"
        );
        Ok(format!("{}{host}{}", self.tag, self.hosts[0]))
    }

    /// Takes `host`'s side of its link down or up.
    pub fn set_link(&self, host: &str, up: bool) -> Result<()> {
        let dev = self.link_of(host)?;
        let state = if up { "up" } else { "down" };
        anyhow::ensure!(
            ip(&format!("-n {} link set {dev} {state}", self.ns(host))),
            "could not set {dev} {state}"
        );
        Ok(())
    }

    /// Limits both ends of `host`'s link to `rate` (tc's syntax, e.g. `1gbit`) with
    /// a token bucket.
    pub fn limit(&self, host: &str, rate: &str) -> Result<()> {
        let dev = self.link_of(host)?;
        let hub_dev = format!("{}{}{host}", self.tag, self.hosts[0]);
        for (ns, d) in [(self.ns(host), dev), (self.ns(&self.hosts[0]), hub_dev)] {
            let ok = Command::new("tc")
                .args([
                    "-n", &ns, "qdisc", "add", "dev", &d, "root", "tbf", "rate", rate, "burst",
                    "1mbit", "latency", "50ms",
                ])
                .stderr(Stdio::null())
                .status()
                .is_ok_and(|s| s.success());
            anyhow::ensure!(ok, "tc could not limit {d} in {ns} to {rate}");
        }
        Ok(())
    }
}

impl Drop for Namespaces {
    fn drop(&mut self) {
        for h in &self.hosts {
            let ns = self.ns(h);
            if let Ok(o) = Command::new("ip").args(["netns", "pids", &ns]).output() {
                for pid in String::from_utf8_lossy(&o.stdout).split_whitespace() {
                    let _ = Command::new("kill").args(["-9", pid]).status();
                }
            }
            // Deleting a namespace deletes the veth ends in it, and so both ends.
            ip(&format!("netns del {ns}"));
        }
    }
}

fn ip(args: &str) -> bool {
    Command::new("ip")
        .args(args.split_whitespace())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}
