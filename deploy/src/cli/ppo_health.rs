//! `darl ppo-health`.

use super::print_json;
use anyhow::Result;
use std::path::PathBuf;

/// Arguments of `darl ppo-health`.
#[derive(Debug, clap::Args)]
pub struct PpoHealthArgs {
    /// Run folders with a learner's metrics.jsonl, each `label=folder` or just `folder`
    /// (labelled by its name).
    #[arg(required = true)]
    pub runs: Vec<String>,
    /// Rounds per window.
    #[arg(long, default_value_t = 100)]
    pub window: usize,
    /// Title of the picture.
    #[arg(long, default_value = "PPO's updates over the runs")]
    pub title: String,
    /// Folder of ppo-health.json and ppo-health.png.
    #[arg(long, default_value = "results/ppo-health")]
    pub out: PathBuf,
}

impl PpoHealthArgs {
    /// Runs the command; the last line is a JSON summary: per run its rounds, the
    /// first and last windows' median KL and mean entropy, and its largest KL.
    pub fn run(self, _command_line: &str) -> Result<()> {
        let runs = self
            .runs
            .iter()
            .map(|s| crate::ppo_health::labelled(s))
            .collect();
        let health = crate::ppo_health::run(&crate::ppo_health::Config {
            runs,
            window: self.window,
            out: self.out.clone(),
            title: self.title,
        })?;
        let summary: Vec<_> = health
            .iter()
            .map(|h| {
                let (first, last) = (h.windows.first(), h.windows.last());
                serde_json::json!({
                    "label": h.label, "rounds": h.rounds,
                    "median_kl_first": first.and_then(|w| w.median_kl),
                    "median_kl_last": last.and_then(|w| w.median_kl),
                    "entropy_first": first.and_then(|w| w.mean_entropy),
                    "entropy_last": last.and_then(|w| w.mean_entropy),
                    "max_kl": h.max_kl(),
                })
            })
            .collect();
        print_json(&serde_json::json!({ "out": self.out, "runs": summary }))
    }
}
