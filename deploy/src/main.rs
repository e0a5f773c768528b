//! `darl`: the DARL-rs command line. Each subcommand's arguments and work live in
//! `darl_deploy::cli`; the role subcommands are the role crates' own command lines.

// The doc comments below are clap's help text, where `<task>` and `<out>` are
// placeholders for the user, not HTML.
#![allow(rustdoc::invalid_html_tags)]

use clap::{Parser, Subcommand};
use darl_deploy::cli::*;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "darl",
    version = concat!(env!("CARGO_PKG_VERSION"), " (", env!("DARL_COMMIT"), ")"),
    about = "Transferable reward learning (DARL) on rapier robots"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// The main job on defaults, at tiny scale: the 20-env gravity transfer task, then
    /// learn a DARL reward from the shipped demonstrations, serve it, train a fresh
    /// policy on it and on the true reward; a summary and the files to open.
    Demo(demo::DemoArgs),
    /// Run episodes of a policy (zero, random or a policy file); the last line is a JSON summary.
    Rollout(rollout::RolloutArgs),
    /// Train an expert with PPO on the true reward: learner, actors and recorder as
    /// processes (or in one process with --in-process).
    Expert(expert::ExpertArgs),
    /// Evaluate a policy file with its deterministic actions; last line is JSON.
    EvalPolicy(eval_policy::EvalPolicyArgs),
    /// Record deterministic expert episodes into a demo file.
    Demos(demos::DemosArgs),
    /// Run a topology (learner + actors as OS processes) from a TOML file.
    Run(run::RunArgs),
    /// Learn a reward from the shipped expert demonstrations with DARL or a comparison
    /// method, through recorder + learner + actors; writes <out>/reward.ensemble.
    Learn(learn::LearnArgs),
    /// The paper's policy-dependency observation (Section 6.2): precision and derived
    /// reward of every saved GAIL discriminator and of DARL's growing ensemble on the
    /// data of every iteration of a true-reward PPO run; heat maps and JSON.
    PolicyDependency(policy_dependency::PolicyDependencyArgs),
    /// Train a fresh PPO policy from scratch in a 20-env transfer task on a learned
    /// reward (served by a reward server) or on the true reward; logs J^r and J^r_hat
    /// and prints the reward consistency (Eq. 12) and the final true return as JSON.
    Transfer(transfer::TransferArgs),
    /// How PPO's updates went over learning runs (return, episode length, entropy,
    /// approx-KL, clip fraction, explained variance per window of rounds), from their
    /// metrics.jsonl; JSON and PNG in --out.
    PpoHealth(ppo_health::PpoHealthArgs),
    /// Learn + transfer for every method and seed, plus the oracle and the transferred
    /// policy; summary.json, summary.md, curves and per-run JSON in --out. Resumes.
    Compare(compare::CompareArgs),
    /// Many comparisons from one TOML file, seed by seed: what is missing (plan),
    /// making it (run), and the reports of the paper's Table 1 and Fig. 3 (report).
    #[command(subcommand)]
    Campaign(campaign::CampaignCommand),
    /// The paper's Fig. 4: derived return vs gravity for episodes of one true return,
    /// DARL with the MI loss against DARL with eta = 0; JSON and PNG in --out.
    DynamicsCheck(dynamics_check::DynamicsCheckArgs),
    /// Inspect reward ensemble files.
    #[command(subcommand)]
    Ensemble(ensemble::EnsembleCommand),
    /// Serve a frozen reward ensemble to any agent over iceoryx2 (same as
    /// `darl-reward-server`); prints its stats as JSON when it exits.
    Serve(darl_reward_server::cli::ServeArgs),
    /// Check a recorded run.mcap (CRCs, counts, policy versions, chunk references);
    /// the last line is a JSON report, the exit code 1 on a violation.
    Audit(darl_recorder::cli::AuditArgs),
    /// Run the recorder process (what `darl run` starts; same as `darl-recorder`).
    #[command(hide = true, name = "recorder")]
    Recorder(darl_recorder::cli::RecorderArgs),
    /// Run one actor process (what `darl run` starts; same as `darl-actor`).
    #[command(hide = true, name = "actor")]
    Actor(darl_actor::cli::ActorArgs),
    /// Run the learner process (what `darl run` starts; same as `darl-learner`).
    #[command(hide = true, name = "learner")]
    Learner(darl_learner::cli::LearnerArgs),
    /// Benchmarks; each prints JSON lines, the last a summary.
    #[command(subcommand)]
    Bench(bench::BenchCommand),
    /// Draw frames of one episode into a PNG.
    Render(render::RenderArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    darl_protocol::logging::init();
    // A bad DARL_NN_ISA is refused here, before any process starts (the processes
    // this one starts inherit it).
    if let Err(e) = darl_nn::Isa::from_env() {
        return darl_protocol::failure("darl", &e);
    }
    let command_line = std::env::args().collect::<Vec<_>>().join(" ");
    let done = match cli.command {
        // The role processes have their own error reporting and exit codes.
        Command::Actor(a) => return darl_actor::cli::main(a),
        Command::Learner(a) => return darl_learner::cli::main(a),
        Command::Recorder(a) => return darl_recorder::cli::main(a),
        Command::Audit(a) => return darl_recorder::cli::audit_main(a),
        Command::Serve(a) => return darl_reward_server::cli::main(a),
        Command::Demo(a) => a.run(&command_line),
        Command::Rollout(a) => a.run(&command_line),
        Command::Expert(a) => a.run(&command_line),
        Command::EvalPolicy(a) => a.run(&command_line),
        Command::Demos(a) => a.run(&command_line),
        Command::Run(a) => a.run(&command_line),
        Command::Learn(a) => a.run(&command_line),
        Command::PolicyDependency(a) => a.run(&command_line),
        Command::Transfer(a) => a.run(&command_line),
        Command::PpoHealth(a) => a.run(&command_line),
        Command::Compare(a) => a.run(&command_line),
        Command::Campaign(c) => c.run(&command_line),
        Command::DynamicsCheck(a) => a.run(&command_line),
        Command::Ensemble(c) => c.run(&command_line),
        Command::Bench(c) => c.run(&command_line),
        Command::Render(a) => a.run(&command_line),
    };
    match done {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => darl_protocol::failure("darl", &*e),
    }
}
