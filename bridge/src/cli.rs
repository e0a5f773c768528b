//! The bridge's command line, shared by `darl-bridge` and the launcher that starts
//! it (`darl run --host`).

use clap::Parser;
use darl_protocol::Argv;
use std::path::PathBuf;

/// Arguments of one host's bridge.
#[derive(Debug, Clone, PartialEq, Parser)]
#[command(
    name = "darl-bridge",
    about = "DARL-rs bridge: one run's bus between hosts, over zenoh"
)]
pub struct BridgeArgs {
    /// Bus prefix of the run on this host.
    #[arg(long)]
    pub prefix: String,
    /// Bus root folder of the run on this host.
    #[arg(long)]
    pub root: PathBuf,
    /// The run's key on zenoh (every host of one run uses the same; see `keys`).
    #[arg(long)]
    pub run_key: String,
    /// This host's name in the topology.
    #[arg(long)]
    pub host: String,
    /// This is the learner's host: it sends policies and control commands and
    /// receives trajectories and heartbeats (the other hosts do the reverse).
    #[arg(long)]
    pub home: bool,
    /// The zenoh endpoint to listen on (`tcp/198.18.0.1:7447`); nothing else listens.
    #[arg(long)]
    pub listen: Option<String>,
    /// zenoh endpoints to connect to (repeatable).
    #[arg(long)]
    pub connect: Vec<String>,
    /// A file holding `user:password` (the same on every host of the run).
    #[arg(long)]
    pub credentials: PathBuf,
    /// Touch this file when every port is open (for launchers).
    #[arg(long)]
    pub ready_file: Option<PathBuf>,
    /// A non-home bridge ends with an error when the learner's host has been silent
    /// this long (seconds; it resends its newest policy every second).
    #[arg(long, default_value_t = 300.0, value_parser = darl_protocol::argv::seconds)]
    pub peer_timeout_s: f64,
}

impl BridgeArgs {
    /// The command line that parses back to these arguments (for launchers).
    pub fn argv(&self) -> Argv {
        let mut v = Argv::default();
        v.flag("prefix", &self.prefix)
            .path("root", &self.root)
            .flag("run-key", &self.run_key)
            .flag("host", &self.host)
            .switch("home", self.home)
            .opt("listen", self.listen.as_ref());
        for c in &self.connect {
            v.flag("connect", c);
        }
        v.path("credentials", &self.credentials)
            .opt_path("ready-file", self.ready_file.as_deref())
            .flag("peer-timeout-s", self.peer_timeout_s);
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn argv_parses_back_to_the_same_arguments() {
        let a = BridgeArgs {
            prefix: "darl-abc".into(),
            root: "/tmp/darl-abc".into(),
            run_key: "darl/run/0123abcd".into(),
            host: "b".into(),
            home: false,
            listen: Some("tcp/198.18.0.2:7447".into()),
            connect: vec!["tcp/198.18.0.1:7447".into(), "tcp/198.18.0.3:7447".into()],
            credentials: "/etc/darl/secret".into(),
            ready_file: Some("/tmp/r".into()),
            peer_timeout_s: 12.5,
        };
        let back = BridgeArgs::try_parse_from(
            std::iter::once("darl-bridge".into()).chain(a.argv().into_vec()),
        )
        .expect("parses");
        assert_eq!(back, a);
        let home = BridgeArgs {
            home: true,
            listen: None,
            connect: vec![],
            ready_file: None,
            ..a
        };
        let back = BridgeArgs::try_parse_from(
            std::iter::once("darl-bridge".into()).chain(home.argv().into_vec()),
        )
        .expect("parses");
        assert_eq!(back, home);
    }
}
