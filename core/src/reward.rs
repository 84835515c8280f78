//! Extrinsic rewards of the paper: the baseline structure (Table I, Eq. 4) and the coverage
//! structure (Table III, Eqs. 5 and 6), as small pure functions.

use crate::map::Pos;

/// Table I: cooperative time penalty per step (one per team, DECISIONS "Rewards").
pub const TIME_PENALTY: f32 = -0.1;
/// Table I: reward for locating a target not located before.
pub const FIND_REWARD: f32 = 10.0;
/// Table I: reward for completing the task.
pub const COMPLETE_REWARD: f32 = 10.0;
/// Table I: penalty for reaching the time limit without completing.
pub const FAIL_PENALTY: f32 = -10.0;
/// Table I: the adversary's time reward per step.
pub const ADVERSARY_TIME_REWARD: f32 = 0.1;
/// Eq. 4: the hyper-parameter K of the normaliser, set to 1 in the paper.
pub const ADVERSARY_K: f32 = 1.0;
/// Eq. 6: visits beyond which a cell is redundant.
pub const V_THRESH: u32 = 1;

/// Table I, cooperative team: time penalty, finds, completion, and failure at the time limit.
pub fn baseline_cooperative(newly_found: usize, completed: bool, timed_out: bool) -> f32 {
    let mut r = TIME_PENALTY + FIND_REWARD * newly_found as f32;
    if completed {
        r += COMPLETE_REWARD;
    } else if timed_out {
        r += FAIL_PENALTY;
    }
    r
}

/// Eq. 4: `alpha * sum_i sum_m |x_i - x_m| + |y_i - y_m|` over cooperative agents and still-missing
/// targets, with `alpha = K / (N_c (L + W))`.
pub fn adversary_distance(cooperative: &[Pos], missing: &[Pos], rows: usize, cols: usize) -> f32 {
    if cooperative.is_empty() {
        return 0.0;
    }
    let alpha = ADVERSARY_K / (cooperative.len() as f32 * (rows + cols) as f32);
    let sum: u32 = cooperative.iter().flat_map(|&c| missing.iter().map(move |&m| c.manhattan(m))).sum();
    alpha * sum as f32
}

/// Table I, adversary: the time reward plus Eq. 4.
pub fn baseline_adversary(cooperative: &[Pos], missing: &[Pos], rows: usize, cols: usize) -> f32 {
    ADVERSARY_TIME_REWARD + adversary_distance(cooperative, missing, rows, cols)
}

/// Eq. 5: the number of cooperative agents on a cell whose team visit count `v_Nc` is exactly 1
/// after this step, i.e. that entered a cell the team had not visited this episode.
pub fn coverage_cooperative(team_visits_at_agents: impl IntoIterator<Item = u32>) -> f32 {
    team_visits_at_agents.into_iter().filter(|&v| v == 1).count() as f32
}

/// Eq. 6: the number of cooperative agents on a cell whose team visit count exceeds `v_thresh`.
pub fn coverage_adversary(team_visits_at_agents: impl IntoIterator<Item = u32>) -> f32 {
    team_visits_at_agents.into_iter().filter(|&v| v > V_THRESH).count() as f32
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_1_cooperative() {
        // One step, nothing found: -0.1. Last target found on the same step: -0.1 + 10 + 10.
        assert_eq!(baseline_cooperative(0, false, false), -0.1);
        assert!((baseline_cooperative(1, true, false) - 19.9).abs() < 1e-6);
        assert!((baseline_cooperative(0, false, true) - -10.1).abs() < 1e-6);
    }

    #[test]
    fn eq_4_adversary_distance() {
        // Two cooperative agents at (1,1) and (3,4), one missing target at (2,2), a 10x10 grid:
        // alpha = 1 / (2 * 20) = 0.025; distances 2 and 3; reward 0.025 * 5 = 0.125.
        let coop = [Pos::new(1, 1), Pos::new(3, 4)];
        let r = adversary_distance(&coop, &[Pos::new(2, 2)], 10, 10);
        assert!((r - 0.125).abs() < 1e-6, "{r}");
        assert!((baseline_adversary(&coop, &[], 10, 10) - 0.1).abs() < 1e-6);
    }

    #[test]
    fn eq_5_and_6_coverage() {
        // Visits at the agents' cells after the step: 1 (new), 3 (redundant), 2 (redundant).
        assert_eq!(coverage_cooperative([1, 3, 2]), 1.0);
        assert_eq!(coverage_adversary([1, 3, 2]), 2.0);
    }
}
