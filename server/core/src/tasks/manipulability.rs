//! Yoshikawa manipulability (§IV-C4): `m = sqrt(det(J Jᵀ))` and its analytic gradient
//! `∂m/∂q_i = m · tr(A⁻¹ (∂J/∂q_i) Jᵀ) = m · ⟨∂J/∂q_i, A⁻¹ J⟩_F`, `A = J Jᵀ`,
//! with the kinematic Hessian `∂J/∂q_i` of the geometric Jacobian.

use nalgebra::{Matrix6, Vector3, Vector6};

use super::{weighted_jet, Terms};
use crate::kinematics::{Jacobian, KinematicState};
use crate::losses::Goal;
use crate::model::{Chain, MAX_DOF};
use crate::settings::{TaskKind, TaskSettings};

/// Below this `det(J Jᵀ)` the configuration is treated as singular: `m = 0`, gradient 0.
const SINGULAR_DET: f64 = 1e-24;

/// `sqrt(det(A))` of a positive semi-definite `A` from the first `k` diagonal entries of its
/// Cholesky factor (`A` padded with the identity beyond `k`); 0 at a singularity.
fn root_det(a: Matrix6<f64>, k: usize) -> f64 {
    match a.cholesky() {
        Some(chol) => {
            let l = chol.l_dirty();
            let m: f64 = (0..k).map(|i| l[(i, i)]).product();
            if m * m < SINGULAR_DET {
                0.0
            } else {
                m
            }
        }
        None => 0.0,
    }
}

/// `J Jᵀ` over the chain's columns `vars` only (the others are zero).
#[inline(always)]
fn chain_gram(jacobian: &Jacobian, vars: &[usize]) -> Matrix6<f64> {
    let mut a = Matrix6::<f64>::zeros();
    for &j in vars {
        let c = jacobian.fixed_view::<6, 1>(0, j);
        a.ger(1.0, &c, &c, 1.0);
    }
    a
}

/// `sqrt(det(J Jᵀ))` of a 6 × n Jacobian (unused columns zero). 0 at a singularity.
pub fn manipulability(jacobian: &Jacobian) -> f64 {
    root_det(jacobian * jacobian.transpose(), 6)
}

/// Yoshikawa's measure of a chain of `k` joints from its end effector's Jacobian:
/// `sqrt(det(J Jᵀ))` for `k ≥ 6`, and `sqrt(det(Jᵀ J))` below (the volume of the velocity
/// ellipsoid in the `k`-dimensional space the chain can reach; `det(J Jᵀ)` is 0 there). 0 at a
/// singularity.
pub fn chain_manipulability(jacobian: &Jacobian, chain: &Chain) -> f64 {
    let k = chain.vars.len();
    if k >= 6 {
        return root_det(chain_gram(jacobian, &chain.vars), 6);
    }
    // Jᵀ J over the chain's columns, padded with the identity to 6 × 6 (same determinant).
    let mut a = Matrix6::<f64>::identity();
    for (r, &i) in chain.vars.iter().enumerate() {
        for (c, &j) in chain.vars.iter().enumerate() {
            a[(r, c)] = jacobian.column(i).dot(&jacobian.column(j));
        }
    }
    root_det(a, k)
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
    // The common chain lengths with every loop's length known, so that they unroll.
    match chain.vars.len() {
        6 => gradient_of::<6, 6>(kin, &chain.vars, jacobian, grad),
        7 => gradient_of::<7, 7>(kin, &chain.vars, jacobian, grad),
        _ => gradient_of::<0, MAX_DOF>(kin, &chain.vars, jacobian, grad),
    }
}

