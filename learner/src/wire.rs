//! Packing the learner's types into bus payloads and back (layouts in
//! `darl_protocol::bus`). Plain slice copies: nothing is serialized.

use crate::agent::Agent;
use crate::error::LearnerError;
use crate::rollout::Rollout;
use darl_nn::{GaussianPolicy, Mlp, RunningNorm};
use darl_protocol::bus::{
    MAX_HIDDEN, PolicyHeader, TrajectoryHeader, TrajectoryLayout, WIRE_VERSION, check_version,
    service,
};

fn bad(service: &'static str, why: String) -> LearnerError {
    LearnerError::Bus(darl_protocol::bus::BusError::BadMessage { service, why })
}

/// The policy message of `agent` at `version`: header and payload.
pub fn pack_policy(
    agent: &Agent,
    version: u64,
    out: &mut Vec<f32>,
) -> Result<PolicyHeader, LearnerError> {
    let net = &agent.policy.net;
    let sizes = net.sizes();
    let hidden = &sizes[1..sizes.len() - 1];
    if hidden.len() > MAX_HIDDEN {
        return Err(LearnerError::Mismatch(format!(
            "a policy message carries at most {MAX_HIDDEN} hidden layers"
        )));
    }
    let mut h = PolicyHeader {
        wire_version: WIRE_VERSION,
        obs_dim: sizes[0] as u32,
        act_dim: agent.policy.act_dim() as u32,
        n_hidden: hidden.len() as u32,
        policy_version: version,
        n_params: net.n_params() as u64,
        ..Default::default()
    };
    for (slot, &w) in h.hidden.iter_mut().zip(hidden) {
        *slot = w as u32;
    }
    out.clear();
    out.extend_from_slice(net.params());
    out.extend_from_slice(&agent.policy.log_std);
    out.extend(agent.obs_norm.mean().iter().map(|&m| m as f32));
    out.extend(agent.obs_norm.var().iter().map(|&v| v as f32));
    Ok(h)
}

/// Rebuilds the policy and normalizer of a policy message, checking every dimension.
pub fn unpack_policy(
    h: &PolicyHeader,
    payload: &[f32],
) -> Result<(GaussianPolicy, RunningNorm), LearnerError> {
    check_version(service::POLICY, h.wire_version)?;
    let (od, ad) = (h.obs_dim as usize, h.act_dim as usize);
    if h.n_hidden as usize > MAX_HIDDEN || od == 0 || ad == 0 {
        return Err(bad(service::POLICY, format!("implausible header {h:?}")));
    }
    if payload.len() != h.payload_len() {
        return Err(bad(
            service::POLICY,
            format!(
                "payload has {} floats, header says {}",
                payload.len(),
                h.payload_len()
            ),
        ));
    }
    let hidden: Vec<usize> = h.hidden[..h.n_hidden as usize]
        .iter()
        .map(|&w| w as usize)
        .collect();
    // The widths must fit the parameters sent before a network of them is allocated
    // (the payload's length is checked above, so this bounds the allocation).
    let np = h.n_params as usize;
    let sizes: Vec<usize> = [od]
        .into_iter()
        .chain(hidden.iter().copied())
        .chain([ad])
        .collect();
    if Mlp::param_count(&sizes) != Some(np) {
        return Err(bad(
            service::POLICY,
            format!(
                "{np} parameters for layers {sizes:?}, expected {}",
                Mlp::param_count(&sizes)
                    .map_or("more than fit in memory".into(), |n| n.to_string())
            ),
        ));
    }
    // Weights are overwritten below; the generator only fills the fresh network.
    let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(0);
    let mut policy = GaussianPolicy::new(od, ad, &hidden, 0.0, &mut rng)?;
    policy.net.params_mut().copy_from_slice(&payload[..np]);
    policy.log_std.copy_from_slice(&payload[np..np + ad]);
    let mean = payload[np + ad..np + ad + od]
        .iter()
        .map(|&v| v as f64)
        .collect();
    let var = payload[np + ad + od..].iter().map(|&v| v as f64).collect();
    Ok((policy, RunningNorm::from_stats(mean, var, 1.0)))
}

