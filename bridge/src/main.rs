//! `darl-bridge`: one host's bridge of a run (normally started by `darl run --host`).

use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    darl_protocol::logging::init();
    let args = darl_bridge::BridgeArgs::parse();
    let span = tracing::info_span!("bridge", host = %args.host);
    let _guard = span.enter();
    match darl_bridge::gateway::run(&args) {
        Ok(report) => match darl_protocol::print_line(darl_bridge::gateway::report_json(&report)) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => darl_protocol::failure("darl-bridge", &e),
        },
        Err(e) => darl_protocol::failure("darl-bridge", &e),
    }
}