/// [`manipulability_and_gradient`] over the chain's variables `vars`, for a chain of exactly
/// `K` of them (`K = 0`: any length), with scratch for `L` columns (`K`, or [`MAX_DOF`]: only
/// what is used is zeroed).
#[inline(always)]
fn gradient_of<const K: usize, const L: usize>(
    kin: &KinematicState,
    vars: &[usize],
    jacobian: &Jacobian,
    grad: &mut [f64],
) -> f64 {
    let k = if K == 0 { vars.len() } else { K };
    let vars = &vars[..k];
    let Some(chol) = chain_gram(jacobian, vars).cholesky() else {
        return 0.0;
    };
    let m: f64 = {
        let l = chol.l_dirty();
        (0..6).map(|i| l[(i, i)]).product()
    };
    if m * m < SINGULAR_DET {
        return 0.0;
    }
    // X = A⁻¹ J, so tr(A⁻¹ ∂J Jᵀ) = Σ ∂J ⊙ X; the chain's columns, in ancestry order (chain
    // variables are numbered base to tip).
    let mut jv = [Vector3::zeros(); L];
    let mut xl = [Vector3::zeros(); L];
    let mut xa = [Vector3::zeros(); L];
    let mut z = [Vector3::zeros(); L];
    let mut revolute = [false; L];
    for (p, &j) in vars.iter().enumerate() {
        let column: Vector6<f64> = jacobian.fixed_view::<6, 1>(0, j).into_owned();
        let x = chol.solve(&column);
        jv[p] = column.fixed_rows::<3>(0).into_owned();
        xl[p] = x.fixed_rows::<3>(0).into_owned();
        xa[p] = x.fixed_rows::<3>(3).into_owned();
        z[p] = kin.axes[j];
        revolute[p] = !kin.is_prismatic(j);
    }
    // With (a × b)·c = a·(b × c), the double sum over columns collapses to prefix and suffix
    // sums, O(n) instead of O(n²):
    //   Σ_{j ≥ i} [(z_i × Jv_j)·Xl_j + (z_i × z_j)·Xa_j] = z_i · Σ_{j ≥ i} (Jv_j × Xl_j + z_j × Xa_j)
    //   Σ_{j < i} (z_j × Jv_i)·Xl_j = Jv_i · Σ_{j < i} (Xl_j × z_j)        (revolute j only)
    let mut suffix = [Vector3::zeros(); L];
    let mut after = Vector3::zeros();
    for p in (0..k).rev() {
        let mut term = jv[p].cross(&xl[p]);
        if revolute[p] {
            term += z[p].cross(&xa[p]);
        }
        suffix[p] = after + term;
        after = suffix[p];
    }
    let mut prefix = Vector3::zeros();
    for p in 0..k {
        let rigid = if revolute[p] {
            z[p].dot(&suffix[p])
        } else {
            0.0
        };
        grad[vars[p]] = m * (rigid + jv[p].dot(&prefix));
        if revolute[p] {
            prefix += xl[p].cross(&z[p]);
        }
    }
    m
}

/// Whether the manipulability task runs on `chain`: a weight, and at least 6 joints (below that
/// `det(J Jᵀ)` of the 6 × n Jacobian is 0 everywhere).
pub fn applies(chain: &Chain, settings: &TaskSettings) -> bool {
    settings.weights[TaskKind::Manipulability] != 0.0 && chain.vars.len() >= 6
}

/// Adds the manipulability task of one chain (a Groove at `settings.manipulability_goal`):
/// `w f(m)`, and as asked `w f'(m) ∇m` and `w f''⁺(m) ∇m ∇mᵀ`. `jacobian` is the chain end
/// effector's at the state `kin` holds; `scratch` receives `∇m`.
pub fn add_terms(
    terms: &mut Terms,
    kin: &KinematicState,
    chain: &Chain,
    jacobian: &Jacobian,
    settings: &TaskSettings,
    scratch: &mut [f64; MAX_DOF],
) {
    let kind = TaskKind::Manipulability;
    let goal = Goal::Specific(settings.manipulability_goal);
    let m = if terms.wants_gradient() {
        manipulability_and_gradient(kin, chain, jacobian, &mut scratch[..terms.dof()])
    } else {
        chain_manipulability(jacobian, chain)
    };
    let (f, df, d2f) = weighted_jet(&goal, m, settings.weights[kind], &settings.losses[kind]);
    terms.add_value(kind, f);
    // m is a product of the Jacobian's singular values, each turning by order 1 per rad.
    terms.add_neglected(df, 3.0 * m);
    terms.add_gradient(df, scratch);
    terms.add_curvature(d2f, scratch);
}
