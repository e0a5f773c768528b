//! The reward-learning methods by name, and what distinguishes them.

use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// A reward-learning method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Algo {
    /// The paper's method: encoders with the MI penalty, historical ensemble.
    Darl,
    /// GAIL with a plain discriminator on the current batch.
    Gail,
    /// GAIL on a replay buffer of all generated data.
    GailB,
    /// GAIL-B plus absorbing states.
    GailDac,
    /// GAIL with DARL's historical ensemble, no MI loss.
    GailE,
    /// Variational discriminator bottleneck.
    Vail,
    /// AIRL with a state-action reward g(s, a).
    AirlSa,
    /// AIRL with a state-only reward g(s).
    AirlSo,
}

impl Algo {
    /// Every method, in the order of the paper's tables.
    pub const ALL: [Algo; 8] = [
        Algo::Darl,
        Algo::Gail,
        Algo::GailB,
        Algo::GailDac,
        Algo::GailE,
        Algo::Vail,
        Algo::AirlSa,
        Algo::AirlSo,
    ];

    /// The command-line name.
    pub fn name(self) -> &'static str {
        match self {
            Algo::Darl => "darl",
            Algo::Gail => "gail",
            Algo::GailB => "gail-b",
            Algo::GailDac => "gail-dac",
            Algo::GailE => "gail-e",
            Algo::Vail => "vail",
            Algo::AirlSa => "airl-sa",
            Algo::AirlSo => "airl-so",
        }
    }

    /// Whether it snapshots a historical ensemble (exported with Eq. 8-11).
    pub fn uses_ensemble(self) -> bool {
        matches!(self, Algo::Darl | Algo::GailE)
    }

    /// Whether its discriminator trains on the replay buffer instead of the batch.
    pub fn uses_replay(self) -> bool {
        matches!(self, Algo::GailB | Algo::GailDac)
    }
}

impl fmt::Display for Algo {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Algo {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        Algo::ALL
            .into_iter()
            .find(|a| a.name().eq_ignore_ascii_case(s))
            .ok_or_else(|| {
                let names: Vec<&str> = Algo::ALL.iter().map(|a| a.name()).collect();
                format!("unknown algo '{s}': expected one of {}", names.join(", "))
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_unknown_names_are_refused() {
        for a in Algo::ALL {
            assert_eq!(a.name().parse::<Algo>(), Ok(a));
        }
        let err = "gial".parse::<Algo>().expect_err("unknown");
        assert!(
            err.contains("unknown algo 'gial'") && err.contains("darl"),
            "{err}"
        );
    }
}
