//! Projected Gauss–Newton, the default solver: the Newton direction on the free joints (a
//! Cholesky factorisation of the free block of the Hessian model, unrolled for blocks of 6 and 7
//! joints), the final step taken on the model's prediction when its error bound allows, and the
//! projected backtracking line search.

use crate::bounds::MotionBox;
use crate::model::MAX_DOF;
use crate::tasks::Hessian;

use super::{MotionGenerator, SolveError, Status};

/// The Newton direction `−(H_FF + μI)⁻¹ g_F` on the free joints `F` (zero on the others), by an
/// in-place Cholesky factorisation of the free block. `μ` starts at 1e-10 of the largest
/// diagonal entry (so that a flat direction cannot make the system singular) and grows a
/// hundredfold until the block factorises. `None` if it never does (non-finite input).
#[inline(never)]
pub(super) fn newton_direction(
    hess: &Hessian,
    grad: &[f64],
    free: &[bool],
    factor: &mut Factor,
) -> Option<[f64; MAX_DOF]> {
    let n = grad.len();
    factor.n = 0;
    let mut indices = [0usize; MAX_DOF];
    let mut k = 0;
    for (j, _) in free.iter().enumerate().filter(|(_, f)| **f) {
        indices[k] = j;
        k += 1;
    }
    let idx = &indices[..k];
    let mut step = [0.0; MAX_DOF];
    if k == 0 {
        return Some(step);
    }
    let l = &mut factor.l;
    let scale = idx
        .iter()
        .map(|&j| hess[(j, j)].abs())
        .fold(0.0_f64, f64::max)
        .max(1e-12);
    let mut mu = 1e-10 * scale;
    for _ in 0..12 {
        // The common sizes with every loop's length known, so that they unroll.
        // Every joint free (the common case) with the indices known too.
        let (h, g, s) = (hess, grad, &mut step);
        let fixed = match (k, k == n) {
            (6, true) => Some(fixed_newton_step::<6, true>(h, g, idx, mu, s, l)),
            (7, true) => Some(fixed_newton_step::<7, true>(h, g, idx, mu, s, l)),
            (6, false) => Some(fixed_newton_step::<6, false>(h, g, idx, mu, s, l)),
            (7, false) => Some(fixed_newton_step::<7, false>(h, g, idx, mu, s, l)),
            _ => None,
        };
        match fixed {
            Some(true) => {
                (factor.n, factor.free) = (n, kept(free));
                return step[..n].iter().all(|v| v.is_finite()).then_some(step);
            }
            Some(false) => {
                mu *= 100.0;
                continue;
            }
            None => {}
        }
        if cholesky(hess, idx, mu, l) {
            // L y = −g_F, then Lᵀ x = y.
            let mut y = [0.0; MAX_DOF];
            for r in 0..k {
                let mut v = -grad[idx[r]];
                for c in 0..r {
                    v -= l[r][c] * y[c];
                }
                y[r] = v / l[r][r];
            }
            for r in (0..k).rev() {
                let mut v = y[r];
                for c in r + 1..k {
                    v -= l[c][r] * step[idx[c]];
                }
                step[idx[r]] = v / l[r][r];
            }
            (factor.n, factor.free) = (n, kept(free));
            return step[..n].iter().all(|v| v.is_finite()).then_some(step);
        }
        mu *= 100.0;
    }
    None
}

