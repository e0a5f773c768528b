//! A run across hosts: which bridge this host starts, with which endpoints and
//! secret, and the binary that runs it.
//!
//! Every host runs `darl run <topology> --host <name>` on the same topology file.
//! The learner's host listens on its endpoint and keeps the run folder, the
//! recording and the end of the run; every other host listens on its own endpoint
//! and connects to the learner's. Between them only the bridges talk (zenoh,
//! user/password authenticated); on each host the roles use iceoryx2 as always.

use super::Topology;
use super::bus_dir::BusDir;
use anyhow::{Context, Result};
use darl_bridge::BridgeArgs;
use std::path::{Path, PathBuf};

/// The environment variable naming the credentials file when the topology does not.
pub const CREDENTIALS_ENV: &str = "DARL_CLUSTER_CREDENTIALS";
/// The environment variable naming the `darl-bridge` binary (default: next to `darl`).
pub const BRIDGE_ENV: &str = "DARL_BRIDGE";

/// The run's credentials file: the topology's `credentials`, else `$DARL_CLUSTER_CREDENTIALS`.
pub fn credentials(topo: &Topology) -> Result<PathBuf> {
    if let Some(p) = &topo.credentials {
        return Ok(p.clone());
    }
    std::env::var_os(CREDENTIALS_ENV)
        .map(PathBuf::from)
        .with_context(|| {
            format!(
                "a run across hosts needs a shared secret: `credentials = \"<file>\"` in the \
                 topology or {CREDENTIALS_ENV}=<file>, the file holding one line user:password \
                 (mode 0600, the same on every host)"
            )
        })
}

/// The `darl-bridge` binary: `$DARL_BRIDGE`, else next to this `darl`.
pub fn bridge_binary() -> Result<PathBuf> {
    if let Some(p) = std::env::var_os(BRIDGE_ENV) {
        return Ok(PathBuf::from(p));
    }
    let exe = super::binary_path()?;
    let p = exe.with_file_name("darl-bridge");
    anyhow::ensure!(
        p.exists(),
        "a run across hosts needs darl-bridge next to {} (build it: `cargo build --release -p darl-bridge`, \
         or point {BRIDGE_ENV} at it)",
        exe.display()
    );
    Ok(p)
}

