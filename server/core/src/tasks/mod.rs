//! Task functions of §IV-C, one file per kind. Each file has the task's value `χ(q)` with its
//! analytic gradient, and its `add_terms`: the weighted loss `w f(χ)`, its gradient
//! `w f'(χ) ∇χ` and its Hessian-model term `w max(f''(χ), 0) ∇χ ∇χᵀ`, added to [`Terms`].
//! The objective only sums them.

pub mod joint_range;
pub mod look_at;
pub mod manipulability;
pub mod pose;
pub mod self_collision;
pub mod smoothness;
pub mod world_collision;

use crate::losses::Goal;
use crate::model::MAX_DOF;
use crate::settings::{LossParams, TaskKind, TaskLosses};

/// The solver's Gauss–Newton model of `∇²F`: `Σ w f''⁺(χ) ∇χ ∇χᵀ` (only the first `dof` rows
/// and columns are used).
pub type Hessian = nalgebra::SMatrix<f64, MAX_DOF, MAX_DOF>;

/// What one evaluation of the objective accumulates: `F`, and where asked for, `∇F`, the
/// Hessian model and the per-kind breakdown. Allocates nothing.
pub struct Terms<'a> {
    n: usize,
    total: f64,
    grad: Option<&'a mut [f64]>,
    hess: Option<&'a mut Hessian>,
    parts: Option<&'a mut TaskLosses>,
    /// A bound on the curvature the Hessian model leaves out (see [`Terms::add_neglected`]).
    neglected: f64,
    /// How far any point of the robot can be from a joint axis (m): the scale of the task
    /// functions' second derivatives.
    reach: f64,
}

impl<'a> Terms<'a> {
    /// Empty terms over `n` joints; `grad` (length `n`) and the first `n × n` block of `hess`
    /// are zeroed. A Hessian implies a gradient.
    pub fn new(
        n: usize,
        grad: Option<&'a mut [f64]>,
        hess: Option<&'a mut Hessian>,
        parts: Option<&'a mut TaskLosses>,
    ) -> Self {
        debug_assert!(
            hess.is_none() || grad.is_some(),
            "a Hessian needs a gradient"
        );
        let mut terms = Self {
            n,
            total: 0.0,
            grad,
            hess,
            parts,
            neglected: 0.0,
            reach: 1.0,
        };
        if let Some(g) = terms.grad.as_deref_mut() {
            g[..n].fill(0.0);
        }
        if let Some(h) = terms.hess.as_deref_mut() {
            // Column by column (the storage is column-major, MAX_DOF rows): a view's strided
            // iterator cost ~400 instructions an evaluation.
            let entries = h.as_mut_slice();
            for c in 0..n {
                entries[c * MAX_DOF..c * MAX_DOF + n].fill(0.0);
            }
        }
        terms
    }

    /// These terms with this reach (see [`Terms::reach`]).
    pub fn with_reach(mut self, reach: f64) -> Self {
        self.reach = reach;
        self
    }

    /// How far any point of the robot can be from a joint axis (m): a point's second
    /// derivative in the joints, `|∂²p/∂q_i∂q_j|`, is at most this.
    #[inline]
    pub fn reach(&self) -> f64 {
        self.reach
    }

    /// Records a task's slope `w f'(χ)` and a bound `κ` on its function's second derivatives
    /// (`|dᵀ ∇²χ d| ≤ κ ‖d‖₁²`): the Gauss–Newton model leaves out `w f'(χ) ∇²χ`, so over a step
    /// `d` it is off by at most `½ Σ |w f'| κ ‖d‖₁²` plus the loss's own third-order change
    /// (see [`Terms::neglected`]). Only with a gradient.
    #[inline]
    pub fn add_neglected(&mut self, slope: f64, curvature: f64) {
        if self.grad.is_some() {
            self.neglected += slope.abs() * curvature;
        }
    }

    /// `Σ |w f'| κ` so far: the Hessian model's error over a step `d` is at most this times
    /// `½ ‖d‖₁²` (to second order).
    #[inline]
    pub fn neglected(&self) -> f64 {
        self.neglected
    }

    /// The number of joints.
    #[inline]
    pub fn dof(&self) -> usize {
        self.n
    }

    /// Whether the gradient is asked for.
    #[inline]
    pub fn wants_gradient(&self) -> bool {
        self.grad.is_some()
    }

    /// Whether the Hessian model is asked for.
    #[inline]
    pub fn wants_hessian(&self) -> bool {
        self.hess.is_some()
    }

