//! The paper's published results that our reports stand beside (MuJoCo v2 robots).

/// Table 1 ("Reward consistency ± standard error in transferred environments", the
/// changed dynamics parameter is gravity): `(RC, standard error)` of `method` on
/// `task`, in the table's column order darl, gail, gail-b, gail-dac, gail-e, vail,
/// airl-sa, airl-so.
pub fn table1_rc(task: &str, method: &str) -> Option<(f64, f64)> {
    const METHODS: [&str; 8] = [
        "darl", "gail", "gail-b", "gail-dac", "gail-e", "vail", "airl-sa", "airl-so",
    ];
    let row: [(f64, f64); 8] = match task {
        "ant" => [
            (0.97, 0.00),
            (0.51, 0.09),
            (0.39, 0.11),
            (0.55, 0.10),
            (0.88, 0.02),
            (0.43, 0.04),
            (0.38, 0.04),
            (0.50, 0.04),
        ],
        "halfcheetah" => [
            (0.96, 0.01),
            (0.50, 0.11),
            (0.74, 0.11),
            (0.90, 0.01),
            (0.76, 0.09),
            (0.88, 0.01),
            (0.38, 0.02),
            (0.35, 0.05),
        ],
        "hopper" => [
            (0.94, 0.01),
            (0.83, 0.06),
            (0.78, 0.04),
            (0.88, 0.02),
            (0.87, 0.02),
            (0.94, 0.01),
            (0.66, 0.06),
            (0.57, 0.03),
        ],
        "walker2d" => [
            (0.94, 0.01),
            (0.91, 0.02),
            (0.93, 0.02),
            (0.93, 0.01),
            (0.87, 0.01),
            (0.86, 0.02),
            (0.64, 0.06),
            (0.72, 0.06),
        ],
        "humanoid" => [
            (0.92, 0.01),
            (0.88, 0.01),
            (0.89, 0.01),
            (0.88, 0.02),
            (0.58, 0.03),
            (0.44, 0.04),
            (0.88, 0.02),
            (0.87, 0.01),
        ],
        _ => return None,
    };
    METHODS.iter().position(|m| *m == method).map(|i| row[i])
}

/// The table "Return ± standard error of the learned policy via AIL in original
/// environments" (MuJoCo v2, six seeds): the reward-learning run's own policy,
/// `(return, standard error)` of `method` on `task`, and the paper's expert. GAIL-E
/// is not in it.
pub fn learner_return(task: &str, method: &str) -> Option<(f64, f64)> {
    const METHODS: [&str; 7] = [
        "darl", "gail-dac", "vail", "gail-b", "gail", "airl-so", "airl-sa",
    ];
    let row: [(f64, f64); 7] = match task {
        "ant" => [
            (3202.0, 16.0),
            (2462.0, 230.0),
            (3132.0, 133.0),
            (2379.0, 200.0),
            (3030.0, 44.0),
            (2809.0, 20.0),
            (3046.0, 54.0),
        ],
        "halfcheetah" => [
            (4163.0, 203.0),
            (3656.0, 542.0),
            (4745.0, 188.0),
            (4216.0, 341.0),
            (4496.0, 116.0),
            (3472.0, 300.0),
            (4048.0, 81.0),
        ],
        "hopper" => [
            (3057.0, 65.0),
            (2882.0, 152.0),
            (3109.0, 21.0),
            (2767.0, 324.0),
            (3052.0, 210.0),
            (2186.0, 311.0),
            (2602.0, 426.0),
        ],
        "walker2d" => [
            (2566.0, 327.0),
            (3151.0, 445.0),
            (3948.0, 98.0),
            (4133.0, 97.0),
            (3365.0, 446.0),
            (3010.0, 325.0),
            (3200.0, 54.0),
        ],
        "humanoid" => [
            (5620.0, 906.0),
            (5907.0, 194.0),
            (5770.0, 426.0),
            (6009.0, 220.0),
            (6203.0, 121.0),
            (381.0, 34.0),
            (374.0, 45.0),
        ],
        _ => return None,
    };
    METHODS.iter().position(|m| *m == method).map(|i| row[i])
}

/// The paper's expert return on `task` (the same table's last column).
pub fn expert_return(task: &str) -> Option<f64> {
    Some(match task {
        "ant" => 2958.0,
        "halfcheetah" => 3930.0,
        "hopper" => 3316.0,
        "walker2d" => 3272.0,
        "humanoid" => 6624.0,
        _ => return None,
    })
}

/// Table 1's claim: DARL's RC is at least this on every robot (Section 6.4: "In
/// all environments, DARL can guide the agent correctly with a probability of at
/// least 92%").
pub const TABLE1_DARL_MIN_RC: f64 = 0.92;

/// Which of the paper's return figures a return grid stands beside.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Figure {
    /// Fig. 3: the 16 tasks of Hopper, HalfCheetah, Walker2d and Ant.
    #[default]
    Fig3,
    /// The Humanoid figure (`fig_hard_task_humanoid`) and its consistency table
    /// (`tab_consistency_humanoid`): the four settings of Humanoid.
    Humanoid,
}

