//! Reward server: hosts a frozen discriminator ensemble. Filled in by the reward-server issue.
