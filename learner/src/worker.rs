//! The learner process's bus side: publishes each policy version, gathers one
//! chunk per actor for that version (older versions are counted and dropped,
//! duplicates too), and hands the assembled round to the same [`Ppo`] the
//! in-process path uses.

use crate::checkpoint::{LearnerCheckpoint, LearnerCheckpointRef};
use crate::error::LearnerError;
use crate::ppo::{Ppo, PpoConfig, PpoStats};
use crate::returns::{EpisodeReturns, RoundReturns};
use crate::reward_learner::{RewardLearner, RewardStats};
use crate::rollout::Rollout;
use crate::wire::{pack_policy, unpack_chunk};
use darl_protocol::bus::{self, Heartbeat, role, service};
use darl_sim::Task;
use iceoryx2::node::NodeWaitFailure;
use iceoryx2::port::update_connections::UpdateConnections;
use iceoryx2::prelude::*;
use serde::Serialize;
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// What the learner process needs to know.
#[derive(Debug, Clone)]
pub struct WorkerConfig {
    /// Robot task (robot and variant, e.g. `hopper`).
    pub task: Task,
    /// Actors that contribute to every round.
    pub n_actors: usize,
    /// Envs each actor steps (its share of the run's envs).
    pub envs_per_actor: usize,
    /// Steps per env per round.
    pub steps: usize,
    /// PPO rounds.
    pub rounds: u32,
    /// Random seed (envs, networks, samples).
    pub seed: u64,
    /// Bus prefix of the run.
    pub prefix: String,
    /// Bus root folder of the run.
    pub root: PathBuf,
    /// PPO hyper-parameters.
    pub ppo: PpoConfig,
    /// Checkpoint every this many rounds (0: never).
    pub checkpoint_every: u32,
    /// Checkpoint files kept, the newest (0: all).
    pub keep_checkpoints: u32,
    /// Where checkpoints go.
    pub checkpoint_dir: PathBuf,
    /// Continue from this checkpoint instead of starting fresh. Its reward learner is
    /// the caller's to move into [`run`]'s `reward` (cloning it would hold the memory
    /// buffer twice); `run` checks it against the task there.
    pub resume: Option<LearnerCheckpoint>,
    /// Train on the rewards of this reward-server service (on the run's bus) instead
    /// of the true reward: a fresh policy on a learned reward.
    pub reward_service: Option<String>,
}

/// One line of the learner's `metrics.jsonl`.
#[derive(Debug, Clone, Serialize)]
pub struct RoundLog {
    /// Round (= policy version). Written as `iteration`, the key of every metrics
    /// file and MCAP metrics schema recorded so far.
    #[serde(rename = "iteration")]
    pub round: u32,
    /// Env steps so far.
    pub env_steps: u64,
    /// Mean true return of the episodes that ended in this round (whole episodes:
    /// the actors track returns across rounds).
    pub train_return: Option<f64>,
    /// Their mean length.
    pub train_length: Option<f64>,
    /// How many ended.
    pub episodes: u64,
    /// Chunks of an older policy version that were dropped this round.
    pub stale_chunks: u64,
    /// Duplicate chunks (same actor, same version) that were dropped this round.
    pub duplicate_chunks: u64,
    /// Seconds waiting for chunks.
    pub gather_seconds: f64,
    /// Seconds after the gather: the reward, the PPO update and the reward learner's
    /// own update.
    pub update_seconds: f64,
    /// Of those, seconds getting this round's rewards: the reward server's answer to
    /// the round's one query, or the reward learner's relabelling (None on the true
    /// reward).
    pub reward_seconds: Option<f64>,
    /// Of those, seconds in `Ppo::update` (GAE, the policy and value epochs).
    pub ppo_seconds: f64,
    /// Seconds of bus work on the round's critical path (policy publish and transit,
    /// the slowest actor's packing and chunk transit, unpacking).
    pub bus_seconds: f64,
    /// Seconds of the whole round: publish, gather, update.
    pub round_seconds: f64,
    /// PPO statistics.
    pub ppo: PpoStats,
    /// Mean learned reward `r̂` of this round's samples (reward learning only).
    pub learned_reward: Option<f64>,
    /// Reward-learning statistics, on rounds that complete an iteration.
    pub reward: Option<RewardStats>,
    /// Episodes that ended this round, their returns under the true reward and under
    /// the reward PPO trained on (the learner's own count; equals the actors').
    pub returns: RoundReturns,
}

