//! The Newton solve's linearised model: the Gauss–Newton model `F + gᵀd + ½ dᵀHd` with every
//! modelled task's loss exact along its linearised function
//! ([`crate::objective::Objective::linearised`]), and its minimiser in the joint limits.
//!
//! Where a pose error crosses into the wall of its tolerance, the Swamp's curvature changes by
//! orders of magnitude within a step, and the Gauss–Newton model's step lands off the optimum:
//! the line search's trial then needs the derivatives, for the next step (measured on the
//! 30 Hz example circles: 1.73 evaluations a tick, 44 % of the ticks two or more). Along the
//! linearised task functions the losses are exact, so the model's minimiser is off only by the
//! kinematics' curvature, which [`MotionGenerator::trusted`](super::MotionGenerator) bounds:
//! then it is the solve's answer, unevaluated (measured: one evaluation every tick, the
//! answers within 2e-5 rad of the fully converged solve's).

use crate::bounds::MotionBox;
use crate::model::MAX_DOF;
use crate::objective::Objective;
use crate::tasks::Hessian;

use super::newton::{free_joints, newton_direction, Factor, NewtonScratch};
use super::MotionGenerator;

/// The most Newton steps of [`minimise`] on the model.
const ITERATIONS: usize = 8;

/// The most halvings of a step on the model.
const HALVINGS: usize = 20;

/// The linearised model at the last evaluation, at `u` (its gradient `grad`, its Gauss–Newton
/// model `hess`), over steps that keep `u` in `joint_box`.
pub(super) struct Linearised<'a> {
    pub(super) objective: &'a Objective,
    pub(super) joint_box: &'a MotionBox,
    pub(super) hess: &'a Hessian,
    pub(super) grad: &'a [f64; MAX_DOF],
    pub(super) u: &'a [f64],
}

impl Linearised<'_> {
    /// The model's change at the step `d`; with `derivatives`, its gradient and Hessian model
    /// (lower triangle) there. `None` if the model is not at `u`'s evaluation or not finite.
    fn at(
        &self,
        d: &[f64; MAX_DOF],
        derivatives: Option<(&mut [f64; MAX_DOF], &mut Hessian)>,
    ) -> Option<f64> {
        let (n, hess, grad) = (self.u.len(), self.hess, self.grad);
        let mut quadratic = 0.0;
        let mut hd = [0.0; MAX_DOF];
        for r in 0..n {
            let mut row = 0.0;
            for c in 0..n {
                row += hess[(r, c)] * d[c];
            }
            hd[r] = row;
            quadratic += d[r] * (grad[r] + 0.5 * row);
        }
        let derivatives = derivatives.map(|(g, h)| {
            for r in 0..n {
                g[r] = grad[r] + hd[r];
            }
            // The lower triangle (the Newton direction reads no more).
            let (from, to) = (hess.as_slice(), h.as_mut_slice());
            for c in 0..n {
                let column = c * MAX_DOF + c..c * MAX_DOF + n;
                to[column.clone()].copy_from_slice(&from[column]);
            }
            (g, h)
        });
        let m = quadratic + self.objective.linearised(self.u, d, derivatives)?;
        m.is_finite().then_some(m)
    }

    /// The step `d + α δ` projected into the joint limits, and the model's slope `g` times the
    /// move to it.
    fn trial(
        &self,
        d: &[f64; MAX_DOF],
        delta: &[f64; MAX_DOF],
        alpha: f64,
        g: &[f64; MAX_DOF],
    ) -> ([f64; MAX_DOF], f64) {
        let u = self.u;
        let mut t = [0.0; MAX_DOF];
        let mut decrease = 0.0;
        for j in 0..u.len() {
            t[j] = self.joint_box.clamp(j, u[j] + d[j] + alpha * delta[j]) - u[j];
            decrease += g[j] * (t[j] - d[j]);
        }
        (t, decrease)
    }
}

impl MotionGenerator {
    /// The step from `u` that minimises, in the joint limits, the Gauss–Newton model with the
    /// task losses exact along the linearised task functions, from the Newton step `step`
    /// ([`minimise`]), and the change the model predicts along it.
    pub(super) fn linearised_step(
        &mut self,
        u: &[f64],
        step: &[f64; MAX_DOF],
        grad: &[f64; MAX_DOF],
    ) -> Option<([f64; MAX_DOF], f64)> {
        let NewtonScratch {
            hess,
            trial_hess,
            factor,
        } = &mut *self.newton;
        let model = Linearised {
            objective: &self.objective,
            joint_box: &self.joint_box,
            hess,
            grad,
            u,
        };
        minimise(&model, step, trial_hess, factor, self.settings.final_step)
    }
}

