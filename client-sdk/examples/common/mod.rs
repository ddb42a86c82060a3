//! The UR5 start pose and the circle the examples, the IPC benchmark and the daemon tests
//! stream (shared by path; not every user takes every item).
#![allow(dead_code)]

use rangedik_client::protocol::{ChainGoal, GoalUpdate};
use rangedik_client::Session;

/// The UR5's tool0 position at its configured start `q0` (ROBOT_FACTS' zero-offset pose).
pub const UR5_START: [f64; 3] = [0.4869, 0.10915, 0.431859];

/// tool0 pointing straight down (xyzw).
pub const DOWN: [f64; 4] = [
    -std::f64::consts::FRAC_1_SQRT_2,
    std::f64::consts::FRAC_1_SQRT_2,
    0.0,
    0.0,
];

/// A goal on the 5 cm circle through [`UR5_START`] in the base's y–z plane at angle `theta`
/// (rad): position and pointing down exact, free to spin about the tool axis.
pub fn ur5_circle_goal(session: &Session, theta: f64) -> GoalUpdate {
    let mut goal = session.goal();
    goal.chains[0] = ChainGoal::with_tolerances(
        [
            UR5_START[0],
            UR5_START[1] + 0.05 * (theta.cos() - 1.0),
            UR5_START[2] + 0.05 * theta.sin(),
        ],
        DOWN,
        [0.0, 0.0, 0.0, 0.0, 0.0, f64::INFINITY],
    );
    goal
}