/// [`newton_direction`]'s factorisation and solves for a free block of exactly `K` joints, into
/// `step`: false if `H_FF + μI` is not positive definite. `ALL`: the block is the first `K`
/// joints (`idx` is `0..K`), so that no index is looked up.
#[inline(always)]
#[allow(clippy::needless_range_loop)] // index loops of known length, written to unroll
pub(super) fn fixed_newton_step<const K: usize, const ALL: bool>(
    hess: &Hessian,
    grad: &[f64],
    idx: &[usize],
    mu: f64,
    step: &mut [f64; MAX_DOF],
    factor: &mut [[f64; MAX_DOF]; MAX_DOF],
) -> bool {
    let idx: [usize; K] = std::array::from_fn(|r| if ALL { r } else { idx[r] });
    let mut l = [[0.0; K]; K];
    let mut inverse = [0.0; K];
    for r in 0..K {
        for c in 0..=r {
            let mut v = hess[(idx[r], idx[c])];
            for i in 0..c {
                v -= l[r][i] * l[c][i];
            }
            if r == c {
                v += mu;
                if !(v > 0.0 && v.is_finite()) {
                    return false;
                }
                let d = v.sqrt();
                l[r][r] = d;
                inverse[r] = 1.0 / d;
            } else {
                l[r][c] = v * inverse[c];
            }
        }
    }
    let mut y = [0.0; K];
    for r in 0..K {
        let mut v = -grad[idx[r]];
        for c in 0..r {
            v -= l[r][c] * y[c];
        }
        y[r] = v * inverse[r];
    }
    for r in (0..K).rev() {
        let mut v = y[r];
        for c in r + 1..K {
            v -= l[c][r] * y[c];
        }
        y[r] = v * inverse[r];
    }
    for r in 0..K {
        step[idx[r]] = y[r];
    }
    for r in 0..K {
        factor[r][..=r].copy_from_slice(&l[r][..=r]);
    }
    true
}

/// `free` padded to [`MAX_DOF`] joints.
fn kept(free: &[bool]) -> [bool; MAX_DOF] {
    let mut all = [false; MAX_DOF];
    all[..free.len()].copy_from_slice(free);
    all
}

/// The Cholesky factor `L` of the free block `H_FF + μI` of the last [`newton_direction`],
/// kept so that another gradient's direction on the same free set costs two triangular
/// solves, not a factorisation.
pub(super) struct Factor {
    /// `L`, its rows and columns in the free joints' order (lower triangle).
    pub(super) l: [[f64; MAX_DOF]; MAX_DOF],
    /// The free joints it is of (the first `n`); `n = 0`: none kept.
    free: [bool; MAX_DOF],
    n: usize,
}

impl Factor {
    pub(super) fn new() -> Self {
        Self {
            l: [[0.0; MAX_DOF]; MAX_DOF],
            free: [false; MAX_DOF],
            n: 0,
        }
    }

    /// `−(H_FF + μI)⁻¹ g_F` with the kept factor (zero off the free set), if it is of these
    /// free joints.
    pub(super) fn direction(&self, grad: &[f64], free: &[bool]) -> Option<[f64; MAX_DOF]> {
        let n = grad.len();
        if self.n != n || self.free[..n] != free[..n] {
            return None;
        }
        let all = free.iter().all(|&f| f);
        let step = match (n, all) {
            (6, true) => self.solve::<6>(grad),
            (7, true) => self.solve::<7>(grad),
            _ => return None,
        };
        step[..n].iter().all(|v| v.is_finite()).then_some(step)
    }

    /// The two triangular solves for every one of `K` joints free.
    #[inline(always)]
    #[allow(clippy::needless_range_loop)] // index loops of known length, written to unroll
    fn solve<const K: usize>(&self, grad: &[f64]) -> [f64; MAX_DOF] {
        let l = &self.l;
        let mut y = [0.0; MAX_DOF];
        for r in 0..K {
            let mut v = -grad[r];
            for c in 0..r {
                v -= l[r][c] * y[c];
            }
            y[r] = v / l[r][r];
        }
        for r in (0..K).rev() {
            let mut v = y[r];
            for c in r + 1..K {
                v -= l[c][r] * y[c];
            }
            y[r] = v / l[r][r];
        }
        y
    }
}

/// `(x − u)ᵀ H (x − u)` over the first `u.len()` joints.
pub(super) fn quadratic_form(hess: &Hessian, x: &[f64], u: &[f64]) -> f64 {
    let n = u.len();
    let mut d = [0.0; MAX_DOF];
    for j in 0..n {
        d[j] = x[j] - u[j];
    }
    let mut sum = 0.0;
    for r in 0..n {
        let mut row = 0.0;
        for c in 0..n {
            row += hess[(r, c)] * d[c];
        }
        sum += d[r] * row;
    }
    sum
}