/// Runs all rounds; `on_round` sees each log line. Returns the trained PPO state.
/// With a `reward` learner, PPO trains on its learned reward (relabelled before each
/// update) and the learner is updated after each round. SIGINT/SIGTERM end the run
/// with [`LearnerError::Interrupted`] (checkpoints and metrics so far stay).
pub fn run(
    cfg: &WorkerConfig,
    mut reward: Option<&mut RewardLearner>,
    mut on_round: impl FnMut(&RoundLog),
) -> Result<Ppo, LearnerError> {
    let task = cfg.task;
    let (od, ad) = (task.obs_dim(), task.act_dim());
    let n_envs = cfg.n_actors * cfg.envs_per_actor;
    let mut episode_returns = match &cfg.resume {
        Some(c) => c.returns.clone(),
        None => EpisodeReturns::new(n_envs),
    };
    let (mut ppo, first_round, mut env_steps) = match &cfg.resume {
        Some(c) => {
            if c.task != task.name()
                || c.n_actors != cfg.n_actors
                || c.envs_per_actor != cfg.envs_per_actor
                || c.steps != cfg.steps
            {
                return Err(LearnerError::Mismatch(format!(
                    "checkpoint of round {} is for {} x {} envs x {} steps of {}, this run is {} x {} x {} of {task}",
                    c.round,
                    c.n_actors,
                    c.envs_per_actor,
                    c.steps,
                    c.task,
                    cfg.n_actors,
                    cfg.envs_per_actor,
                    cfg.steps
                )));
            }
            // The file's checksum holds; its contents must fit this run too.
            c.ppo.check(od, ad)?;
            c.returns.check(n_envs)?;
            // The checkpoint's reward learner, moved out of it by the caller.
            if let Some(r) = reward.as_deref() {
                r.check(cfg.task)?;
            }
            tracing::info!(round = c.round, "resuming from checkpoint");
            (Ppo::from_state(c.ppo.clone()), c.round + 1, c.env_steps)
        }
        None => (Ppo::new(cfg.ppo.clone(), od, ad, cfg.seed)?, 1, 0),
    };
    let node = bus::node(&cfg.prefix, &cfg.root)?;
    let policy_pub = bus::open_policy(&node)?
        .publisher_builder()
        .initial_max_slice_len(1 << 16)
        .allocation_strategy(AllocationStrategy::PowerOfTwo)
        .create()
        .map_err(bus::ipc("policy publisher"))?;
    let control_pub = bus::open_control(&node)?
        .publisher_builder()
        .create()
        .map_err(bus::ipc("control publisher"))?;
    let traj_sub = bus::open_trajectory(&node)?
        .subscriber_builder()
        .create()
        .map_err(bus::ipc("trajectory subscriber"))?;
    let policy_notifier = bus::open_event(&node, service::POLICY_EVENT)?
        .notifier_builder()
        .create()
        .map_err(bus::ipc("policy notifier"))?;
    let traj_listener = bus::open_event(&node, service::TRAJECTORY_EVENT)?
        .listener_builder()
        .create()
        .map_err(bus::ipc("trajectory listener"))?;
    let metrics_pub = bus::open_metrics(&node)?
        .publisher_builder()
        .initial_max_slice_len(4096)
        .allocation_strategy(AllocationStrategy::PowerOfTwo)
        .create()
        .map_err(bus::ipc("metrics publisher"))?;
    let mut heartbeat = Heartbeat::new(&node, role::LEARNER, Duration::from_secs(1))?;
    let mut reward_client = match &cfg.reward_service {
        Some(name) => Some(
            darl_reward_server::RewardClient::connect(
                name,
                Some((cfg.prefix.clone(), cfg.root.clone())),
                // A round's query is 10,000 pairs times every member (GAIL-E: hundreds);
                // on a busy machine that takes far longer than an interactive client
                // would wait, and failing the run would waste it.
                Duration::from_secs(600),
            )
            .map_err(|e| LearnerError::Mismatch(format!("reward service {name}: {e}")))?,
        ),
        None => None,
    };
    let mut served = Vec::new();
    let mut true_rewards = Vec::new();

    let mut ro = Rollout::default();
    let mut payload = Vec::new();
    for round in first_round..=cfg.rounds {
        let version = round as u64;
        let t_pub = Instant::now();
        let mut h = pack_policy(&ppo.agent, version, &mut payload)?;
        let mut sample = policy_pub
            .loan_slice_uninit(payload.len())
            .map_err(bus::ipc("policy loan"))?;
        h.sent_unix_ns = bus::unix_ns();
        *sample.user_header_mut() = h;
        sample
            .write_from_slice(&payload)
            .send()
            .map_err(bus::ipc("policy send"))?;
        // The wake-up is on the actors' side of the clock (their `policy_bus_ns` runs
        // from `sent_unix_ns`): waking them may deschedule this thread on a busy
        // machine, which delays nothing, so it is not counted here.
        let publish_seconds = t_pub.elapsed().as_secs_f64();
        policy_notifier
            .notify()
            .map_err(bus::ipc("policy notify"))?;
        // Bus time on this round's critical path: the slowest actor's policy transit,
        // packing and chunk transit, plus the learner's publish and unpacking.
        let (mut actor_bus_max, mut unpack_seconds) = (0.0f64, 0.0f64);

        ro.resize(cfg.steps, n_envs, od, ad);
        let mut got = vec![false; cfg.n_actors];
        let (mut stale, mut dup) = (0u64, 0u64);
        let (mut episodes, mut return_sum, mut length_sum) = (0u64, 0.0f64, 0u64);
        let t0 = Instant::now();
        let mut last_warn = Instant::now();
        while got.iter().any(|g| !g) {
            heartbeat.beat(env_steps, version);
            if let Err(NodeWaitFailure::TerminationRequest | NodeWaitFailure::Interrupt) =
                node.wait(Duration::ZERO)
            {
                tracing::warn!(round, "signal: stopping early");
                return Err(LearnerError::Interrupted { round });
            }
            // A subscriber that joined after the send (a restarted actor) gets the
            // kept policy only when the publisher updates its connections.
            policy_pub
                .update_connections()
                .map_err(bus::ipc("policy connections"))?;
            let mut any = false;
            while let Some(s) = traj_sub.receive().map_err(bus::ipc("trajectory receive"))? {
                any = true;
                let ch = *s.user_header();
                let id = ch.actor_id as usize;
                if ch.policy_version != version {
                    stale += 1;
                    tracing::debug!(
                        round,
                        actor = id,
                        version = ch.policy_version,
                        "stale chunk dropped"
                    );
                    continue;
                }
                if id >= cfg.n_actors || got[id] {
                    dup += 1;
                    tracing::warn!(
                        round,
                        actor = id,
                        "duplicate or unknown actor chunk dropped"
                    );
                    continue;
                }
                if ch.env_count as usize != cfg.envs_per_actor
                    || ch.obs_dim as usize != od
                    || ch.act_dim as usize != ad
                {
                    return Err(LearnerError::Mismatch(format!(
                        "chunk from actor {id} has shape {ch:?}, the run expects {} envs of {task}",
                        cfg.envs_per_actor
                    )));
                }
                let transit_ns = bus::unix_ns().saturating_sub(ch.sent_unix_ns);
                let t_unpack = Instant::now();
                unpack_chunk(
                    &ch,
                    s.payload(),
                    &ppo.agent.obs_norm,
                    id * cfg.envs_per_actor,
                    &mut ro,
                )?;
                unpack_seconds += t_unpack.elapsed().as_secs_f64();
                let actor_ns = ch.policy_bus_ns + ch.pack_ns + transit_ns;
                tracing::debug!(
                    actor = id,
                    policy_us = ch.policy_bus_ns / 1000,
                    pack_us = ch.pack_ns / 1000,
                    transit_us = transit_ns / 1000,
                    "chunk bus time"
                );
                actor_bus_max = actor_bus_max.max(actor_ns as f64 * 1e-9);
                episodes += ch.finished_episodes;
                return_sum += ch.finished_return_sum;
                length_sum += ch.finished_length_sum;
                got[id] = true;
            }
            if !any {
                let _ = traj_listener.timed_wait(|_| {}, Duration::from_millis(100));
            }
            if last_warn.elapsed() > Duration::from_secs(10) {
                let missing: Vec<usize> = got
                    .iter()
                    .enumerate()
                    .filter(|(_, g)| !**g)
                    .map(|(i, _)| i)
                    .collect();
                tracing::warn!(round, ?missing, "still waiting for actors");
                last_warn = Instant::now();
            }
        }
        let gather = t0.elapsed().as_secs_f64();
        tracing::debug!(
            round,
            publish_ms = publish_seconds * 1e3,
            actor_bus_ms = actor_bus_max * 1e3,
            unpack_ms = unpack_seconds * 1e3,
            "bus time"
        );
        let t1 = Instant::now();
        true_rewards.clone_from(&ro.rewards);
        let t_reward = Instant::now();
        let learned_reward = match (reward.as_deref_mut(), reward_client.as_mut()) {
            (Some(r), _) => Some(r.relabel(&mut ro)?),
            (None, Some(c)) => {
                // A frozen reward from the server: one batched query per round.
                c.rewards(&ro.obs, &ro.actions, od, ad, &mut served)
                    .map_err(|e| LearnerError::Mismatch(format!("reward server: {e}")))?;
                ro.rewards.copy_from_slice(&served);
                Some(served.iter().map(|&r| r as f64).sum::<f64>() / served.len().max(1) as f64)
            }
            (None, None) => None,
        };
        let reward_seconds = learned_reward.map(|_| t_reward.elapsed().as_secs_f64());
        let returns = episode_returns.observe(&ro, &true_rewards, &ro.rewards);
        let t_ppo = Instant::now();
        let stats = ppo.update(&ro);
        let ppo_seconds = t_ppo.elapsed().as_secs_f64();
        let reward_stats = match reward.as_deref_mut() {
            Some(r) => r.after_round(&ro, &ppo.agent)?,
            None => None,
        };
        env_steps += ro.len() as u64;
        let log = RoundLog {
            round,
            env_steps,
            train_return: (episodes > 0).then(|| return_sum / episodes as f64),
            train_length: (episodes > 0).then(|| length_sum as f64 / episodes as f64),
            episodes,
            stale_chunks: stale,
            duplicate_chunks: dup,
            gather_seconds: gather,
            update_seconds: t1.elapsed().as_secs_f64(),
            reward_seconds,
            ppo_seconds,
            bus_seconds: publish_seconds + actor_bus_max + unpack_seconds,
            round_seconds: t_pub.elapsed().as_secs_f64(),
            ppo: stats,
            learned_reward,
            reward: reward_stats,
            returns,
        };
        heartbeat.beat(env_steps, version);
        bus::publish_json(&metrics_pub, role::LEARNER, &log)?;
        // The round's metrics before its checkpoint: a run stopped as the checkpoint
        // is written must not resume from it with the round's line missing.
        on_round(&log);
        if cfg.checkpoint_every > 0 && round % cfg.checkpoint_every == 0 {
            let c = LearnerCheckpointRef {
                task: task.name(),
                round,
                env_steps,
                n_actors: cfg.n_actors,
                envs_per_actor: cfg.envs_per_actor,
                steps: cfg.steps,
                ppo: &ppo.state(),
                reward: reward.as_deref(),
                returns: &episode_returns,
            };
            let p = c.save(&cfg.checkpoint_dir)?;
            crate::checkpoint::prune_learner(&cfg.checkpoint_dir, cfg.keep_checkpoints)?;
            tracing::info!(round, path = %p.display(), "checkpoint written");
        }
    }
    // Tell the actors we are done.
    bus::send_stop(&control_pub)?;
    policy_notifier
        .notify()
        .map_err(bus::ipc("policy notify"))?;
    Ok(ppo)
}
