//! Learner: PPO and the DARL reward learner. Filled in by later issues.
