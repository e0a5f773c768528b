//! The rollout actor: waits for a policy on the bus, steps its vector env with it
//! (the learner's own [`Collector`]), and publishes each round as one trajectory
//! chunk, losslessly. Blocks on events; exits on SIGINT/SIGTERM or a stop command.

pub mod cli;

use darl_learner::checkpoint::ActorCheckpoint;
use darl_learner::wire::{chunk_header, pack_chunk, unpack_policy};
use darl_learner::{Collector, Rollout};
use darl_protocol::bus::{self, Command, Heartbeat, TrajectoryLayout, role, service};
use darl_sim::{DynamicsParams, Perturb, Task, TransferTask, VecEnv, flat_len};
use iceoryx2::node::NodeWaitFailure;
use iceoryx2::port::{BackpressureAction, BackpressureInfo};
use iceoryx2::prelude::*;
use std::path::PathBuf;
use std::time::{Duration, Instant};
use thiserror::Error;

/// What an actor needs to know.
#[derive(Debug, Clone)]
pub struct ActorConfig {
    /// This actor's id (0-based).
    pub actor_id: u32,
    /// Robot task (robot and variant, e.g. `hopper`).
    pub task: Task,
    /// Envs in this actor's vector env.
    pub n_envs: usize,
    /// Steps per env per round.
    pub steps: usize,
    /// Seed (the actor's envs and action noise derive from it and the actor id).
    pub seed: u64,
    /// Bus prefix of the run.
    pub prefix: String,
    /// Bus root folder of the run.
    pub root: PathBuf,
    /// Dynamics perturbation of the envs (none: the original robot).
    pub perturb: Perturb,
    /// How long a publish may wait for a full learner queue before giving up.
    pub send_timeout: Duration,
    /// Write this actor's part of a checkpoint after every round divisible by it (0: never).
    pub checkpoint_every: u32,
    /// Checkpoint files of this actor kept, the newest (0: all).
    pub keep_checkpoints: u32,
    /// Where checkpoints go (the run folder's `checkpoints/`).
    pub checkpoint_dir: PathBuf,
    /// Continue from this actor's checkpoint of that round.
    pub resume_round: Option<u32>,
    /// A restart after a crash: take whatever policy the learner is at. Otherwise the
    /// first policy must be the round after `resume_round` (version 1 for a fresh
    /// start), so that an actor out of step with the learner (a host of a run across
    /// hosts resumed at another round, or not resumed) fails instead of going on
    /// from the wrong state.
    pub restart: bool,
}

/// Why an actor stopped with an error.
#[derive(Debug, Error)]
pub enum ActorError {
    /// Bus setup or a malformed message.
    #[error(transparent)]
    Bus(#[from] bus::BusError),
    /// Simulator.
    #[error(transparent)]
    Sim(#[from] darl_sim::SimError),
    /// Learner-side decoding.
    #[error(transparent)]
    Learner(#[from] darl_learner::LearnerError),
    /// A policy for another robot (a learner of another task on this bus).
    #[error(
        "policy {version} is for obs {obs_dim} / act {act_dim}, this actor's task has obs \
         {task_obs} / act {task_act}: is the learner running another task?"
    )]
    PolicyShape {
        /// The policy's version.
        version: u64,
        /// Its observation width.
        obs_dim: u32,
        /// Its action width.
        act_dim: u32,
        /// The task's observation width.
        task_obs: usize,
        /// The task's action width.
        task_act: usize,
    },
    /// The learner did not take a chunk within the send timeout.
    #[error("the learner did not accept chunk {seq} within {timeout:?}: is it gone?")]
    LearnerGone {
        /// Chunk sequence number.
        seq: u64,
        /// The timeout.
        timeout: Duration,
    },
    /// The learner's first policy is not the one after this actor's starting round.
    #[error("{}", out_of_step(*.resumed_from, *.version))]
    OutOfStep {
        /// The checkpoint round this actor resumed from (None: a fresh start).
        resumed_from: Option<u32>,
        /// The version of the learner's first policy.
        version: u64,
    },
}

/// Exit code of an actor that is out of step with the learner ([`ActorError::OutOfStep`]):
/// a launcher must not restart it, the run cannot go on exactly.
pub const EXIT_OUT_OF_STEP: u8 = 3;

fn out_of_step(resumed_from: Option<u32>, version: u64) -> String {
    let this = match resumed_from {
        Some(r) => format!("this actor resumed from its checkpoint of round {r}"),
        None => "this actor started afresh".into(),
    };
    let learner = match version {
        0 | 1 => "the learner started afresh".to_string(),
        v => format!("the learner is at round {v}"),
    };
    let fix = match resumed_from {
        // Each process keeps its newest two checkpoints (runs across hosts refuse
        // fewer), and no process is more than one ahead of another: the older of the
        // two rounds is on every host.
        Some(r) if version > 1 => format!(
            "the hosts' newest checkpoints differ: stop the run and start every host with \
             `--resume-round {}`",
            u64::from(r).min(version - 1)
        ),
        _ => "stop the run and start every host the same way: all with `--resume` \
              (or `--resume-round <round>`), or all without (a host of a run across \
              hosts started without them set its older checkpoints aside in \
              checkpoints.prev/: move them back to checkpoints/ to resume)"
            .into(),
    };
    format!("out of step with the learner: {this}, but {learner}; {fix}")
}

/// How the actor ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ActorExit {
    /// A stop command arrived.
    Stopped,
    /// SIGINT or SIGTERM.
    Signal,
}

