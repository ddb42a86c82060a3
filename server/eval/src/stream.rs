//! What tracking a goal stream and measuring the run share: a parsed goal row and the motion
//! bounds a trajectory is measured against. Below both [`crate::track`] and [`crate::metrics`].

use rangedik_core::goals::{GoalError, Goals, PoseGoal, MAX_CHAINS};

/// One parsed goal row: time, then pose and tolerances per chain.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GoalRow {
    /// Time (s).
    pub t: f64,
    /// Per chain: position, quaternion xyzw, tolerances.
    pub chains: [([f64; 3], [f64; 4], [f64; 6]); MAX_CHAINS],
    /// How many chains the row holds.
    pub count: usize,
}

impl GoalRow {
    /// The row as solver goals (may be rejected: NaN, non-unit quaternion...).
    pub fn goals(&self) -> Result<Goals, GoalError> {
        let mut goals = Goals::default();
        for c in 0..self.count {
            let (p, q, tol) = self.chains[c];
            goals.poses[c] = Some(PoseGoal::with_tolerances(c, p, q, tol)?);
        }
        Ok(goals)
    }
}

/// The motion bounds a run is measured against, per joint: `v̄` and `ā` (∞ where unknown).
#[derive(Clone, Copy, Debug)]
pub struct Bounds<'a> {
    /// `v̄`.
    pub velocity: &'a [f64],
    /// `ā`.
    pub acceleration: &'a [f64],
}

impl Bounds<'_> {
    /// Joint `j`'s `|v|/v̄` and `|a|/ā` (the latter 0 where `ā` is unknown).
    pub fn ratios(&self, j: usize, v: f64, a: f64) -> (f64, f64) {
        let acceleration = self.acceleration[j];
        let a_ratio = if acceleration.is_finite() {
            a.abs() / acceleration
        } else {
            0.0
        };
        (v.abs() / self.velocity[j], a_ratio)
    }
}
