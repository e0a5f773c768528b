//! `darl`: the DARL-rs command line.

// The doc comments below are clap's help text, where `<task>` and `<out>` are
// placeholders for the user, not HTML.
#![allow(rustdoc::invalid_html_tags)]

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use darl_deploy::{bench, demo, demos, eval, expert, launch, policy::PolicySpec, render, rollout};
use darl_learner::expert::ExpertConfig;
use darl_sim::{DampingScale, DynamicsParams, Task};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "darl",
    version,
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
    Demo {
        #[arg(long, default_value = "hopper")]
        task: Task,
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Run folder.
        #[arg(long, default_value = "runs/demo")]
        out: PathBuf,
        /// Print the JSON summary (also in <out>/summary.json) instead of the
        /// summary for people.
        #[arg(long)]
        json: bool,
    },
    /// Run episodes of a policy (zero, random or a policy file); the last line is a JSON summary.
    Rollout {
        #[arg(long, default_value = "hopper")]
        task: Task,
        #[arg(long, default_value = "random")]
        policy: PolicySpec,
        #[arg(long, default_value_t = 10)]
        episodes: usize,
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Multiplier on gravity.
        #[arg(long, default_value_t = 1.0)]
        gravity_scale: f32,
        /// Multiplier on every hinge's damping.
        #[arg(long, default_value_t = 1.0)]
        damping_scale: f32,
    },
    /// Train an expert with PPO on the true reward: learner, actors and recorder as
    /// processes (or in one process with --in-process).
    Expert {
        #[arg(long)]
        task: Task,
        /// PPO iterations (default: 8 at tiny scale, 100 at paper scale).
        #[arg(long)]
        iterations: Option<u32>,
        /// tiny: 1,000 samples per iteration; paper: 10,000.
        #[arg(long, value_enum, default_value = "paper")]
        scale: expert::Scale,
        /// Actor processes.
        #[arg(long, default_value_t = 2)]
        actors: usize,
        /// Train in this process (no bus, no recording).
        #[arg(long)]
        in_process: bool,
        /// Hide the progress bar.
        #[arg(long)]
        quiet: bool,
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Run folder (default runs/expert-<task>-s<seed>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Initial log-std of the policy (lower it for costly actions, e.g. energylim- tasks).
        #[arg(long, allow_hyphen_values = true)]
        init_log_std: Option<f32>,
    },
    /// Evaluate a policy file with its deterministic actions; last line is JSON.
    EvalPolicy {
        #[arg(long)]
        task: Task,
        #[arg(long)]
        policy: PolicySpec,
        #[arg(long, default_value_t = 5)]
        episodes: usize,
        /// Evaluate over the 20 envs of a transfer task: gravity, dof_damping, gravity+dof_damping.
        #[arg(long)]
        perturb: Option<String>,
        /// ξ of the transfer task (default: the task's).
        #[arg(long)]
        xi: Option<f32>,
        #[arg(long, default_value_t = 0)]
        seed: u64,
    },
    /// Record deterministic expert episodes into a demo file.
    Demos {
        #[arg(long)]
        task: Task,
        /// Policy file (default data/experts/<task>/policy.bin).
        #[arg(long)]
        policy: Option<PathBuf>,
        #[arg(long, default_value_t = 8)]
        episodes: usize,
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Demo file (default data/experts/<task>/demos.bin).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Also export to this .npz file for Python users.
        #[arg(long)]
        npz: Option<PathBuf>,
    },
    /// Run a topology (learner + actors as OS processes) from a TOML file.
    Run {
        /// Topology file, e.g. deploy/topologies/hopper.toml.
        topology: PathBuf,
        /// Run folder (default runs/run-<topology name>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Hide the progress bar.
        #[arg(long)]
        quiet: bool,
        /// Continue from the newest complete checkpoint in the run folder.
        #[arg(long)]
        resume: bool,
    },
    /// Learn a reward from the shipped expert demonstrations with DARL or a comparison
    /// method, through recorder + learner + actors; writes <out>/reward.ensemble.
    Learn {
        #[arg(long)]
        task: Task,
        /// darl, gail, gail-b, gail-dac, gail-e, vail, airl-sa, airl-so.
        #[arg(long, default_value = "darl")]
        algo: darl_learner::Algo,
        /// tiny: 10 iterations of 1,000-sample rounds (about a minute); paper: 100
        /// iterations of 10,000-sample rounds (each iteration is g_steps rounds).
        #[arg(long, value_enum, default_value = "paper")]
        scale: expert::Scale,
        /// Iterations of Algorithm 2 (default by scale).
        #[arg(long)]
        iterations: Option<u32>,
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Demonstrations (default data/experts/<task>/demos.bin).
        #[arg(long)]
        demos: Option<PathBuf>,
        /// Run folder (default runs/learn-<algo>-<task>-s<seed>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Departures from the paper's reward-learning settings.
        #[command(flatten)]
        overrides: darl_learner::RewardOverrides,
        /// Hide the progress bar.
        #[arg(long)]
        quiet: bool,
    },
    /// The paper's policy-dependency observation (Section 6.2): precision and derived
    /// reward of every saved GAIL discriminator and of DARL's growing ensemble on the
    /// data of every iteration of a true-reward PPO run; heat maps and JSON.
    PolicyDependency {
        #[arg(long, default_value = "halfcheetah")]
        task: Task,
        /// Iterations of each run.
        #[arg(long, default_value_t = 50)]
        iterations: u32,
        /// Rows of each iteration's data that are evaluated.
        #[arg(long, default_value_t = 1000)]
        rows: usize,
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Demonstrations (default data/experts/<task>/demos.bin).
        #[arg(long)]
        demos: Option<PathBuf>,
        /// Folder of the runs (default runs/policy-dependency-<task>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Folder of the report and pictures.
        #[arg(long, default_value = "results/policy-dependency")]
        results: PathBuf,
        /// Hide progress bars.
        #[arg(long)]
        quiet: bool,
    },
    /// Train a fresh PPO policy from scratch in a 20-env transfer task on a learned
    /// reward (served by a reward server) or on the true reward; logs J^r and J^r_hat
    /// and prints the reward consistency (Eq. 12) and the final true return as JSON.
    Transfer {
        #[arg(long)]
        task: Task,
        /// none, gravity, dof_damping or gravity+dof_damping.
        #[arg(long, default_value = "gravity")]
        perturb: String,
        /// A reward.ensemble file, or `true` for the oracle.
        #[arg(long)]
        reward: darl_deploy::transfer::RewardSource,
        /// PPO rounds B of 10,000 samples.
        #[arg(long, default_value_t = 100)]
        iters: u32,
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Fewest finished-episode env steps behind each J estimate.
        #[arg(long, default_value_t = 10_000)]
        window_steps: u64,
        /// Run folder (default runs/transfer-<task>-<perturb>-s<seed>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Hide the progress bar.
        #[arg(long)]
        quiet: bool,
    },
    /// Learn + transfer for every method and seed, plus the oracle and the transferred
    /// policy; summary.json, summary.md, curves and per-run JSON in --out. Resumes.
    Compare {
        #[arg(long)]
        task: Task,
        #[arg(long, default_value = "gravity")]
        perturb: String,
        /// Methods, comma-separated.
        #[arg(
            long,
            value_delimiter = ',',
            default_value = "darl,gail,gail-e,airl-so"
        )]
        algos: Vec<darl_learner::Algo>,
        /// Seeds 0..n.
        #[arg(long, default_value_t = 3)]
        seeds: u64,
        /// tiny (tests), small (fits a session), paper: samples per round and the
        /// default B.
        #[arg(long, value_enum, default_value = "small")]
        scale: darl_deploy::compare::CompareScale,
        /// paper: every method the paper's 100 iterations of Algorithm 2 with its own
        /// g_steps (DARL 500 PPO rounds, GAIL 100); equal-steps: the same env steps of
        /// reward learning for every method.
        #[arg(long, value_enum, default_value = "paper")]
        budget: darl_deploy::compare::Budget,
        /// PPO rounds B of each fresh policy in the transfer task (default by scale:
        /// tiny 8, small 50, paper 1000).
        #[arg(long)]
        transfer_rounds: Option<u32>,
        /// Departures from the default reward-learning settings, for every method
        /// (η for DARL only).
        #[command(flatten)]
        overrides: darl_learner::RewardOverrides,
        /// Demonstrations (default data/experts/<task>/demos.bin).
        #[arg(long)]
        demos: Option<PathBuf>,
        /// Result folder (default results/transfer/<task>-<perturb>, or
        /// results/transfer/equal-steps/<task>-<perturb>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Reward-learning runs, shared by the task's comparisons (default runs/compare/<task>-learn).
        #[arg(long)]
        learn_dir: Option<PathBuf>,
        /// Transfer runs (default runs/compare/<task>-<perturb>-<budget>-b<B>).
        #[arg(long)]
        runs_dir: Option<PathBuf>,
        /// Hide progress bars.
        #[arg(long)]
        quiet: bool,
    },
    /// The paper's Fig. 4: derived return vs gravity for episodes of one true return,
    /// DARL with the MI loss against DARL with eta = 0; JSON and PNG in --out.
    DynamicsCheck {
        #[arg(long, default_value = "halfcheetah")]
        task: Task,
        /// A run folder whose checkpoints hold the policies (e.g. a gravity transfer run).
        #[arg(long)]
        run: PathBuf,
        /// Reward learned with the MI loss.
        #[arg(long)]
        with_mi: PathBuf,
        /// Reward learned with eta = 0 (darl learn --eta 0).
        #[arg(long)]
        without_mi: PathBuf,
        /// Gravity scales on the grid.
        #[arg(long, default_value_t = 7)]
        gravities: usize,
        /// Half-width of the grid's exponent range (default: the task's ξ).
        #[arg(long)]
        xi: Option<f32>,
        /// Episodes of every policy at every gravity.
        #[arg(long, default_value_t = 4)]
        episodes: usize,
        /// Kept episodes' true returns lie within this fraction of the target.
        #[arg(long, default_value_t = 0.1)]
        band: f64,
        /// Target true return (default: the median of all episodes).
        #[arg(long)]
        target: Option<f64>,
        #[arg(long, default_value_t = 0)]
        seed: u64,
        #[arg(long, default_value = "results/transfer/dynamics-check")]
        out: PathBuf,
    },
    /// Inspect reward ensemble files.
    Ensemble {
        #[command(subcommand)]
        what: EnsembleCommand,
    },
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
    Bench {
        #[command(subcommand)]
        what: BenchCommand,
    },
    /// Draw frames of one episode into a PNG.
    Render {
        #[arg(long, default_value = "hopper")]
        task: Task,
        #[arg(long, default_value_t = 0)]
        seed: u64,
        #[arg(long, default_value_t = 100)]
        steps: u32,
        /// zero, random or a policy file.
        #[arg(long, default_value = "random")]
        policy: PolicySpec,
        #[arg(long)]
        out: PathBuf,
    },
}