/// The joints free at `u`: those that the gradient `grad` does not hold at a bound of `joint_box`.
#[inline]
pub(super) fn free_joints(
    joint_box: &MotionBox,
    u: &[f64],
    grad: &[f64; MAX_DOF],
) -> [bool; MAX_DOF] {
    let n = u.len();
    let mut free = [false; MAX_DOF];
    for j in 0..n {
        let held = (u[j] <= joint_box.lower[j] && grad[j] > 0.0)
            || (u[j] >= joint_box.upper[j] && grad[j] < 0.0);
        free[j] = !held;
    }
    free
}

/// Cholesky factor of `H[idx, idx] + μI` into `l`; false if it is not positive definite.
pub(super) fn cholesky(
    hess: &Hessian,
    idx: &[usize],
    mu: f64,
    l: &mut [[f64; MAX_DOF]; MAX_DOF],
) -> bool {
    let k = idx.len();
    for r in 0..k {
        for c in 0..=r {
            let mut v = hess[(idx[r], idx[c])];
            if r == c {
                v += mu;
            }
            v -= l[r][..c]
                .iter()
                .zip(&l[c][..c])
                .map(|(a, b)| a * b)
                .sum::<f64>();
            if r == c {
                if !(v > 0.0 && v.is_finite()) {
                    return false;
                }
                l[r][r] = v.sqrt();
            } else {
                l[r][c] = v / l[c][c];
            }
        }
    }
    true
}

/// Scratch matrices of [`MotionGenerator::solve_newton`].
pub(super) struct NewtonScratch {
    pub(super) hess: Hessian,
    pub(super) trial_hess: Hessian,
    pub(super) factor: Factor,
}

/// A Newton line search's trial point and its gradient.
pub(super) struct Trial {
    pub(super) q: [f64; MAX_DOF],
    pub(super) grad: [f64; MAX_DOF],
}

/// How a Newton iteration's line search ended.
pub(super) enum Search {
    /// A trial met Armijo's condition: its value (the point and gradient in [`Trial`]).
    Accepted(f64),
    /// The deadline passed: `u` is the best trial, if one improved on the start.
    Cut { improved: bool },
    /// No trial met Armijo's condition down to 1e-9 of the step.
    Failed,
}

/// The largest share of a final step's predicted decrease that the Hessian model's error bound
/// may reach for the step to be taken on the prediction, unevaluated: at half, the objective
/// is sure to fall by at least half the predicted decrease (to second order), where Armijo's
/// test would ask for 1e-4 of the slope's.
pub(super) const MODEL_TRUST: f64 = 0.5;

