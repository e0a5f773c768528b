//! Neural-network core (MLPs, optimizers, policy heads). Filled in by the NN/PPO issue.
