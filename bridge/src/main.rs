//! `darl-bridge`: one host's bridge of a run (normally started by `darl run --host`).

use clap::Parser;
use std::io::Write as _;
use std::process::ExitCode;

fn main() -> ExitCode {
    tracing_subscriber::fmt()
        .with_env_filter(tracing_subscriber::EnvFilter::from_default_env())
        .with_writer(std::io::stderr)
        .init();
    darl_protocol::logging::route_iceoryx2_logs_to_tracing();
    let args = darl_bridge::BridgeArgs::parse();
    let span = tracing::info_span!("bridge", host = %args.host);
    let _guard = span.enter();
    match darl_bridge::gateway::run(&args) {
        Ok(report) => {
            let _ = writeln!(
                std::io::stdout(),
                "{}",
                darl_bridge::gateway::report_json(&report)
            );
            ExitCode::SUCCESS
        }
        Err(e) => {
            let _ = writeln!(
                std::io::stderr(),
                "darl-bridge: error: {}",
                darl_protocol::error_text(&e)
            );
            ExitCode::FAILURE
        }
    }
}