impl MotionGenerator {
    /// Projected Gauss–Newton from `u`, in place, until the Newton step is below
    /// `step_tolerance`, the iteration cap or the deadline. Each iteration: the free set (joints
    /// not held at a bound by the gradient), the damped Newton system on it, then a projected
    /// backtracking line search with Armijo's condition. `Err` on a non-finite value.
    // This, the target's solve, the approach, the report, the Newton direction and the FK are
    // kept out of line: inlined into `step_until` the tick cost 2 % more instructions. Its
    // per-iteration helpers (the free set, the final step, the line search) are inlined into it.
    #[inline(never)]
    pub(super) fn solve_newton(&mut self, u: &mut [f64]) -> Result<(Status, usize), SolveError> {
        let n = u.len();
        let mut grad = [0.0; MAX_DOF];
        let mut f = self
            .objective
            .eval_with_hessian(u, &mut grad[..n], &mut self.newton.hess);
        let mut trial = Trial {
            q: [0.0; MAX_DOF],
            grad: [0.0; MAX_DOF],
        };
        // With `final_step` 0 every step's end is evaluated: no step on a model's prediction.
        let linearise = self.settings.final_step > 0.0;
        for iteration in 0..self.settings.max_iterations {
            if !f.is_finite() {
                return Err(SolveError::NonFinite);
            }
            if iteration > 0 && self.deadline.passed() {
                return Ok((Status::TimeBudget, iteration));
            }
            let free = free_joints(&self.joint_box, u, &grad);
            let NewtonScratch { hess, factor, .. } = &mut *self.newton;
            let Some(mut step) = newton_direction(hess, &grad[..n], &free[..n], factor) else {
                return Err(SolveError::NonFinite);
            };
            let largest = step[..n].iter().fold(0.0_f64, |m, d| m.max(d.abs()));
            if largest <= self.settings.step_tolerance {
                return Ok((Status::Converged, iteration));
            }
            if largest <= self.settings.final_step
                && self.final_step(u, &step, &grad, f, &mut trial.q)
            {
                return Ok((Status::Converged, iteration + 1));
            }
            if linearise && self.may_trust(u, &step, &grad) {
                if let Some((d, m)) = self.linearised_step(u, &step, &grad) {
                    let step_l1: f64 = d[..n].iter().map(|x| x.abs()).sum();
                    if self.trusted(u, step_l1, m) {
                        for j in 0..n {
                            u[j] = self.joint_box.clamp(j, u[j] + d[j]);
                        }
                        self.predicted_loss = Some(f + m);
                        return Ok((Status::Converged, iteration + 1));
                    }
                    // Not trusted: the model's minimiser is the line search's first trial if
                    // it descends.
                    if (0..n).map(|j| grad[j] * d[j]).sum::<f64>() < 0.0 {
                        step = d;
                    }
                }
            }
            f = match self.line_search(u, &step, &grad, f, iteration == 0, &mut trial) {
                Search::Accepted(ft) => ft,
                Search::Cut { improved } => {
                    return Ok((Status::TimeBudget, iteration + usize::from(improved)));
                }
                // No decrease along the Newton direction down to 1e-9 of it: at a stationary
                // point to machine precision (or stuck); either way, stop here.
                Search::Failed => return Ok((Status::Converged, iteration + 1)),
            };
            let moved = (0..n).fold(0.0_f64, |m, j| m.max((trial.q[j] - u[j]).abs()));
            u.copy_from_slice(&trial.q[..n]);
            grad = trial.grad;
            let NewtonScratch {
                hess, trial_hess, ..
            } = &mut *self.newton;
            std::mem::swap(hess, trial_hess);
            if moved <= self.settings.step_tolerance {
                return Ok((Status::Converged, iteration + 1));
            }
        }
        Ok((Status::IterationCap, self.settings.max_iterations))
    }

    /// Whether a step from `u` of 1-norm `step_l1` whose model predicts the change `predicted`
    /// may be taken on that prediction: a decrease, and the model's error bound (the
    /// kinematics' curvature it leaves out) at most [`MODEL_TRUST`] of it.
    #[inline]
    fn trusted(&self, u: &[f64], step_l1: f64, predicted: f64) -> bool {
        predicted < 0.0
            && predicted.is_finite()
            && self
                .objective
                .model_error_bound(u, step_l1)
                .is_some_and(|bound| bound <= MODEL_TRUST * -predicted)
    }

    /// Whether a step from `u` near the Newton step `step` could be trusted: [`Self::trusted`]
    /// on the Gauss–Newton model's own prediction along `step`. Where
    /// the model's error bound is many times that prediction (a long step through curved
    /// kinematics, a distance at its wall), the linearised model would not be trusted either
    /// (measured on the obstacle study: the bound at 25 to 15,000 times the prediction where
    /// it was not; at most 0.5 where it was).
    #[inline]
    fn may_trust(&self, u: &[f64], step: &[f64; MAX_DOF], grad: &[f64; MAX_DOF]) -> bool {
        let n = u.len();
        let zero = [0.0; MAX_DOF];
        let slope: f64 = (0..n).map(|j| grad[j] * step[j]).sum();
        let predicted = slope + 0.5 * quadratic_form(&self.newton.hess, &step[..n], &zero[..n]);
        let step_l1: f64 = step[..n].iter().map(|x| x.abs()).sum();
        self.trusted(u, step_l1, predicted)
    }