/// The header of a chunk holding all of `ro` (one actor's envs).
#[allow(clippy::too_many_arguments)] // one argument per header field the caller knows
pub fn chunk_header(
    ro: &Rollout,
    obs_dim: usize,
    act_dim: usize,
    params_dim: usize,
    actor_id: u32,
    env_begin: u32,
    version: u64,
    seq: u64,
) -> TrajectoryHeader {
    TrajectoryHeader {
        wire_version: WIRE_VERSION,
        actor_id,
        env_begin,
        env_count: ro.n_envs as u32,
        steps: ro.steps as u32,
        obs_dim: obs_dim as u32,
        act_dim: act_dim as u32,
        params_dim: params_dim as u32,
        policy_version: version,
        seq,
        ..Default::default()
    }
}

/// Writes `ro` and each env's dynamics parameters (`[E, P]`) into a chunk payload.
pub fn pack_chunk(h: &TrajectoryHeader, ro: &Rollout, params: &[f32], out: &mut [f32]) {
    let l = TrajectoryLayout::new(h);
    let flag = |b: &bool| if *b { 1.0 } else { 0.0 };
    out[l.params..l.obs].copy_from_slice(params);
    out[l.obs..l.actions].copy_from_slice(&ro.obs);
    out[l.actions..l.logp].copy_from_slice(&ro.actions);
    out[l.logp..l.reward].copy_from_slice(&ro.logp);
    out[l.reward..l.terminated].copy_from_slice(&ro.rewards);
    for (o, t) in out[l.terminated..l.truncated]
        .iter_mut()
        .zip(&ro.terminated)
    {
        *o = flag(t);
    }
    for ((o, d), t) in out[l.truncated..l.next_obs]
        .iter_mut()
        .zip(&ro.done)
        .zip(&ro.terminated)
    {
        *o = flag(&(*d && !*t));
    }
    out[l.next_obs..l.len].copy_from_slice(&ro.next_obs);
}