/// One count of a figure's text, as `(holds, of)` with what it stands on (None
/// where the text gives no count).
pub type Count = (Option<(usize, usize)>, &'static str);

/// What a figure's text claims, claim by claim (the order of the grid report's lines).
#[derive(Debug, Clone, Copy)]
pub struct FigureClaims {
    /// DARL is the best learned reward.
    pub best_learned: Count,
    /// DARL has the highest return but for the oracle's (the transferred policy included).
    pub best_all: Count,
    /// The same, in the tasks with a dynamics change.
    pub best_under_transfer: Count,
    /// DARL is above the transferred policy.
    pub above_transferred: Count,
    /// DARL is above the transferred policy by more than two combined standard errors.
    pub above_transferred_2se: Count,
    /// DARL's RC is at least [`TABLE1_DARL_MIN_RC`] (the figure's consistency table).
    pub darl_min_rc: Option<Count>,
}

const RIVALS: &str = "against more rivals than ours: f-IRL, MCE-IRL and IQ-Learn too";

impl Figure {
    /// The figure's claims (Section 6.5 for Fig. 3, Section 6.6 for Humanoid).
    pub fn claims(self) -> FigureClaims {
        match self {
            // "DARL obtains the highest return (except for oracle) in 15 out of 16
            // tasks ... the highest scores in all of the 12 tasks with dynamics
            // transfer ... significantly superior to transferred_policy in 14/16".
            Figure::Fig3 => FigureClaims {
                best_learned: (
                    Some((15, 16)),
                    "stated for the next line's claim, against more rivals than ours: f-IRL, \
                     MCE-IRL and IQ-Learn too",
                ),
                best_all: (Some((15, 16)), RIVALS),
                best_under_transfer: (Some((12, 12)), RIVALS),
                above_transferred: (None, "it counts the significant cases only: next line"),
                above_transferred_2se: (
                    Some((14, 16)),
                    "by its significance test; two standard errors are our stand-in",
                ),
                darl_min_rc: None,
            },
            // "DARL achieves or exceeds the performance of existing AIL/IRL algorithms in
            // all four scenarios ... where the dynamics are unchanged or only dof_damping
            // is changed, DARL does not outperform the transferred_policy ... where both
            // are changed, DARL surpasses transferred_policy but does not perform as well
            // as f-IRL ... consistently high reward consistency (greater than 0.92)".
            Figure::Humanoid => FigureClaims {
                best_learned: (
                    Some((4, 4)),
                    "\"achieves or exceeds\": ties count there, and its rivals include f-IRL, \
                     MCE-IRL and IQ-Learn",
                ),
                best_all: (
                    Some((1, 4)),
                    "the transferred policy leads in none and dof_damping, f-IRL in \
                     gravity+dof_damping",
                ),
                best_under_transfer: (Some((1, 3)), "f-IRL leads in gravity+dof_damping"),
                above_transferred: (
                    Some((2, 4)),
                    "not in none and dof_damping; the text implies gravity",
                ),
                above_transferred_2se: (None, "its figure marks significance, its text does not"),
                darl_min_rc: Some((Some((4, 4)), "its Humanoid consistency table")),
            },
        }
    }

    /// The figure's consistency table: DARL's `(RC, standard error)` in `perturb`.
    pub fn darl_rc(self, perturb: &str) -> Option<(f64, f64)> {
        match (self, perturb) {
            (Figure::Fig3, _) => None,
            (Figure::Humanoid, "none") => Some((0.92, 0.01)),
            (Figure::Humanoid, "dof_damping") => Some((0.93, 0.00)),
            (Figure::Humanoid, "gravity") => Some((0.92, 0.01)),
            (Figure::Humanoid, "gravity+dof_damping") => Some((0.92, 0.00)),
            (Figure::Humanoid, _) => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table1_cells_are_found_by_robot_and_method() {
        assert_eq!(table1_rc("hopper", "vail"), Some((0.94, 0.01)));
        assert_eq!(table1_rc("ant", "darl"), Some((0.97, 0.00)));
        assert_eq!(table1_rc("walker2d", "airl-so"), Some((0.72, 0.06)));
        assert_eq!(table1_rc("hopper", "oracle"), None);
        assert_eq!(table1_rc("energylim-hopper", "darl"), None);
        assert_eq!(learner_return("hopper", "gail"), Some((3052.0, 210.0)));
        assert_eq!(learner_return("walker2d", "darl"), Some((2566.0, 327.0)));
        assert_eq!(learner_return("hopper", "gail-e"), None);
        assert_eq!(expert_return("humanoid"), Some(6624.0));
    }

    #[test]
    fn the_humanoid_figure_has_its_own_counts_and_consistency_table() {
        let h = Figure::Humanoid.claims();
        assert_eq!(h.best_learned.0, Some((4, 4)));
        assert_eq!(h.above_transferred.0, Some((2, 4)));
        assert_eq!(h.darl_min_rc.map(|c| c.0), Some(Some((4, 4))));
        assert_eq!(Figure::Fig3.claims().best_all.0, Some((15, 16)));
        assert!(Figure::Fig3.claims().darl_min_rc.is_none());
        assert_eq!(Figure::Humanoid.darl_rc("dof_damping"), Some((0.93, 0.00)));
        assert_eq!(Figure::Fig3.darl_rc("gravity"), None);
    }
}