/// The arguments of `host`'s bridge for `topo` on `bus`.
pub fn bridge_args(topo: &Topology, host: &str, bus: &BusDir, ready: &Path) -> Result<BridgeArgs> {
    let me = topo.host(host)?;
    let placement = topo
        .placement
        .as_ref()
        .context("the topology has no placement")?;
    let learner = topo.host(&placement.learner)?;
    let home = host == placement.learner;
    // The key names the run, not where each machine keeps its secret.
    let keyed = Topology {
        credentials: None,
        ..topo.clone()
    };
    let text = toml::to_string(&keyed).context("writing the topology for its run key")?;
    Ok(BridgeArgs {
        prefix: bus.prefix.clone(),
        root: bus.root.clone(),
        run_key: darl_bridge::run_key(&text),
        host: host.to_string(),
        home,
        listen: Some(me.endpoint.clone()),
        connect: if home {
            Vec::new()
        } else {
            vec![learner.endpoint.clone()]
        },
        credentials: {
            let c = credentials(topo)?;
            // Refused here, with the reason, rather than in the bridge's log.
            darl_bridge::Credentials::load(&c)?;
            c
        },
        ready_file: Some(ready.to_path_buf()),
        peer_timeout_s: 300.0,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::launch::topology::{ActorGroup, Host, Placement};
    use darl_sim::{Robot, Task};

    fn three_hosts() -> Topology {
        let mut t = Topology::new(Task::new(Robot::Hopper), 3, 2, 10, 4);
        t.hosts = ["a", "b", "c"]
            .iter()
            .enumerate()
            .map(|(i, n)| Host {
                name: n.to_string(),
                endpoint: format!("tcp/198.18.0.{}:7447", i + 1),
            })
            .collect();
        t.placement = Some(Placement {
            learner: "a".into(),
            actors: vec![
                ActorGroup {
                    host: "b".into(),
                    count: 2,
                },
                ActorGroup {
                    host: "c".into(),
                    count: 1,
                },
            ],
        });
        t.credentials = Some(secret());
        t
    }

    /// A credentials file for the tests (mode 0600), one per call: tests run
    /// in parallel threads of one process, and a shared file being rewritten
    /// by one test read empty in another (a CI failure).
    fn secret() -> PathBuf {
        static NEXT: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
        let n = NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let p =
            std::env::temp_dir().join(format!("darl-cluster-secret-{}-{n}", std::process::id()));
        std::fs::write(&p, "darl:test\n").expect("secret");
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o600)).expect("chmod");
        }
        p
    }

    #[test]
    fn each_host_gets_its_actors_and_its_bridge_its_endpoints() {
        let t = three_hosts();
        t.validate().expect("valid");
        assert_eq!(t.actors_on(Some("b")), vec![0, 1]);
        assert_eq!(t.actors_on(Some("c")), vec![2]);
        assert!(t.actors_on(Some("a")).is_empty());
        let bus = BusDir::new();
        let a = bridge_args(&t, "a", &bus, Path::new("r")).expect("a");
        assert!(a.home && a.connect.is_empty());
        assert_eq!(a.listen.as_deref(), Some("tcp/198.18.0.1:7447"));
        let c = bridge_args(&t, "c", &bus, Path::new("r")).expect("c");
        assert!(!c.home);
        assert_eq!(c.connect, vec!["tcp/198.18.0.1:7447".to_string()]);
        assert_eq!(a.run_key, c.run_key, "every host derives the same run key");
        let mut elsewhere = t.clone();
        let original = secret();
        let moved = original.with_extension("elsewhere");
        std::fs::copy(&original, &moved).expect("copy");
        elsewhere.credentials = Some(moved);
        let k = bridge_args(&elsewhere, "b", &bus, Path::new("r")).expect("b");
        assert_eq!(
            k.run_key, a.run_key,
            "the secret's path is not part of the key"
        );
        let mut other = t.clone();
        other.seed = 9;
        let k = bridge_args(&other, "b", &bus, Path::new("r")).expect("b");
        assert_ne!(k.run_key, a.run_key, "another run, another key");
        let mut open = t.clone();
        let exposed = secret().with_extension("exposed");
        std::fs::write(&exposed, "darl:test\n").expect("write");
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            std::fs::set_permissions(&exposed, std::fs::Permissions::from_mode(0o644))
                .expect("chmod");
            open.credentials = Some(exposed);
            let e = bridge_args(&open, "b", &bus, Path::new("r")).expect_err("0644");
            assert!(e.to_string().contains("chmod 600"), "{e}");
        }
        let text = toml::to_string(&t).expect("toml");
        let back: Topology = toml::from_str(&text).expect("reads back");
        assert_eq!(back.placement, t.placement);
        // One host's topology writes nothing of hosts.
        let one = Topology::new(Task::new(Robot::Hopper), 3, 2, 10, 4);
        assert!(!toml::to_string(&one).expect("toml").contains("hosts"));
        assert_eq!(one.actors_on(None), vec![0, 1, 2]);
    }

    #[test]
    fn a_placement_that_does_not_add_up_is_refused_with_the_reason() {
        let mut t = three_hosts();
        t.actors = 4;
        let e = t.validate().expect_err("3 placed, 4 wanted").to_string();
        assert!(e.contains("hold 3 actors"), "{e}");
        let mut t = three_hosts();
        t.placement.as_mut().expect("p").learner = "d".into();
        let e = t.validate().expect_err("unknown host").to_string();
        assert!(e.contains("'d'") && e.contains("a, b, c"), "{e}");
        let mut t = three_hosts();
        t.hosts[1].endpoint = "udp/198.18.0.2:7447".into();
        let e = t.validate().expect_err("udp").to_string();
        assert!(e.contains("tcp/"), "{e}");
        let mut t = three_hosts();
        t.placement = None;
        let e = t.validate().expect_err("no placement").to_string();
        assert!(e.contains("[placement]"), "{e}");
        let mut t = three_hosts();
        t.hosts[2].name = "a".into();
        assert!(t.validate().is_err(), "a name twice");
    }
}
