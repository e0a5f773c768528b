//! `darl-reward-gateway`: a reward server for other hosts (`serve`, next to a
//! `darl serve` on the same machine), and a query from anywhere (`query`).

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use darl_bridge::Credentials;
use darl_bridge::reward::{self, RemoteRewardClient};
use darl_bridge::session::Endpoints;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

#[derive(Parser)]
#[command(
    name = "darl-reward-gateway",
    about = "A DARL reward server's service to other hosts, over zenoh"
)]
struct Args {
    #[command(subcommand)]
    command: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Answer zenoh queries with the local reward service (until Ctrl-C).
    Serve {
        /// The local reward service.
        #[arg(long, default_value = "darl/reward")]
        service: String,
        /// Bus prefix of the local service (with --root; without both: iceoryx2's default bus).
        #[arg(long, requires = "root")]
        prefix: Option<String>,
        /// Bus root folder of the local service.
        #[arg(long, requires = "prefix")]
        root: Option<PathBuf>,
        /// The zenoh endpoint to listen on (`tcp/<address>:<port>`).
        #[arg(long)]
        listen: String,
        /// A file holding `user:password` (mode 0600).
        #[arg(long)]
        credentials: PathBuf,
        /// Touch this file once listening.
        #[arg(long)]
        ready_file: Option<PathBuf>,
    },
    /// Query rewards of seeded random pairs (a check or a probe); prints JSON with
    /// the pairs and their rewards.
    Query {
        /// The reward service.
        #[arg(long, default_value = "darl/reward")]
        service: String,
        /// The gateway's endpoint; without it, the local service over iceoryx2.
        #[arg(long)]
        connect: Option<String>,
        /// A file holding `user:password` (with --connect).
        #[arg(long, requires = "connect")]
        credentials: Option<PathBuf>,
        /// Observation width.
        #[arg(long)]
        obs_dim: usize,
        /// Action width.
        #[arg(long)]
        act_dim: usize,
        /// Pairs.
        #[arg(long, default_value_t = 64)]
        count: usize,
        /// Seed of the pairs.
        #[arg(long, default_value_t = 0)]
        seed: u64,
    },
}

fn main() -> ExitCode {
    darl_protocol::logging::init();
    match run(Args::parse().command) {
        Ok(line) => match darl_protocol::print_line(line) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => darl_protocol::failure("darl-reward-gateway", &e),
        },
        Err(e) => darl_protocol::failure("darl-reward-gateway", &*e),
    }
}

fn run(cmd: Cmd) -> Result<String> {
    match cmd {
        Cmd::Serve {
            service,
            prefix,
            root,
            listen,
            credentials,
            ready_file,
        } => {
            let cred = Credentials::load(&credentials)?;
            let dict =
                std::env::temp_dir().join(format!("darl-reward-gateway-{}", std::process::id()));
            let endpoints = Endpoints {
                listen: Some(listen),
                connect: vec![],
            };
            let answered = reward::serve(
                &service,
                prefix.zip(root),
                &endpoints,
                &cred,
                &dict,
                ready_file.as_deref(),
            );
            let _ = std::fs::remove_file(&dict);
            Ok(serde_json::json!({ "service": service, "answered": answered? }).to_string())
        }
        Cmd::Query {
            service,
            connect,
            credentials,
            obs_dim,
            act_dim,
            count,
            seed,
        } => {
            // A test query: a few million floats at most, never an allocation that fails.
            anyhow::ensure!(
                count
                    .checked_mul(obs_dim.saturating_add(act_dim))
                    .is_some_and(|n| n <= 1 << 26),
                "--count {count} pairs of {obs_dim} + {act_dim} floats: more than a query may hold"
            );
            let (obs, act) = pairs(obs_dim, act_dim, count, seed);
            let mut out = Vec::new();
            let (members, hash) = match connect {
                Some(endpoint) => {
                    let path = credentials.context("--connect needs --credentials")?;
                    let cred = Credentials::load(&path)?;
                    let dict = std::env::temp_dir()
                        .join(format!("darl-reward-query-{}", std::process::id()));
                    let mut c = RemoteRewardClient::connect(
                        &endpoint,
                        &cred,
                        &dict,
                        &service,
                        Duration::from_secs(10),
                    )?;
                    let r = c.rewards(&obs, &act, obs_dim, act_dim, &mut out);
                    let _ = std::fs::remove_file(&dict);
                    let r = r?;
                    (r.members, r.ensemble_hash)
                }
                None => {
                    let mut c = darl_reward_server::RewardClient::connect(
                        &service,
                        None,
                        Duration::from_secs(10),
                    )?;
                    let r = c.rewards(&obs, &act, obs_dim, act_dim, &mut out)?;
                    (r.members, r.ensemble_hash)
                }
            };
            Ok(serde_json::json!({
                "service": service,
                "members": members,
                "ensemble_hash": format!("{hash:016x}"),
                "rewards": out,
                "obs": obs,
                "act": act,
            })
            .to_string())
        }
    }
}

/// `count` pairs of values in [-1, 1), from a SplitMix64 stream of `seed`.
fn pairs(od: usize, ad: usize, count: usize, seed: u64) -> (Vec<f32>, Vec<f32>) {
    let mut s = seed;
    let mut next = move || {
        s = s.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = s;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^= z >> 31;
        ((z >> 40) as f32 / (1u64 << 24) as f32) * 2.0 - 1.0
    };
    let obs = (0..count * od).map(|_| next()).collect();
    let act = (0..count * ad).map(|_| next()).collect();
    (obs, act)
}
