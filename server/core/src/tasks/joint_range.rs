//! Joint-space ranges: each joint's value within a range the caller gives per tick (Swamp), with
//! a preferred value (Swamp Groove) or exact (Groove). `χ = q_i`, `∂χ/∂q = e_i`.

use super::{weighted_jet, Terms};
use crate::losses::Goal;
use crate::model::MAX_DOF;
use crate::settings::{TaskKind, TaskSettings};

/// Adds the joint-range task of every joint with a goal: `w f(q_i)`, `w f'(q_i)` on joint `i`'s
/// gradient and `w f''⁺(q_i)` on its diagonal.
pub fn add_terms(terms: &mut Terms, q: &[f64], goals: &[Goal; MAX_DOF], settings: &TaskSettings) {
    let kind = TaskKind::Joint;
    let (weight, loss) = (settings.weights[kind], &settings.losses[kind]);
    for (i, goal) in goals.iter().enumerate().take(terms.dof()) {
        if goal.is_active() {
            let (f, df, d2f) = weighted_jet(goal, q[i], weight, loss);
            terms.add_value(kind, f);
            terms.add_gradient_at(i, df);
            terms.add_diagonal(i, d2f.max(0.0));
            if terms.wants_hessian() && df != 0.0 {
                let mut unit = [0.0; MAX_DOF];
                unit[i] = 1.0;
                terms.add_row(kind, goal, q[i], (f, df, d2f), &unit);
            }
        }
    }
}