    /// `F` so far.
    #[inline]
    pub fn total(&self) -> f64 {
        self.total
    }

    /// Adds a weighted loss value `w f` of `kind`.
    #[inline]
    pub fn add_value(&mut self, kind: TaskKind, value: f64) {
        self.total += value;
        if let Some(p) = self.parts.as_deref_mut() {
            p[kind] += value;
        }
    }

    /// `∇F[j] += g`.
    #[inline]
    pub fn add_gradient_at(&mut self, j: usize, g: f64) {
        if let Some(grad) = self.grad.as_deref_mut() {
            grad[j] += g;
        }
    }

    /// `∇F += s · v` over the first `n` entries of `v`.
    #[inline]
    pub fn add_gradient(&mut self, s: f64, v: &[f64]) {
        if let Some(grad) = self.grad.as_deref_mut() {
            for (g, x) in grad[..self.n].iter_mut().zip(v) {
                *g += s * x;
            }
        }
    }

    /// `H += s · v vᵀ` over the first `n` entries, for `s > 0` (the positive part of a loss
    /// curvature, so the model stays positive semi-definite).
    #[inline]
    pub fn add_curvature(&mut self, s: f64, v: &[f64]) {
        let Some(h) = self.hess.as_deref_mut() else {
            return;
        };
        if s <= 0.0 {
            return;
        }
        // The common sizes with the loops' lengths known, so that they unroll.
        match self.n {
            6 => add_outer::<6>(h, s, v),
            7 => add_outer::<7>(h, s, v),
            n => {
                for r in 0..n {
                    let vr = s * v[r];
                    if vr == 0.0 {
                        continue;
                    }
                    for c in 0..n {
                        h[(r, c)] += vr * v[c];
                    }
                }
            }
        }
    }

    /// `H += Σ s_k v_k v_kᵀ` over the first `n` entries and the rows with `s_k > 0`, in one
    /// pass over `H` (each entry loaded and stored once, not once a row): the same sums in the
    /// same order as [`Terms::add_curvature`] row after row (a row without curvature adds
    /// exact zeros).
    #[inline]
    pub fn add_curvatures<const M: usize>(&mut self, s: &[f64; M], v: &[[f64; MAX_DOF]; M]) {
        let Some(h) = self.hess.as_deref_mut() else {
            return;
        };
        let scales = s.map(|k| if k > 0.0 { k } else { 0.0 });
        match self.n {
            6 => add_outers::<6, M>(h, &scales, v),
            7 => add_outers::<7, M>(h, &scales, v),
            n => {
                for (k, row) in scales.iter().zip(v) {
                    for r in 0..n {
                        let vr = k * row[r];
                        if vr == 0.0 {
                            continue;
                        }
                        for c in 0..n {
                            h[(r, c)] += vr * row[c];
                        }
                    }
                }
            }
        }
    }

    /// `H[j, j] += s` (a task whose `∇χ` is the unit vector of joint `j`); `s` is taken as given.
    #[inline]
    pub fn add_diagonal(&mut self, j: usize, s: f64) {
        if let Some(h) = self.hess.as_deref_mut() {
            h[(j, j)] += s;
        }
    }
}

/// `H += s · v vᵀ` over the first `N` rows and columns.
#[inline(always)]
fn add_outer<const N: usize>(h: &mut Hessian, s: f64, v: &[f64]) {
    let v: &[f64; N] = v[..N].try_into().expect("N entries");
    for c in 0..N {
        let vc = s * v[c];
        for r in 0..N {
            h[(r, c)] += vc * v[r];
        }
    }
}

/// [`add_outer`] of each row in turn, in one pass over the first `N` rows and columns.
#[inline(always)]
fn add_outers<const N: usize, const M: usize>(
    h: &mut Hessian,
    s: &[f64; M],
    v: &[[f64; MAX_DOF]; M],
) {
    for c in 0..N {
        let mut vc = [0.0; M];
        for k in 0..M {
            vc[k] = s[k] * v[k][c];
        }
        for r in 0..N {
            let mut x = h[(r, c)];
            for k in 0..M {
                x += vc[k] * v[k][r];
            }
            h[(r, c)] = x;
        }
    }
}

/// `w f(χ)`, `w f'(χ)`, `w f''(χ)` of a goal's loss.
#[inline]
pub fn weighted_jet(goal: &Goal, chi: f64, weight: f64, loss: &LossParams) -> (f64, f64, f64) {
    let (f, df, d2f) = goal.jet(chi, loss);
    (weight * f, weight * df, weight * d2f)
}
