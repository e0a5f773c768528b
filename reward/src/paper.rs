//! Hyper-parameters from the paper's appendix tables, in one place.
//!
//! Table names are the captions of the paper's appendix ("Shared hyper-parameters for
//! GAIL variants and DARL", "g_steps and d_steps for GAIL variants and DARL",
//! "Particular hyper-parameters for DARL", "Particular hyper-parameters for GAIL",
//! "Particular hyper-parameters for AIRL-SA and AIRL-SO", "Particular
//! hyper-parameters for VAIL", "Values of η and the corresponding average transition
//! loss in DARL").

/// Discriminator learning rate, RMSProp (table "Shared hyper-parameters").
pub const DISCRIMINATOR_LR: f32 = 5e-4;
/// Transition-net learning rate, Adam (table "Particular hyper-parameters for DARL").
pub const TRANSITION_LR: f32 = 1e-3;
/// Transition training mini-batch (table "Particular hyper-parameters for DARL").
pub const TRANSITION_BATCH: usize = 512;
/// Transition update steps per iteration (table "Particular hyper-parameters for DARL").
pub const TRANSITION_STEPS: usize = 50;
/// Maximum output `c` of a normalized member (Eq. 10; table "Particular
/// hyper-parameters for DARL").
pub const CLIP_C: f32 = 0.5;
/// `Dim(Z_s)` (table "Particular hyper-parameters for DARL").
pub const STATE_EMBED_DIM: usize = 32;
/// `Dim(Z_a)` (table "Particular hyper-parameters for DARL").
pub const ACTION_EMBED_DIM: usize = 8;

/// Hidden widths of AIRL's reward net `g` and potential `h` (ReLU ×3, linear output;
/// table "Particular hyper-parameters for AIRL-SA and AIRL-SO").
pub const AIRL_HIDDEN: [usize; 3] = [128, 256, 128];
/// Hidden widths of VAIL's encoders `E^μ`, `E^σ` (ReLU, ReLU, linear output; table
/// "Particular hyper-parameters for VAIL").
pub const VAIL_HIDDEN: [usize; 2] = [256, 128];
/// VAIL's embedding width (table "Particular hyper-parameters for VAIL").
pub const VAIL_EMBED_DIM: usize = 128;
/// VAIL's information constraint `I_c` of the adaptive β (table "Particular
/// hyper-parameters for VAIL").
pub const VAIL_I_C: f32 = 0.5;
/// VAIL's dual step size `α_β` of `β ← max(0, β + α_β (E[KL] − I_c))`. The paper
/// does not give it; this is the value of Peng et al. (2019), the VAIL paper.
pub const VAIL_ALPHA_BETA: f32 = 1e-5;

/// Iterations of Algorithm 2 for every method: 100, or 200 for Humanoid (Section 6,
/// "The number of the training iterations is 100 (200 for Humanoid)").
pub fn iterations(task: &str) -> u32 {
    if task.eq_ignore_ascii_case("humanoid") {
        200
    } else {
        100
    }
}

/// Discriminator backup interval `H`: 1, or 10 for Humanoid (table "Particular
/// hyper-parameters for DARL").
pub fn backup_interval(task: &str) -> usize {
    if task.eq_ignore_ascii_case("humanoid") {
        10
    } else {
        1
    }
}

/// The MI weight η per task (table "Values of η and the corresponding average
/// transition loss"; Humanoid's 5e-4 is from the text below it). `None` for a task the
/// paper did not run.
pub fn eta(task: &str) -> Option<f32> {
    Some(match task.to_ascii_lowercase().as_str() {
        "ant" | "energylim-ant" => 0.1,
        "disable-ant" => 0.25,
        "halfcheetah" | "energylim-halfcheetah" => 0.02,
        "hopper" => 0.2,
        "walker2d" => 0.1,
        "energylim-hopper" | "energylim-walker2d" => 0.08,
        "humanoid" => 5e-4,
        _ => return None,
    })
}

/// The average transition loss `‖s' − s̃'‖² / Dim(s)` per task, raw state units
/// (the table "Values of η and the corresponding average transition loss"; the paper
/// finds `η × loss` nearly constant across tasks, 0.1-0.44). `None` for a task the
/// table does not list (Humanoid).
pub fn transition_loss(task: &str) -> Option<f32> {
    Some(match task.to_ascii_lowercase().as_str() {
        "ant" => 0.357,
        "energylim-ant" => 0.282,
        "disable-ant" => 0.389,
        "halfcheetah" => 16.415,
        "hopper" => 1.678,
        "walker2d" => 4.410,
        "energylim-halfcheetah" => 5.105,
        "energylim-hopper" => 1.318,
        "energylim-walker2d" => 4.399,
        _ => return None,
    })
}

/// Policy updates per iteration (table "g_steps and d_steps"): 10 for every method on
/// Humanoid and for DARL on energy-limited tasks, 5 for DARL elsewhere, 2 for the other
/// methods on energy-limited tasks, else 1. Every method but `darl` counts as one of
/// the table's "other GAIL variants".
pub fn g_steps(algo: &str, task: &str) -> usize {
    let task = task.to_ascii_lowercase();
    let energy = task.starts_with("energylim-");
    let darl = algo.eq_ignore_ascii_case("darl");
    match (task == "humanoid", darl, energy) {
        (true, _, _) => 10,
        (false, true, true) => 10,
        (false, true, false) => 5,
        (false, false, true) => 2,
        (false, false, false) => 1,
    }
}

/// Discriminator updates per iteration (table "g_steps and d_steps"): 2 for the
/// replay-buffer methods GAIL-B and GAIL-DAC, else 1.
pub fn d_steps(algo: &str) -> usize {
    match algo.to_ascii_lowercase().as_str() {
        "gail-b" | "gail-dac" => 2,
        _ => 1,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tables_as_printed() {
        assert_eq!(eta("hopper"), Some(0.2));
        assert_eq!(eta("halfcheetah"), Some(0.02));
        assert_eq!(eta("disable-ant"), Some(0.25));
        assert_eq!(eta("energylim-walker2d"), Some(0.08));
        assert_eq!(eta("pendulum"), None);
        assert_eq!(g_steps("darl", "hopper"), 5);
        assert_eq!(g_steps("darl", "energylim-hopper"), 10);
        assert_eq!(g_steps("gail", "energylim-hopper"), 2);
        assert_eq!(g_steps("gail-b", "walker2d"), 1);
        assert_eq!(g_steps("vail", "humanoid"), 10);
        assert_eq!((d_steps("gail-dac"), d_steps("darl")), (2, 1));
        assert_eq!(
            (backup_interval("humanoid"), backup_interval("ant")),
            (10, 1)
        );
    }
}
