//! End-effector pose matching (§IV-C1): position and rotation error per DoF, in the goal frame.
//!
//! `χ_P = {R_gᵀ (p − p_g)}_i`, `∂χ_P/∂q = R_gᵀ J_v`;
//! `χ_R = {log(R_gᵀ R)}_i` (scaled axis), `∂χ_R/∂q = J_l⁻¹(χ_R) R_gᵀ J_ω`.

use nalgebra::{Isometry3, Matrix3, UnitQuaternion, Vector3};

use super::{weighted_jet, Terms};
use crate::goals::PoseGoal;
use crate::kinematics::Jacobian;
use crate::model::{Chain, MAX_DOF};
use crate::settings::{TaskKind, TaskSettings};

/// Position error of `pose` in the goal frame: `R_gᵀ (p − p_g)`.
#[inline]
pub fn position_error(
    pose: &Isometry3<f64>,
    goal_position: &Vector3<f64>,
    goal_rotation: &UnitQuaternion<f64>,
) -> Vector3<f64> {
    goal_rotation.inverse_transform_vector(&(pose.translation.vector - goal_position))
}

/// Rotation error of `rotation` in the goal frame: the scaled axis of `R_gᵀ R`, angle in [0, π].
#[inline]
pub fn rotation_error(
    rotation: &UnitQuaternion<f64>,
    goal_rotation: &UnitQuaternion<f64>,
) -> Vector3<f64> {
    log_map(&(goal_rotation.inverse() * rotation))
}

/// The scaled axis (axis · angle) of a unit quaternion, taking the shorter rotation.
#[inline]
pub fn log_map(q: &UnitQuaternion<f64>) -> Vector3<f64> {
    let q = q.as_ref();
    let (w, v) = if q.w < 0.0 {
        (-q.w, -q.imag())
    } else {
        (q.w, q.imag())
    };
    let s = v.norm();
    if s < 1e-12 {
        // angle = 2 asin(s) ≈ 2 s; this limit is exact to machine precision here.
        return v * 2.0;
    }
    let angle = 2.0 * s.atan2(w);
    v * (angle / s)
}

/// `[φ]×`, the cross-product matrix.
#[inline]
pub fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// The inverse of the SO(3) left Jacobian, `J_l⁻¹(φ) = I − ½[φ]× + k [φ]×²`,
/// `k = 1/θ² − cot(θ/2)/(2θ)` (series below θ = 1e-4).
#[inline]
pub fn left_jacobian_inverse(phi: &Vector3<f64>) -> Matrix3<f64> {
    let theta2 = phi.norm_squared();
    let theta = theta2.sqrt();
    let k = if theta < 1e-4 {
        1.0 / 12.0 + theta2 / 720.0
    } else {
        1.0 / theta2 - 1.0 / (2.0 * theta * (0.5 * theta).tan())
    };
    let s = skew(phi);
    Matrix3::identity() - s * 0.5 + s * s * k
}

/// Adds the pose tasks of one chain: per DoF with a goal, `w f(χ)` and, as asked, its gradient
/// and Hessian-model term. `pose` and `jacobian` are the chain end effector's at `q`.
///
/// The gradient in one pass over the chain's columns, with `w f'` per DoF:
/// `∂/∂q_j Σ_i w f_i(e_i) = (R_g · w f'_p) · Jv_j + (R_g J_l⁻ᵀ(e_r) · w f'_r) · Jω_j`.
pub fn add_terms(
    terms: &mut Terms,
    pose: &Isometry3<f64>,
    jacobian: &Jacobian,
    chain: &Chain,
    goal: &PoseGoal,
    settings: &TaskSettings,
) {
    let (w_p, w_r) = (
        settings.weights[TaskKind::Position],
        settings.weights[TaskKind::Rotation],
    );
    let (loss_p, loss_r) = (
        &settings.losses[TaskKind::Position],
        &settings.losses[TaskKind::Rotation],
    );
    let ep = position_error(pose, &goal.position, &goal.orientation);
    let er = rotation_error(&pose.rotation, &goal.orientation);
    let mut dp = Vector3::zeros();
    let mut dr = Vector3::zeros();
    let mut jets = [(0.0, 0.0, 0.0); 6];
    for i in 0..3 {
        if goal.position_goals[i].is_active() {
            let (f, df, d2f) = weighted_jet(&goal.position_goals[i], ep[i], w_p, loss_p);
            jets[i] = (f, df, d2f);
            terms.add_value(TaskKind::Position, f);
            terms.add_neglected(df, terms.reach());
            dp[i] = df;
        }
        if goal.rotation_goals[i].is_active() {
            let (f, df, d2f) = weighted_jet(&goal.rotation_goals[i], er[i], w_r, loss_r);
            jets[i + 3] = (f, df, d2f);
            terms.add_value(TaskKind::Rotation, f);
            // A rotation error's second derivatives: the axes' turning (1 per rad²) and the
            // log map's (of order 1 below π).
            terms.add_neglected(df, 2.0);
            dr[i] = df;
        }
    }
    if !terms.wants_gradient() {
        return;
    }
    let jl_inv = left_jacobian_inverse(&er);
    if terms.wants_hessian() {
        let chi = [ep[0], ep[1], ep[2], er[0], er[1], er[2]];
        add_hessian_terms(terms, jacobian, goal, &jl_inv, chi, &jets);
    }
    let a = goal.orientation * dp;
    let b = goal.orientation * (jl_inv.transpose() * dr);
    for &j in &chain.vars {
        let lin = jacobian.fixed_view::<3, 1>(0, j);
        let ang = jacobian.fixed_view::<3, 1>(3, j);
        terms.add_gradient_at(j, a.dot(&lin) + b.dot(&ang));
    }
}