#[derive(Subcommand)]
enum EnsembleCommand {
    /// Print a JSON summary (task, algo, members, dims, provenance) as the last line.
    Info {
        /// The ensemble file.
        file: PathBuf,
    },
    /// Write a valid ensemble with random DARL-shaped members (for tests and benches).
    Synth {
        #[arg(long)]
        task: Task,
        #[arg(long)]
        members: usize,
        #[arg(long, default_value_t = 0)]
        seed: u64,
        #[arg(long)]
        out: PathBuf,
    },
    /// The same members under another reward form (Eq. 8-10 in logit space, or
    /// D_learner_i over the memory buffer): exact, since learning never reads the
    /// exported form. Prints the new summary.
    Reform {
        /// The ensemble file.
        file: PathBuf,
        /// probability (the paper) or logit.
        #[arg(long, default_value = "probability")]
        space: darl_reward::NormSpace,
        /// batch (the member's own batch) or buffer (a sample of the memory buffer R).
        #[arg(long, default_value = "batch")]
        d_learner: darl_reward::LearnerData,
        /// Where to write the reformed ensemble.
        #[arg(long)]
        out: PathBuf,
    },
    /// Per-member anchors (D_expert_i, D_learner_i, gap) and, on a transfer run's
    /// recorded batches, each member's share of pairs at the floor and at c; writes
    /// members.json and members.png, prints the JSON.
    Members {
        /// The ensemble file.
        file: PathBuf,
        /// A transfer run folder (with run.mcap) whose fresh policy's batches are read.
        #[arg(long)]
        run: Option<PathBuf>,
        /// Rounds of that run to read (1 = the first).
        #[arg(long, value_delimiter = ',', default_value = "1,10,25")]
        rounds: Vec<u64>,
        /// Pairs read per round.
        #[arg(long, default_value_t = 10_000)]
        rows: usize,
        /// Expert demonstrations scored as a reference (default
        /// data/experts/<task>/demos.bin when it exists).
        #[arg(long)]
        demos: Option<PathBuf>,
        /// Output folder (default: the ensemble's folder).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Several rewards on the same recorded pairs, averaged per bin of one observation
    /// feature (e.g. HalfCheetah's forward velocity, 8); JSON and PNG at --out.
    ByFeature {
        /// label=path of each ensemble.
        #[arg(long = "reward", value_parser = parse_labelled, required = true)]
        rewards: Vec<(String, PathBuf)>,
        /// run-folder:round,round,... to read pairs from (repeatable).
        #[arg(long = "data", value_parser = parse_data, required = true)]
        data: Vec<(PathBuf, Vec<u64>)>,
        /// Pairs read per round.
        #[arg(long, default_value_t = 2000)]
        rows: usize,
        /// The observation feature.
        #[arg(long)]
        feature: usize,
        /// Its name on the plot.
        #[arg(long)]
        feature_name: Option<String>,
        /// Bin width in the feature's raw units.
        #[arg(long, default_value_t = 1.0)]
        bin_width: f64,
        /// Fewest pairs a bin needs to be shown.
        #[arg(long, default_value_t = 20)]
        min_pairs: usize,
        /// Output path without extension (.json and .png are written).
        #[arg(long)]
        out: PathBuf,
    },
    /// The reward of every pair of some recorded rounds of a run, as CSV (round,
    /// reward, obs_*, act_*), for analyses outside.
    Score {
        /// The ensemble file.
        file: PathBuf,
        /// A run folder with run.mcap.
        #[arg(long)]
        run: PathBuf,
        /// Rounds to read (1 = the first).
        #[arg(long, value_delimiter = ',')]
        rounds: Vec<u64>,
        /// Pairs read per round.
        #[arg(long, default_value_t = 2000)]
        rows: usize,
        /// The CSV file.
        #[arg(long)]
        out: PathBuf,
    },
}

#[derive(Subcommand)]
enum BenchCommand {
    /// One policy training step (forward, backward, Adam) against a large GEMM, one thread.
    Nn {
        #[arg(long, default_value_t = 2000)]
        batch: usize,
        #[arg(long, default_value_t = 50)]
        reps: usize,
    },
    /// Each layer of a DARL member (Hopper) through the GEMM shim plus the bias and
    /// activation pass, and through the frozen layer kernel, interleaved; one JSON line
    /// per layer, the last the whole member.
    Layers {
        /// Rows per forward pass (a reward query's pairs).
        #[arg(long, default_value_t = 128)]
        rows: usize,
        /// Timed passes per layer and path.
        #[arg(long, default_value_t = 2000)]
        reps: usize,
    },
    /// PPO rounds at paper scale through the bus (learner, actors, recorder) next to
    /// the in-process trainer; last line JSON with env_steps_per_sec, bus_time_fraction.
    Pipeline {
        #[arg(long, default_value = "hopper")]
        task: Task,
        #[arg(long, default_value_t = 2)]
        actors: usize,
        /// Rounds per run (the first is a warm-up and not timed).
        #[arg(long, default_value_t = 6)]
        rounds: u32,
        /// Run folder of the bus run.
        #[arg(long, default_value = "runs/bench-pipeline")]
        out: PathBuf,
    },
    /// A reward server with a synthetic ensemble, driven by concurrent clients; last
    /// line JSON with p50_ms, p99_ms, pairs_per_sec, gflops and gemm_gflops.
    Reward {
        #[arg(long, default_value = "hopper")]
        task: Task,
        #[arg(long, default_value_t = 100)]
        members: usize,
        /// Pairs per request.
        #[arg(long, default_value_t = 128)]
        pairs: usize,
        /// Concurrent clients.
        #[arg(long, default_value_t = 1)]
        clients: usize,
        /// Requests per client.
        #[arg(long, default_value_t = 50)]
        requests: usize,
        /// Server evaluation threads.
        #[arg(long, default_value_t = 2)]
        threads: usize,
    },
    /// Single-threaded vector-env steps/s with random actions, resets included.
    Sim {
        #[arg(long, default_value = "hopper")]
        task: Task,
        #[arg(long, default_value_t = 20)]
        envs: usize,
        /// Total env steps (over all envs).
        #[arg(long, default_value_t = 200_000)]
        steps: u64,
        #[arg(long, default_value_t = 0)]
        seed: u64,
    },
}

fn print_json(v: &impl serde::Serialize) -> Result<()> {
    println!("{}", serde_json::to_string(v)?);
    Ok(())
}

fn run(command: Command, command_line: String) -> Result<()> {
    match command {
        Command::Actor(_)
        | Command::Learner(_)
        | Command::Recorder(_)
        | Command::Audit(_)
        | Command::Serve(_) => {
            anyhow::bail!("role commands are dispatched in main")
        }
        Command::Demo {
            task,
            seed,
            out,
            json,
        } => {
            let s = demo::run(task, seed, &out)?;
            if json {
                print_json(&s)
            } else {
                println!("{}", s.human());
                Ok(())
            }
        }
        Command::Rollout {
            task,
            policy,
            episodes,
            seed,
            gravity_scale,
            damping_scale,
        } => {
            let dynamics = DynamicsParams {
                gravity_scale,
                damping_scale: DampingScale::Scalar(damping_scale),
                ..Default::default()
            };
            print_json(&rollout::run(&rollout::RolloutConfig {
                task,
                policy,
                episodes,
                seed,
                dynamics,
            })?)
        }
        Command::Expert {
            task,
            iterations,
            seed,
            out,
            init_log_std,
            scale,
            actors,
            in_process,
            quiet,
        } => {
            let out = out.unwrap_or_else(|| expert::default_out(task.name(), seed));
            let (envs, steps, rounds) = scale.shape(actors.max(1));
            let iterations = iterations.unwrap_or(rounds);
            if in_process {
                let mut cfg = ExpertConfig::new(task, iterations, seed);
                cfg.ppo.samples_per_iter = envs * steps * actors.max(1);
                cfg.eval_every = (iterations / 10).max(1);
                if let Some(s) = init_log_std {
                    cfg.ppo.init_log_std = s;
                }
                print_json(&expert::run(&cfg, &out, &command_line)?)
            } else {
                let mut topo = launch::Topology::new(task, actors, envs, steps, iterations);
                topo.seed = seed;
                topo.init_log_std = init_log_std;
                topo.checkpoint_every = (iterations / 10).max(1);
                print_json(&expert::run_bus(&topo, 5, &out, !quiet, &command_line)?)
            }
        }
        Command::Run {
            topology,
            out,
            quiet,
            resume,
        } => {
            let topo = launch::Topology::load(&topology)?;
            let name = topology
                .file_stem()
                .map_or("run".into(), |s| s.to_string_lossy().to_string());
            let out = out.unwrap_or_else(|| PathBuf::from(format!("runs/run-{name}")));
            let opts = launch::RunOptions {
                progress: !quiet,
                resume,
            };
            print_json(&launch::run(&topo, &out, opts)?)
        }
        Command::Learn {
            task,
            algo,
            scale,
            iterations,
            seed,
            demos,
            out,
            overrides,
            quiet,
        } => {
            let demos = demos.unwrap_or_else(|| demos::shipped(task));
            let out =
                out.unwrap_or_else(|| PathBuf::from(format!("runs/learn-{algo}-{task}-s{seed}")));
            let topo = darl_deploy::learn::topology(
                task, algo, scale, iterations, seed, demos, overrides,
            )?;
            topo.validate()?;
            print_json(&darl_deploy::learn::run(&topo, &out, !quiet)?)
        }
        Command::PolicyDependency {
            task,
            iterations,
            rows,
            seed,
            demos,
            out,
            results,
            quiet,
        } => {
            let cfg = darl_deploy::policy_dependency::Config {
                task,
                iterations,
                seed,
                rows,
                demos: demos.unwrap_or_else(|| demos::shipped(task)),
                out: out.unwrap_or_else(|| PathBuf::from(format!("runs/policy-dependency-{task}"))),
                results,
            };
            let r = darl_deploy::policy_dependency::run(&cfg, !quiet)?;
            print_json(&serde_json::json!({
                "task": r.task,
                "iterations": r.iterations,
                "gail_final_rank_correlation": r.gail.final_rank_correlation,
                "darl_final_rank_correlation": r.darl.final_rank_correlation,
                "results": cfg.results,
            }))
        }
        Command::Transfer {
            task,
            perturb,
            reward,
            iters,
            seed,
            window_steps,
            out,
            quiet,
        } => {
            let out = out.unwrap_or_else(|| {
                PathBuf::from(format!("runs/transfer-{task}-{perturb}-s{seed}"))
            });
            let mut cfg =
                darl_deploy::transfer::TransferConfig::new(task, &perturb, reward, iters, seed);
            cfg.window_steps = window_steps;
            print_json(&darl_deploy::transfer::run(&cfg, &out, !quiet)?)
        }
        Command::DynamicsCheck {
            task,
            run,
            with_mi,
            without_mi,
            gravities,
            xi,
            episodes,
            band,
            target,
            seed,
            out,
        } => {
            let r = darl_deploy::dynamics_check::run(&darl_deploy::dynamics_check::Config {
                task,
                run,
                with_mi,
                without_mi,
                gravities,
                xi: xi.unwrap_or(task.default_xi()),
                episodes,
                band,
                target,
                seed,
                out,
            })?;
            print_json(&serde_json::json!({
                "task": r.task, "target": r.target, "bins": r.bins,
                "spread_with_mi": r.spread_with_mi, "spread_without_mi": r.spread_without_mi,
                "slope_with_mi": r.slope_with_mi, "slope_without_mi": r.slope_without_mi,
                "spread_true": r.spread_true,
            }))
        }
        Command::Compare {
            task,
            perturb,
            algos,
            seeds,
            scale,
            budget,
            transfer_rounds,
            overrides,
            demos,
            out,
            learn_dir,
            runs_dir,
            quiet,
        } => {
            use darl_deploy::compare::Budget;
            let b = transfer_rounds.unwrap_or(scale.transfer_rounds());
            let results = match budget {
                Budget::Paper => PathBuf::from("results/transfer"),
                Budget::EqualSteps => PathBuf::from("results/transfer/equal-steps"),
            };
            let cfg = darl_deploy::compare::CompareConfig {
                task,
                algos,
                seeds,
                scale,
                budget,
                transfer_rounds: b,
                overrides,
                demos: demos.unwrap_or_else(|| demos::shipped(task)),
                out: out.unwrap_or_else(|| results.join(format!("{task}-{perturb}"))),
                learn_dir: learn_dir
                    .unwrap_or_else(|| PathBuf::from(format!("runs/compare/{task}-learn"))),
                runs_dir: runs_dir.unwrap_or_else(|| {
                    PathBuf::from(format!("runs/compare/{task}-{perturb}-{budget}-b{b}"))
                }),
                perturb,
                command: command_line,
            };
            print_json(&darl_deploy::compare::run(&cfg, !quiet)?)
        }
        Command::Ensemble {
            what:
                EnsembleCommand::Synth {
                    task,
                    members,
                    seed,
                    out,
                },
        } => {
            anyhow::ensure!(members >= 1, "--members must be at least 1");
            let e = darl_reward::Ensemble::synth(
                task.name(),
                task.obs_dim(),
                task.act_dim(),
                members,
                seed,
            )?
            .with_provenance(vec![format!("synthetic: {command_line}")]);
            e.save(&out)
                .with_context(|| format!("writing {}", out.display()))?;
            print_json(&e.summary())
        }
        Command::Ensemble {
            what:
                EnsembleCommand::Reform {
                    file,
                    space,
                    d_learner,
                    out,
                },
        } => {
            let e = darl_reward::Ensemble::load(&file)
                .with_context(|| format!("reading {}", file.display()))?;
            anyhow::ensure!(
                matches!(e.form(), darl_reward::RewardForm::Normalized { .. }),
                "{} has the form {}, which does not normalize its members (only DARL and \
                 GAIL-E ensembles can be reformed)",
                file.display(),
                e.form()
            );
            let r = e.with_form(darl_reward::RewardForm::normalized(space, d_learner))?;
            r.save(&out)
                .with_context(|| format!("writing {}", out.display()))?;
            print_json(&r.summary())
        }
        Command::Ensemble {
            what:
                EnsembleCommand::Members {
                    file,
                    run,
                    rounds,
                    rows,
                    demos,
                    out,
                },
        } => print_json(&darl_deploy::members::run(
            &darl_deploy::members::MembersConfig {
                ensemble: file,
                run,
                rounds,
                rows,
                demos,
                out,
            },
        )?),
        Command::Ensemble {
            what:
                EnsembleCommand::Score {
                    file,
                    run,
                    rounds,
                    rows,
                    out,
                },
        } => {
            let n = darl_deploy::members::score_csv(&file, &run, &rounds, rows, &out)?;
            print_json(&serde_json::json!({ "rows": n, "out": out.display().to_string() }))
        }
        Command::Ensemble {
            what:
                EnsembleCommand::ByFeature {
                    rewards,
                    data,
                    rows,
                    feature,
                    feature_name,
                    bin_width,
                    min_pairs,
                    out,
                },
        } => print_json(&darl_deploy::members::by_feature(
            &darl_deploy::members::ByFeatureConfig {
                ensembles: rewards,
                data,
                rows,
                feature,
                feature_name,
                bin_width,
                min_pairs,
                out,
            },
        )?),
        Command::Ensemble {
            what: EnsembleCommand::Info { file },
        } => {
            let e = darl_reward::Ensemble::load(&file)
                .with_context(|| format!("reading {}", file.display()))?;
            print_json(&e.summary())
        }
        Command::EvalPolicy {
            task,
            policy,
            episodes,
            perturb,
            xi,
            seed,
        } => print_json(&eval::run(
            task,
            &policy,
            episodes,
            perturb.as_deref(),
            xi,
            seed,
        )?),
        Command::Demos {
            task,
            policy,
            episodes,
            seed,
            out,
            npz,
        } => {
            let dir = PathBuf::from(format!("data/experts/{task}"));
            let policy = policy.unwrap_or_else(|| dir.join("policy.bin"));
            let out = out.unwrap_or_else(|| dir.join("demos.bin"));
            print_json(&demos::run(
                task,
                &policy,
                episodes,
                seed,
                &out,
                npz.as_deref(),
                &command_line,
            )?)
        }
        Command::Bench {
            what: BenchCommand::Nn { batch, reps },
        } => print_json(&bench::nn(batch, reps)?),
        Command::Bench {
            what: BenchCommand::Layers { rows, reps },
        } => print_json(&bench::layers(rows, reps)?),
        Command::Bench {
            what:
                BenchCommand::Reward {
                    task,
                    members,
                    pairs,
                    clients,
                    requests,
                    threads,
                },
        } => print_json(&bench::reward(
            task, members, pairs, clients, requests, threads,
        )?),
        Command::Bench {
            what:
                BenchCommand::Pipeline {
                    task,
                    actors,
                    rounds,
                    out,
                },
        } => print_json(&bench::pipeline(task, actors, rounds, &out)?),
        Command::Bench {
            what:
                BenchCommand::Sim {
                    task,
                    envs,
                    steps,
                    seed,
                },
        } => print_json(&bench::sim(task, envs, steps, seed)?),
        Command::Render {
            task,
            seed,
            steps,
            policy,
            out,
        } => {
            if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
                std::fs::create_dir_all(dir)
                    .with_context(|| format!("creating {}", dir.display()))?;
            }
            print_json(&render::render(task, seed, steps, &policy, &out)?)
        }
    }
}