/// Runs the actor until stopped.
pub fn run(cfg: &ActorConfig) -> Result<ActorExit, ActorError> {
    let task = cfg.task;
    let seed = cfg.seed.wrapping_add(1_000 * cfg.actor_id as u64);
    let params: Vec<DynamicsParams> = if cfg.perturb == Perturb::NONE {
        vec![DynamicsParams::default(); cfg.n_envs]
    } else {
        // Every actor draws the same 20-env transfer task and takes its own slice of it.
        let all = TransferTask::new(task, cfg.perturb, cfg.seed).sample()?;
        (0..cfg.n_envs)
            .map(|i| all[(cfg.actor_id as usize * cfg.n_envs + i) % all.len()].clone())
            .collect()
    };
    let venv = VecEnv::from_params(task, &params)?;
    let params_flat = venv.params_flat().to_vec();
    let pdim = flat_len(task.n_joints());
    let mut collector = Collector::new(venv, seed)?;
    let (mut last_version, mut seq) = (0u64, 0u64);
    if let Some(r) = cfg.resume_round {
        let c = ActorCheckpoint::load(&cfg.checkpoint_dir, cfg.actor_id, r)?;
        if c.task != task.name() {
            return Err(ActorError::Learner(darl_learner::LearnerError::Mismatch(
                format!(
                    "actor checkpoint of round {r} is for {}, this actor runs {task}",
                    c.task
                ),
            )));
        }
        collector.restore(&c.collector)?;
        (last_version, seq) = (r as u64, c.next_seq);
        tracing::info!(actor = cfg.actor_id, round = r, "resumed from checkpoint");
    }

    let node = bus::node(&cfg.prefix, &cfg.root)?;
    let policy_sub = bus::open_policy(&node)?
        .subscriber_builder()
        .create()
        .map_err(bus::ipc("policy subscriber"))?;
    let control_sub = bus::open_control(&node)?
        .subscriber_builder()
        .create()
        .map_err(bus::ipc("control subscriber"))?;
    let policy_listener = bus::open_event(&node, service::POLICY_EVENT)?
        .listener_builder()
        .create()
        .map_err(bus::ipc("policy listener"))?;
    let traj_notifier = bus::open_event(&node, service::TRAJECTORY_EVENT)?
        .notifier_builder()
        .create()
        .map_err(bus::ipc("trajectory notifier"))?;
    let mut heartbeat = Heartbeat::new(
        &node,
        role::ACTOR_BASE + cfg.actor_id,
        Duration::from_secs(1),
    )?;
    let mut ro = Rollout::default();
    let chunk_len = {
        ro.resize(cfg.steps, cfg.n_envs, task.obs_dim(), task.act_dim());
        TrajectoryLayout::new(&chunk_header(
            &ro,
            task.obs_dim(),
            task.act_dim(),
            pdim,
            cfg.actor_id,
            0,
            0,
            0,
        ))
        .len
    };
    let timeout = cfg.send_timeout;
    let publisher = bus::open_trajectory(&node)?
        .publisher_builder()
        .initial_max_slice_len(chunk_len)
        .allocation_strategy(AllocationStrategy::PowerOfTwo)
        // Lossless: a full learner queue makes us wait, never overwrite; give up after the timeout.
        .set_backpressure_handler(move |info: &BackpressureInfo| {
            if info.elapsed_time < timeout {
                BackpressureAction::Retry
            } else {
                BackpressureAction::DiscardDataAndFail
            }
        })
        .create()
        .map_err(bus::ipc("trajectory publisher"))?;
    tracing::info!(
        actor = cfg.actor_id,
        envs = cfg.n_envs,
        steps = cfg.steps,
        "actor ready, waiting for a policy"
    );

    let env_begin = cfg.actor_id * cfg.n_envs as u32;
    let mut env_steps = 0u64;
    // The learner cannot pass this version without our chunk, so its first policy
    // is exactly it when both started from the same round.
    let mut first_version = (!cfg.restart).then(|| last_version + 1);
    loop {
        heartbeat.beat(env_steps, last_version);
        if let Err(NodeWaitFailure::TerminationRequest | NodeWaitFailure::Interrupt) =
            node.wait(Duration::ZERO)
        {
            return Ok(ActorExit::Signal);
        }
        while let Some(s) = control_sub.receive().map_err(bus::ipc("control receive"))? {
            if s.user_header().command == Command::Stop as u32 {
                tracing::info!(actor = cfg.actor_id, "stop command");
                return Ok(ActorExit::Stopped);
            }
        }
        // Newest policy wins; older ones still queued are skipped.
        let mut newest = None;
        while let Some(s) = policy_sub.receive().map_err(bus::ipc("policy receive"))? {
            let h = *s.user_header();
            if let Some(want) = first_version.take()
                && h.policy_version != want
            {
                return Err(ActorError::OutOfStep {
                    resumed_from: cfg.resume_round,
                    version: h.policy_version,
                });
            }
            if h.policy_version > last_version {
                newest = Some(unpack_policy(&h, s.payload()).map(|p| (h, p)));
            }
        }
        let Some(msg) = newest else {
            match policy_listener.timed_wait(|_| {}, Duration::from_millis(100)) {
                Ok(_) => continue,
                Err(iceoryx2::port::listener::ListenerWaitError::InterruptSignal) => {
                    return Ok(ActorExit::Signal);
                }
                Err(e) => return Err(bus::ipc("policy wait")(e).into()),
            }
        };
        let (ph, (policy, obs_norm)) = msg?;
        if (ph.obs_dim as usize, ph.act_dim as usize) != (task.obs_dim(), task.act_dim()) {
            return Err(ActorError::PolicyShape {
                version: ph.policy_version,
                obs_dim: ph.obs_dim,
                act_dim: ph.act_dim,
                task_obs: task.obs_dim(),
                task_act: task.act_dim(),
            });
        }
        let version = ph.policy_version;
        let policy_bus_ns = bus::unix_ns().saturating_sub(ph.sent_unix_ns);
        let t0 = Instant::now();
        let episodes = collector.collect(&policy, &obs_norm, cfg.steps, &mut ro)?;
        let collect_ms = t0.elapsed().as_millis() as u64;
        let t_pack = Instant::now();
        let mut h = chunk_header(
            &ro,
            task.obs_dim(),
            task.act_dim(),
            pdim,
            cfg.actor_id,
            env_begin,
            version,
            seq,
        );
        let sample = publisher
            .loan_slice_uninit(chunk_len)
            .map_err(bus::ipc("loan"))?;
        // Pack straight into the loaned shared-memory slice: no heap buffer, no serialization.
        let mut sample = sample.write_from_fn(|_| 0.0);
        pack_chunk(&h, &ro, &params_flat, sample.payload_mut());
        h.policy_bus_ns = policy_bus_ns;
        h.finished_episodes = episodes.returns.len() as u64;
        h.finished_return_sum = episodes.returns.iter().sum();
        h.finished_length_sum = episodes.lengths.iter().map(|&l| l as u64).sum();
        h.pack_ns = t_pack.elapsed().as_nanos() as u64;
        h.sent_unix_ns = bus::unix_ns();
        *sample.user_header_mut() = h;
        match sample.send() {
            Ok(_) => {}
            Err(iceoryx2::port::SendError::UnableToDeliver) => {
                return Err(ActorError::LearnerGone { seq, timeout });
            }
            Err(e) => return Err(bus::ipc("send")(e).into()),
        }
        traj_notifier.notify().map_err(bus::ipc("notify"))?;
        tracing::debug!(
            actor = cfg.actor_id,
            version,
            seq,
            collect_ms,
            pack_us = h.pack_ns / 1000,
            "chunk published"
        );
        last_version = version;
        seq += 1;
        env_steps += (cfg.steps * cfg.n_envs) as u64;
        // The launcher restarts a crashed actor from its checkpoint while it has
        // taken no policy since, and as a plain restart once it has: it must know.
        heartbeat.beat_now(env_steps, last_version);
        if cfg.checkpoint_every > 0 && version % cfg.checkpoint_every as u64 == 0 {
            ActorCheckpoint {
                task: task.name().into(),
                actor_id: cfg.actor_id,
                round: version as u32,
                next_seq: seq,
                collector: collector.snapshot()?,
            }
            .save(&cfg.checkpoint_dir)?;
            darl_learner::checkpoint::prune_actor(
                &cfg.checkpoint_dir,
                cfg.actor_id,
                cfg.keep_checkpoints,
            )?;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_actor_out_of_step_says_which_round_to_resume_at() {
        let msg = |resumed_from, version| {
            ActorError::OutOfStep {
                resumed_from,
                version,
            }
            .to_string()
        };
        // This host's actor missed the newest checkpoint the learner's host has.
        let m = msg(Some(20), 31);
        assert!(m.contains("resumed from its checkpoint of round 20"), "{m}");
        assert!(m.contains("the learner is at round 31"), "{m}");
        assert!(m.contains("`--resume-round 20`"), "{m}");
        // A host started afresh while the learner resumed, and the other way round.
        let m = msg(None, 31);
        assert!(
            m.contains("started afresh, but the learner is at round 31"),
            "{m}"
        );
        assert!(m.contains("all with `--resume`"), "{m}");
        let m = msg(Some(20), 1);
        assert!(m.contains("but the learner started afresh"), "{m}");
        assert!(!m.contains("--resume-round 20"), "{m}");
        // The learner's host resumed from an older checkpoint than this host.
        let m = msg(Some(30), 21);
        assert!(m.contains("`--resume-round 20`"), "{m}");
    }
}
