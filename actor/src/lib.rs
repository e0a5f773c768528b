//! Rollout actor: steps a vector of envs and publishes trajectories. Filled in by the bus issue.