fn main() -> ExitCode {
    // The role processes have their own error reporting and exit codes.
    let cli = Cli::parse();
    tracing_subscriber::fmt()
        .with_env_filter(tracing_subscriber::EnvFilter::from_default_env())
        .with_writer(std::io::stderr)
        .init();
    darl_protocol::logging::route_iceoryx2_logs_to_tracing();
    let command_line = std::env::args().collect::<Vec<_>>().join(" ");
    let command = match cli.command {
        Command::Actor(a) => return darl_actor::cli::main(a),
        Command::Learner(a) => return darl_learner::cli::main(a),
        Command::Recorder(a) => return darl_recorder::cli::main(a),
        Command::Audit(a) => return darl_recorder::cli::audit_main(a),
        Command::Serve(a) => return darl_reward_server::cli::main(a),
        other => other,
    };
    match run(command, command_line) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("darl: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

/// `label=path`.
fn parse_labelled(s: &str) -> Result<(String, PathBuf), String> {
    let (l, p) = s
        .split_once('=')
        .ok_or_else(|| format!("{s:?}: expected label=path"))?;
    Ok((l.to_string(), PathBuf::from(p)))
}

/// `run-folder:1,10,25`.
fn parse_data(s: &str) -> Result<(PathBuf, Vec<u64>), String> {
    let (run, rounds) = s
        .rsplit_once(':')
        .ok_or_else(|| format!("{s:?}: expected run-folder:round,round,..."))?;
    let rounds = rounds
        .split(',')
        .map(|r| {
            r.parse::<u64>()
                .map_err(|e| format!("{s:?}: round {r:?}: {e}"))
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok((PathBuf::from(run), rounds))
}
