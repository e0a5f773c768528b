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

/// Table 1's claim: DARL's RC is at least this on every robot (Section 6.4: "In
/// all environments, DARL can guide the agent correctly with a probability of at
/// least 92%").
pub const TABLE1_DARL_MIN_RC: f64 = 0.92;

/// Fig. 3's counts over its 16 tasks (Section 6.5): DARL has the highest return but
/// for the oracle's in 15, in all 12 with a dynamics change, and is significantly
/// above the transferred policy in 14.
pub const FIG3_DARL_BEST: (usize, usize) = (15, 16);
/// See [`FIG3_DARL_BEST`].
pub const FIG3_DARL_BEST_UNDER_TRANSFER: (usize, usize) = (12, 12);
/// See [`FIG3_DARL_BEST`].
pub const FIG3_DARL_ABOVE_TRANSFERRED: (usize, usize) = (14, 16);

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
    }
}