/// Copies a chunk into columns `col..col + env_count` of `ro` (an `[T, N]` rollout
/// already sized by [`Rollout::resize`]); `obs_norm` re-derives the normalized
/// observations the policy saw. Returns the chunk's dynamics parameters `[E, P]`.
pub fn unpack_chunk<'p>(
    h: &TrajectoryHeader,
    payload: &'p [f32],
    obs_norm: &RunningNorm,
    col: usize,
    ro: &mut Rollout,
) -> Result<&'p [f32], LearnerError> {
    check_version(service::TRAJECTORY, h.wire_version)?;
    let l = TrajectoryLayout::new(h);
    if payload.len() != l.len {
        return Err(bad(
            service::TRAJECTORY,
            format!(
                "payload has {} floats, header says {}",
                payload.len(),
                l.len
            ),
        ));
    }
    let (t, e, od, ad) = (
        h.steps as usize,
        h.env_count as usize,
        h.obs_dim as usize,
        h.act_dim as usize,
    );
    if t != ro.steps || col + e > ro.n_envs || od * ro.n_envs * ro.steps != ro.obs.len() {
        return Err(bad(
            service::TRAJECTORY,
            format!(
                "chunk [{t} steps, envs {col}..{}] does not fit the round [{} steps, {} envs]",
                col + e,
                ro.steps,
                ro.n_envs
            ),
        ));
    }
    let n = ro.n_envs;
    let mut norm = vec![0.0; od];
    for s in 0..t {
        for j in 0..e {
            let (src, dst) = (s * e + j, s * n + col + j);
            let obs = &payload[l.obs + src * od..l.obs + (src + 1) * od];
            ro.obs[dst * od..(dst + 1) * od].copy_from_slice(obs);
            obs_norm.normalize(obs, &mut norm);
            ro.obs_norm[dst * od..(dst + 1) * od].copy_from_slice(&norm);
            ro.next_obs[dst * od..(dst + 1) * od]
                .copy_from_slice(&payload[l.next_obs + src * od..l.next_obs + (src + 1) * od]);
            ro.actions[dst * ad..(dst + 1) * ad]
                .copy_from_slice(&payload[l.actions + src * ad..l.actions + (src + 1) * ad]);
            ro.logp[dst] = payload[l.logp + src];
            ro.rewards[dst] = payload[l.reward + src];
            let term = payload[l.terminated + src] != 0.0;
            ro.terminated[dst] = term;
            ro.done[dst] = term || payload[l.truncated + src] != 0.0;
        }
    }
    Ok(&payload[l.params..l.obs])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rollout::Collector;
    use darl_sim::{DynamicsParams, Task, VecEnv};
    use rand::SeedableRng;

    #[test]
    fn policy_round_trips() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
        let mut agent = Agent::new(11, 3, &[16, 8], -0.5, &mut rng).expect("valid");
        agent.obs_norm.update(&[1.0; 22]);
        let mut payload = Vec::new();
        let h = pack_policy(&agent, 7, &mut payload).expect("pack");
        assert_eq!(payload.len(), h.payload_len());
        let (pol, norm) = unpack_policy(&h, &payload).expect("unpack");
        assert_eq!(pol, agent.policy);
        assert!((norm.mean()[0] - agent.obs_norm.mean()[0]).abs() < 1e-6);
        assert!(unpack_policy(&h, &payload[1..]).is_err());
        assert!(
            unpack_policy(
                &PolicyHeader {
                    wire_version: 99,
                    ..h
                },
                &payload
            )
            .is_err()
        );
    }

    #[test]
    fn a_policy_header_with_widths_its_parameters_cannot_fill_is_refused() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
        let agent = Agent::new(11, 3, &[16, 8], -0.5, &mut rng).expect("valid");
        let mut payload = Vec::new();
        let h = pack_policy(&agent, 7, &mut payload).expect("pack");
        // Widths of 2^31 would allocate 2^62 floats before the old count check.
        let wide = PolicyHeader {
            hidden: [1 << 31, 1 << 31, 0, 0],
            ..h
        };
        assert!(unpack_policy(&wide, &payload).is_err());
        let other = PolicyHeader {
            hidden: [16, 9, 0, 0],
            ..h
        };
        assert!(unpack_policy(&other, &payload).is_err());
    }

    #[test]
    fn chunks_reassemble_the_rollout_they_came_from() {
        let task: Task = "hopper".parse().expect("known");
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        let agent = Agent::new(11, 3, &[8], -0.5, &mut rng).expect("valid");
        let mut c = Collector::new(
            VecEnv::from_params(task, &vec![DynamicsParams::default(); 4]).expect("venv"),
            3,
        )
        .expect("collector");
        let mut whole = Rollout::default();
        c.collect(&agent.policy, &agent.obs_norm, 30, &mut whole)
            .expect("collect");
        // Split the 4 envs into two "actors" of 2 envs and reassemble.
        let mut joined = Rollout::default();
        joined.resize(30, 4, 11, 3);
        for (actor, cols) in [(0u32, 0..2usize), (1, 2..4)] {
            let mut part = Rollout::default();
            part.resize(30, 2, 11, 3);
            for s in 0..30 {
                for (j, i) in cols.clone().enumerate() {
                    let (src, dst) = (s * 4 + i, s * 2 + j);
                    part.obs[dst * 11..(dst + 1) * 11]
                        .copy_from_slice(&whole.obs[src * 11..(src + 1) * 11]);
                    part.next_obs[dst * 11..(dst + 1) * 11]
                        .copy_from_slice(&whole.next_obs[src * 11..(src + 1) * 11]);
                    part.actions[dst * 3..(dst + 1) * 3]
                        .copy_from_slice(&whole.actions[src * 3..(src + 1) * 3]);
                    part.logp[dst] = whole.logp[src];
                    part.rewards[dst] = whole.rewards[src];
                    part.terminated[dst] = whole.terminated[src];
                    part.done[dst] = whole.done[src];
                }
            }
            let h = chunk_header(&part, 11, 3, 6, actor, cols.start as u32, 5, 0);
            let mut payload = vec![0.0; TrajectoryLayout::new(&h).len];
            let params = vec![actor as f32; 2 * 6];
            pack_chunk(&h, &part, &params, &mut payload);
            let back = unpack_chunk(&h, &payload, &agent.obs_norm, cols.start, &mut joined)
                .expect("unpack");
            assert_eq!(back, &params[..]);
        }
        assert_eq!(joined.obs, whole.obs);
        assert_eq!(joined.obs_norm, whole.obs_norm);
        assert_eq!(joined.next_obs, whole.next_obs);
        assert_eq!(joined.actions, whole.actions);
        assert_eq!(joined.logp, whole.logp);
        assert_eq!(joined.rewards, whole.rewards);
        assert_eq!(joined.terminated, whole.terminated);
        assert_eq!(joined.done, whole.done);
        assert!(
            whole.done.iter().any(|&d| d),
            "want at least one episode end in the test data"
        );
    }
}