    /// A final (small) Newton step: true if taken into `u`, on the model's prediction or its value.
    #[inline]
    pub(super) fn final_step(
        &mut self,
        u: &mut [f64],
        step: &[f64; MAX_DOF],
        grad: &[f64; MAX_DOF],
        f: f64,
        trial: &mut [f64; MAX_DOF],
    ) -> bool {
        let n = u.len();
        // Newton's next step would be below the step tolerance (measured on the 30 Hz example
        // circles: a 2e-5 to 5e-5 rad step is followed by one of 0.5e-7 to 1.5e-7), so its end
        // needs only its value, to check the decrease, not the derivatives that would find the
        // next step.
        let mut decrease = 0.0;
        for j in 0..n {
            trial[j] = self.joint_box.clamp(j, u[j] + step[j]);
            decrease += grad[j] * (trial[j] - u[j]);
        }
        // The model's change along it, `gᵀd + ½ dᵀHd`: where it predicts a decrease,
        // the step is taken on the prediction, without evaluating its end (measured on
        // the example circles: every such step decreased the objective, the prediction
        // within 5e-8 of the change, against decreases of 1e-12 to 2e-6).
        let predicted = decrease + 0.5 * quadratic_form(&self.newton.hess, &trial[..n], u);
        let step_l1: f64 = (0..n).map(|j| (trial[j] - u[j]).abs()).sum();
        if self.trusted(u, step_l1, predicted) {
            u.copy_from_slice(&trial[..n]);
            self.predicted_loss = Some(f + predicted);
            return true;
        }
        let ft = self.objective.value(&trial[..n]);
        if ft.is_finite() && ft <= f + 1e-4 * decrease {
            u.copy_from_slice(&trial[..n]);
            return true;
        }
        false
    }

    /// Projected backtracking line search with Armijo's condition from `u` (value `f`) on `step`.
    #[inline]
    pub(super) fn line_search(
        &mut self,
        u: &mut [f64],
        step: &[f64; MAX_DOF],
        grad: &[f64; MAX_DOF],
        f: f64,
        first: bool,
        trial: &mut Trial,
    ) -> Search {
        let n = u.len();
        let mut alpha = 1.0;
        // The best trial seen (lower than `f`, short of Armijo's condition), for a deadline.
        let mut best: Option<(f64, [f64; MAX_DOF])> = None;
        for _ in 0..30 {
            // The budget is hard: a long backtrack stops here, at the best point found —
            // except that a tick's first line search goes on until some trial improves on
            // the start (usually the first or second): otherwise a budget shorter than a
            // few evaluations (a debug build, an overloaded core) would never move the
            // robot. Overrun: those few evaluations, ~4 µs each in a release build.
            let must_progress = first && best.is_none();
            if !must_progress && self.deadline.passed() {
                if let Some((_, q)) = best {
                    u.copy_from_slice(&q[..n]);
                }
                return Search::Cut {
                    improved: best.is_some(),
                };
            }
            let mut decrease = 0.0;
            for j in 0..n {
                trial.q[j] = self.joint_box.clamp(j, u[j] + alpha * step[j]);
                decrease += grad[j] * (trial.q[j] - u[j]);
            }
            let ft = self.objective.eval_with_hessian(
                &trial.q[..n],
                &mut trial.grad[..n],
                &mut self.newton.trial_hess,
            );
            if ft.is_finite() && ft <= f + 1e-4 * decrease {
                return Search::Accepted(ft);
            }
            if ft.is_finite() && ft < best.map_or(f, |b| b.0) {
                best = Some((ft, trial.q));
            }
            alpha *= 0.5;
        }
        Search::Failed
    }
}