/// The minimiser of `model` in the joint limits from the Newton step `step`, and the model's
/// change there: Newton steps on the model (its Hessian model into `hess`, factorised in
/// `factor`), each with a projected backtracking search on the model's values, until one is at
/// most `final_step`: that one is taken on the model's own quadratic prediction, if it lowers
/// it, as the solve's final step is. `None` if the model is not available or not finite.
///
/// The first step on the model is tried with the Gauss–Newton factor that found `step` (still
/// in `factor`) on the model's gradient: where the losses barely curve within the step, that
/// direction is already below `final_step`, and the model's Hessian needs no factorisation
/// (measured on the UR5's example circle: 132 of the 218 model solves that needed a second
/// step; 1.1 % fewer instructions a tick there, 0.5 % on the Sawyer's).
pub(super) fn minimise(
    model: &Linearised,
    step: &[f64; MAX_DOF],
    hess: &mut Hessian,
    factor: &mut Factor,
    final_step: f64,
) -> Option<([f64; MAX_DOF], f64)> {
    let u = model.u;
    let n = u.len();
    let zero = [0.0; MAX_DOF];
    let (mut d, _) = model.trial(&zero, step, 1.0, &zero);
    let mut g = [0.0; MAX_DOF];
    let at = |d: &[f64; MAX_DOF]| -> [f64; MAX_DOF] {
        std::array::from_fn(|j| if j < n { u[j] + d[j] } else { 0.0 })
    };
    let mut m = model.at(&d, Some((&mut g, hess)))?;
    let mut free = free_joints(model.joint_box, &at(&d)[..n], &g);
    if let Some(delta) = factor.direction(&g[..n], &free[..n]) {
        if largest(&delta[..n]) <= final_step {
            return Some(final_move(model, &d, m, &delta, &g, hess));
        }
    }
    for _ in 0..ITERATIONS {
        let delta = newton_direction(hess, &g[..n], &free[..n], factor)?;
        if largest(&delta[..n]) <= final_step {
            return Some(final_move(model, &d, m, &delta, &g, hess));
        }
        let mut alpha = 1.0;
        let mut accepted = None;
        for _ in 0..HALVINGS {
            let (t, decrease) = model.trial(&d, &delta, alpha, &g);
            if model.at(&t, None)? <= m + 1e-4 * decrease {
                accepted = Some(t);
                break;
            }
            alpha *= 0.5;
        }
        let Some(t) = accepted else {
            break;
        };
        d = t;
        m = model.at(&d, Some((&mut g, hess)))?;
        free = free_joints(model.joint_box, &at(&d)[..n], &g);
    }
    Some((d, m))
}

/// The largest magnitude in `x`.
fn largest(x: &[f64]) -> f64 {
    x.iter().fold(0.0_f64, |a, v| a.max(v.abs()))
}

/// The last step `delta` on the model from `d` (model change `m`, gradient `g` there): so
/// short that the quadratic model `hess` predicts its change (the losses' third-order change
/// over it is negligible). The step's end and its change, if that lowers the model; else `d`.
fn final_move(
    model: &Linearised,
    d: &[f64; MAX_DOF],
    m: f64,
    delta: &[f64; MAX_DOF],
    g: &[f64; MAX_DOF],
    hess: &Hessian,
) -> ([f64; MAX_DOF], f64) {
    let n = model.u.len();
    let (t, decrease) = model.trial(d, delta, 1.0, g);
    let mut moved = [0.0; MAX_DOF];
    for j in 0..n {
        moved[j] = t[j] - d[j];
    }
    let change = decrease + 0.5 * lower_quadratic_form(hess, &moved[..n]);
    if change < 0.0 {
        (t, m + change)
    } else {
        (*d, m)
    }
}

/// `xᵀ H x` over the first `x.len()` joints, from the lower triangle of `H` only.
fn lower_quadratic_form(hess: &Hessian, x: &[f64]) -> f64 {
    let n = x.len();
    let mut sum = 0.0;
    for c in 0..n {
        let mut column = 0.5 * hess[(c, c)] * x[c];
        for r in c + 1..n {
            column += hess[(r, c)] * x[r];
        }
        sum += 2.0 * x[c] * column;
    }
    sum
}