/// The Hessian-model terms of a chain's pose DoFs, `w f''⁺ ∇χ ∇χᵀ` (their losses' weighted
/// `jets` at the errors `chi`), and their rows for the solver's linearised model. The rows of
/// `∂χ/∂q`: `R_gᵀ J_v` and `J_l⁻¹(e_r) R_gᵀ J_ω` (`jl_inv` = `J_l⁻¹(e_r)`).
#[inline]
fn add_hessian_terms(
    terms: &mut Terms,
    jacobian: &Jacobian,
    goal: &PoseGoal,
    jl_inv: &Matrix3<f64>,
    chi: [f64; 6],
    jets: &[(f64, f64, f64); 6],
) {
    let rgt = goal
        .orientation
        .to_rotation_matrix()
        .transpose()
        .into_inner();
    let rgt_r = jl_inv * rgt;
    // The rows over the first n columns only (J has MAX_DOF).
    let n = terms.dof();
    let mut rows = [[0.0; MAX_DOF]; 6];
    // Filled column by column, the rows indexed by the column.
    #[allow(clippy::needless_range_loop)]
    for j in 0..n {
        let lin = rgt * jacobian.fixed_view::<3, 1>(0, j);
        let ang = rgt_r * jacobian.fixed_view::<3, 1>(3, j);
        for i in 0..3 {
            rows[i][j] = lin[i];
            rows[i + 3][j] = ang[i];
        }
    }
    terms.add_curvatures(&jets.map(|j| j.2), &rows);
    for (i, g) in goal.dof_goals().iter().enumerate() {
        if g.is_active() {
            let kind = if i < 3 {
                TaskKind::Position
            } else {
                TaskKind::Rotation
            };
            terms.add_row(kind, g, chi[i], jets[i], &rows[i]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_map_inverts_exp() {
        for v in [
            Vector3::new(0.3, -0.2, 0.1),
            Vector3::new(1e-9, 0.0, -2e-9),
            Vector3::new(0.0, 3.0, 0.0),
            Vector3::new(-1.2, 1.5, 1.0).normalize() * 3.1,
        ] {
            let q = UnitQuaternion::from_scaled_axis(v);
            assert!((log_map(&q) - v).norm() < 1e-12, "{v:?}");
        }
    }

    #[test]
    fn left_jacobian_inverse_matches_finite_differences_of_the_log() {
        // d log(Exp(δ) Exp(φ)) / dδ at δ = 0.
        for phi in [
            Vector3::new(0.3, -0.2, 0.1),
            Vector3::new(1e-6, 2e-6, 0.0),
            Vector3::new(0.5, 2.0, -1.0).normalize() * 2.9,
        ] {
            let jinv = left_jacobian_inverse(&phi);
            let base = UnitQuaternion::from_scaled_axis(phi);
            let h = 1e-7;
            for k in 0..3 {
                let mut d = Vector3::zeros();
                d[k] = h;
                let plus = log_map(&(UnitQuaternion::from_scaled_axis(d) * base));
                let minus = log_map(&(UnitQuaternion::from_scaled_axis(-d) * base));
                let column = (plus - minus) / (2.0 * h);
                assert!((column - jinv.column(k)).norm() < 1e-6, "{phi:?} col {k}");
            }
        }
    }
}
