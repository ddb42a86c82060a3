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

use crate::losses::{Goal, Jet};
use crate::model::MAX_DOF;
use crate::settings::{LossParams, TaskKind, TaskLosses, TaskSettings};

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
    /// Where the rows of the tasks go, with a Hessian model (see [`ModelRows`]).
    rows: Option<&'a mut ModelRows>,
}

/// The most rows [`ModelRows`] holds: six pose DoFs per chain and 48 distances, joint ranges,
/// look-at angles, velocities and accelerations.
pub const MAX_ROWS: usize = 6 * crate::goals::MAX_CHAINS + 48;

/// One task function of an evaluation: its value `χ`, gradient `∇χ` (first `n` entries) and
/// goal, with the weighted jet of its loss there.
#[derive(Clone, Copy, Debug)]
pub struct Row {
    /// The task kind (its weight and loss parameters).
    pub kind: TaskKind,
    /// The goal (its loss).
    pub goal: Goal,
    /// `χ`.
    pub chi: f64,
    /// `w f`, `w f'`, `w f''` at `χ`.
    pub jet: Jet,
    /// `∇χ`.
    pub v: [f64; MAX_DOF],
}

/// The task functions of an evaluation with a Hessian model whose losses the Newton solve
/// models exactly along their linearisation: every task with a scalar function and a goal
/// (pose DoFs, distances, joint ranges, the look-at angle, velocities and accelerations in
/// their walls) but manipulability (a wide Groove) and the smoothness tasks inside their
/// walls (linear in `q`, their losses near-quadratic over a step there). A task too many for
/// [`MAX_ROWS`] makes them incomplete, and the model is not used.
#[derive(Clone, Debug)]
pub struct ModelRows {
    rows: Vec<Row>,
    complete: bool,
}

impl Default for ModelRows {
    fn default() -> Self {
        Self {
            rows: Vec::with_capacity(MAX_ROWS),
            complete: false,
        }
    }
}

impl ModelRows {
    /// Emptied, for a new evaluation.
    pub fn clear(&mut self) {
        self.rows.clear();
        self.complete = true;
    }

    /// Whether every modelled task of the evaluation is in.
    pub fn is_complete(&self) -> bool {
        self.complete
    }

    /// The modelled tasks along their linearisation, less their Gauss–Newton terms: at a step
    /// `d` of the `n` joints, per row with `s = ∇χᵀd`, `w f(χ + s) − w f(χ) − w f'(χ) s −
    /// ½ w f''⁺(χ) s²`. Added to the Gauss–Newton model `F + gᵀd + ½ dᵀHd`, this makes the
    /// model whose losses are exact along the linearised task functions. With `derivatives`,
    /// its gradient in `d` and the change of its Hessian model,
    /// `(w f''⁺(χ + s) − w f''⁺(χ)) ∇χ ∇χᵀ` (lower triangle only), are added to them.
    pub fn correction(
        &self,
        n: usize,
        d: &[f64; MAX_DOF],
        settings: &TaskSettings,
        derivatives: Option<(&mut [f64; MAX_DOF], &mut Hessian)>,
    ) -> f64 {
        match n {
            6 => self.correction_of::<6>(n, d, settings, derivatives),
            7 => self.correction_of::<7>(n, d, settings, derivatives),
            _ => self.correction_of::<0>(n, d, settings, derivatives),
        }
    }

    /// [`Self::correction`] for exactly `N` joints (`N = 0`: any number), so that the common
    /// sizes' loops unroll.
    #[inline(always)]
    fn correction_of<const N: usize>(
        &self,
        n: usize,
        d: &[f64; MAX_DOF],
        settings: &TaskSettings,
        mut derivatives: Option<(&mut [f64; MAX_DOF], &mut Hessian)>,
    ) -> f64 {
        let n = if N == 0 { n } else { N };
        let mut value = 0.0;
        for row in &self.rows {
            let v = &row.v;
            let mut s = 0.0;
            for j in 0..n {
                s += v[j] * d[j];
            }
            let (f0, df0, d2f0) = row.jet;
            let c0 = d2f0.max(0.0);
            let (w, loss) = (settings.weights[row.kind], &settings.losses[row.kind]);
            let (f, df, d2f) = weighted_jet(&row.goal, row.chi + s, w, loss);
            value += f - f0 - df0 * s - 0.5 * c0 * s * s;
            let Some((grad, hess)) = derivatives.as_mut() else {
                continue;
            };
            let slope = df - df0 - c0 * s;
            for j in 0..n {
                grad[j] += slope * v[j];
            }
            let k = d2f.max(0.0) - c0;
            if k != 0.0 {
                let entries = hess.as_mut_slice();
                for c in 0..n {
                    let vc = k * v[c];
                    for r in c..n {
                        entries[c * MAX_DOF + r] += vc * v[r];
                    }
                }
            }
        }
        value
    }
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
            rows: None,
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

    /// These terms recording their tasks' rows into `rows` (cleared first; see [`ModelRows`]).
    pub fn with_rows(mut self, rows: &'a mut ModelRows) -> Self {
        rows.clear();
        self.rows = Some(rows);
        self
    }

    /// Whether the tasks' rows are recorded (see [`ModelRows`]).
    #[inline]
    pub fn records_rows(&self) -> bool {
        self.rows.is_some()
    }

    /// Records a task function's row where rows are asked for: its `goal`, value `chi`, the
    /// weighted `jet` of its loss there and its gradient `v` (zero beyond the `n` joints). With more rows than [`MAX_ROWS`], the rows are incomplete.
    #[inline]
    pub fn add_row(&mut self, kind: TaskKind, goal: &Goal, chi: f64, jet: Jet, v: &[f64; MAX_DOF]) {
        let Some(rows) = self.rows.as_deref_mut() else {
            return;
        };
        if rows.rows.len() == MAX_ROWS {
            rows.complete = false;
            return;
        }
        rows.rows.push(Row {
            kind,
            goal: *goal,
            chi,
            jet,
            v: *v,
        });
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
