//! Yoshikawa manipulability (§IV-C4): `m = sqrt(det(J Jᵀ))` and its analytic gradient
//! `∂m/∂q_i = m · tr(A⁻¹ (∂J/∂q_i) Jᵀ) = m · ⟨∂J/∂q_i, A⁻¹ J⟩_F`, `A = J Jᵀ`,
//! with the kinematic Hessian `∂J/∂q_i` of the geometric Jacobian.

use nalgebra::{Matrix6, Vector3};

use crate::kinematics::{Jacobian, KinematicState};
use crate::model::{Chain, MAX_DOF};

/// Below this `det(J Jᵀ)` the configuration is treated as singular: `m = 0`, gradient 0.
const SINGULAR_DET: f64 = 1e-24;

/// `sqrt(det(J Jᵀ))` of a 6 × n Jacobian (unused columns zero). 0 at a singularity.
pub fn manipulability(jacobian: &Jacobian) -> f64 {
    let a: Matrix6<f64> = jacobian * jacobian.transpose();
    match a.cholesky() {
        Some(chol) => {
            let l = chol.l_dirty();
            let m: f64 = (0..6).map(|i| l[(i, i)]).product();
            if m * m < SINGULAR_DET {
                0.0
            } else {
                m
            }
        }
        None => 0.0,
    }
}

/// Manipulability of `chain` and its gradient, written into `grad[..dof]` (overwritten).
///
/// `jacobian` is the chain end effector's geometric Jacobian at the current state.
pub fn manipulability_and_gradient(
    kin: &KinematicState,
    chain: &Chain,
    jacobian: &Jacobian,
    grad: &mut [f64],
) -> f64 {
    grad.iter_mut().for_each(|g| *g = 0.0);
    let a: Matrix6<f64> = jacobian * jacobian.transpose();
    let Some(chol) = a.cholesky() else {
        return 0.0;
    };
    let m: f64 = {
        let l = chol.l_dirty();
        (0..6).map(|i| l[(i, i)]).product()
    };
    if m * m < SINGULAR_DET {
        return 0.0;
    }
    // X = A⁻¹ J, so tr(A⁻¹ ∂J Jᵀ) = Σ ∂J ⊙ X.
    let x: nalgebra::SMatrix<f64, 6, MAX_DOF> = chol.solve(jacobian);
    let linear = |j: usize| -> Vector3<f64> { jacobian.fixed_view::<3, 1>(0, j).into_owned() };
    let x_lin = |j: usize| -> Vector3<f64> { x.fixed_view::<3, 1>(0, j).into_owned() };
    let x_ang = |j: usize| -> Vector3<f64> { x.fixed_view::<3, 1>(3, j).into_owned() };
    // Chain variables are in ancestry order, so position in `chain.vars` orders them.
    for (pi, &i) in chain.vars.iter().enumerate() {
        let z_i = kin.axes[i];
        let mut sum = 0.0;
        for (pj, &j) in chain.vars.iter().enumerate() {
            let z_j = kin.axes[j];
            if pi <= pj {
                // Joint i turns column j rigidly (nothing for a prismatic i).
                if kin.is_prismatic(i) {
                    continue;
                }
                sum += z_i.cross(&linear(j)).dot(&x_lin(j));
                if !kin.is_prismatic(j) {
                    sum += z_i.cross(&z_j).dot(&x_ang(j));
                }
            } else if !kin.is_prismatic(j) {
                // Only the end point moves: ∂Jv_j = z_j × Jv_i.
                sum += z_j.cross(&linear(i)).dot(&x_lin(j));
            }
        }
        grad[i] = m * sum;
    }
    m
}
