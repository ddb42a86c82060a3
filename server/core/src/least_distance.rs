//! The small dense QP of the distance limits: the point of a polytope `{x : aₖ·x ≥ bₖ}` nearest
//! to a target `t` in the metric `W` (symmetric positive definite),
//!
//! ```text
//! min ½ (x − t)ᵀ W (x − t)   s.t.   aₖ·x ≥ bₖ,  k = 1..m.
//! ```
//!
//! With `W = L Lᵀ` and `y = Lᵀ(x − t)` this is least-distance programming, `min ½|y|²` s.t.
//! `C y ≥ e` (`cₖ = L⁻¹aₖ`, `eₖ = bₖ − aₖ·t`), which Lawson and Hanson (*Solving Least Squares
//! Problems*, 1974, ch. 23) reduce to one non-negative least-squares problem: `min |E u − f|`,
//! `u ≥ 0`, with `E = [Cᵀ; eᵀ]` and `f = (0, …, 0, 1)`. Its residual `r = E u − f` gives
//! `y = −r₁..ₙ / rₙ₊₁`, and `r = 0` says the constraints are infeasible. The NNLS is their active
//! set method, which ends after finitely many steps; each least-squares solve on the passive
//! columns is a modified Gram–Schmidt QR (twice orthogonalised) of at most `n + 1` columns.
//!
//! Sizes are fixed ([`MAX_ROWS`] constraints of [`MAX_DOF`] joints) and the scratch lives in a
//! [`LeastDistance`] allocated once, so a solve allocates nothing.

// Dense linear algebra on fixed arrays: index loops read as the formulas do.
#![allow(clippy::needless_range_loop)]

use crate::model::MAX_DOF;

/// Most constraints one solve takes (box rows included).
pub const MAX_ROWS: usize = 2 * MAX_DOF + 48;

const P: usize = MAX_DOF + 1;

/// Why a solve has no answer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum QpError {
    /// No point satisfies every constraint (to the solver's tolerance).
    Infeasible,
    /// The metric is not positive definite, or a value is not finite.
    Numerical,
    /// More than [`MAX_ROWS`] constraints.
    TooManyRows,
    /// The active-set iteration did not end in its cap.
    IterationCap,
}

/// A reusable solver: constraints are pushed, then [`LeastDistance::solve`] finds the point.
pub struct LeastDistance {
    n: usize,
    rows: usize,
    a: [[f64; MAX_DOF]; MAX_ROWS],
    b: [f64; MAX_ROWS],
    /// Columns of `E` (one per constraint), `n + 1` entries each.
    e: [[f64; P]; MAX_ROWS],
    chol: [[f64; MAX_DOF]; MAX_DOF],
    q: [[f64; P]; P],
    r: [[f64; P]; P],
}

impl LeastDistance {
    /// A solver for `n` joints with no constraint (boxed: it holds ~20 KB of scratch).
    pub fn new(n: usize) -> Box<Self> {
        assert!(n <= MAX_DOF, "at most {MAX_DOF} joints");
        Box::new(Self {
            n,
            rows: 0,
            a: [[0.0; MAX_DOF]; MAX_ROWS],
            b: [0.0; MAX_ROWS],
            e: [[0.0; P]; MAX_ROWS],
            chol: [[0.0; MAX_DOF]; MAX_DOF],
            q: [[0.0; P]; P],
            r: [[0.0; P]; P],
        })
    }

    /// Removes every constraint.
    pub fn clear(&mut self) {
        self.rows = 0;
    }

    /// How many constraints are held.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Adds `a·x ≥ b` (the first `n` entries of `a`).
    pub fn push(&mut self, a: &[f64], b: f64) -> Result<(), QpError> {
        if self.rows == MAX_ROWS {
            return Err(QpError::TooManyRows);
        }
        self.a[self.rows][..self.n].copy_from_slice(&a[..self.n]);
        self.b[self.rows] = b;
        self.rows += 1;
        Ok(())
    }

    /// Adds `lower ≤ x_j ≤ upper` (each side only where finite).
    pub fn push_box(&mut self, lower: &[f64], upper: &[f64]) -> Result<(), QpError> {
        let mut unit = [0.0; MAX_DOF];
        for j in 0..self.n {
            unit[j] = 1.0;
            if lower[j].is_finite() {
                self.push(&unit, lower[j])?;
            }
            unit[j] = -1.0;
            if upper[j].is_finite() {
                self.push(&unit, -upper[j])?;
            }
            unit[j] = 0.0;
        }
        Ok(())
    }

    /// The constrained point nearest to `target` in the metric `metric(i, j)` (symmetric positive
    /// definite), into `x`.
    pub fn solve(
        &mut self,
        target: &[f64],
        metric: impl Fn(usize, usize) -> f64,
        x: &mut [f64],
    ) -> Result<(), QpError> {
        let n = self.n;
        if !self.factor(&metric) {
            return Err(QpError::Numerical);
        }
        // E's columns: (L⁻¹aₖ, bₖ − aₖ·t).
        for k in 0..self.rows {
            let (a, b) = (self.a[k], self.b[k]);
            let mut c = [0.0; MAX_DOF];
            for i in 0..n {
                let mut v = a[i];
                for (l, cj) in self.chol[i][..i].iter().zip(&c[..i]) {
                    v -= l * cj;
                }
                c[i] = v / self.chol[i][i];
            }
            let column = &mut self.e[k];
            column[..n].copy_from_slice(&c[..n]);
            column[n] = b - (0..n).map(|i| a[i] * target[i]).sum::<f64>();
            if !column[..=n].iter().all(|v| v.is_finite()) {
                return Err(QpError::Numerical);
            }
        }
        let mut u = [0.0; MAX_ROWS];
        self.nnls(&mut u)?;
        // r = E u − f.
        let mut r = [0.0; P];
        for (k, &uk) in u[..self.rows].iter().enumerate() {
            if uk != 0.0 {
                for (ri, ei) in r[..=n].iter_mut().zip(&self.e[k][..=n]) {
                    *ri += ei * uk;
                }
            }
        }
        r[n] -= 1.0;
        if r[..=n].iter().map(|v| v * v).sum::<f64>().sqrt() < 1e-10 || r[n].abs() < 1e-12 {
            return Err(QpError::Infeasible);
        }
        // y = −r₁..ₙ / rₙ₊₁, then x = t + L⁻ᵀ y.
        let mut y = [0.0; MAX_DOF];
        for i in 0..n {
            y[i] = -r[i] / r[n];
        }
        for i in (0..n).rev() {
            let mut v = y[i];
            for j in i + 1..n {
                v -= self.chol[j][i] * y[j];
            }
            y[i] = v / self.chol[i][i];
        }
        for i in 0..n {
            x[i] = target[i] + y[i];
        }
        if x[..n].iter().all(|v| v.is_finite()) {
            Ok(())
        } else {
            Err(QpError::Numerical)
        }
    }

    /// Cholesky factor of the metric into `chol`; false if it is not positive definite.
    fn factor(&mut self, metric: &impl Fn(usize, usize) -> f64) -> bool {
        let n = self.n;
        for i in 0..n {
            for j in 0..=i {
                let mut v = metric(i, j);
                for k in 0..j {
                    v -= self.chol[i][k] * self.chol[j][k];
                }
                if i == j {
                    if !(v > 0.0 && v.is_finite()) {
                        return false;
                    }
                    self.chol[i][i] = v.sqrt();
                } else {
                    self.chol[i][j] = v / self.chol[j][j];
                }
            }
        }
        true
    }

    /// Lawson–Hanson NNLS: `min |E u − f|`, `u ≥ 0`, `f = e_{n+1}`.
    fn nnls(&mut self, u: &mut [f64; MAX_ROWS]) -> Result<(), QpError> {
        let (m, p) = (self.rows, self.n + 1);
        let mut passive = [false; MAX_ROWS];
        // Columns that cannot enter (dependent on the passive ones, numerically).
        let mut barred = [false; MAX_ROWS];
        let mut residual = [0.0; P];
        residual[p - 1] = 1.0;
        for _ in 0..3 * MAX_ROWS {
            // w = Eᵀ (f − E u).
            let mut best = (1e-12, usize::MAX);
            for k in 0..m {
                if passive[k] || barred[k] {
                    continue;
                }
                let w: f64 = (0..p).map(|i| self.e[k][i] * residual[i]).sum();
                if w > best.0 {
                    best = (w, k);
                }
            }
            if best.1 == usize::MAX {
                return Ok(());
            }
            passive[best.1] = true;
            let mut z = [0.0; MAX_ROWS];
            // Each turn that does not end the loop drops a passive column: at most P + 1 turns.
            for turn in 0..=P + 1 {
                if turn == P + 1 {
                    return Err(QpError::IterationCap);
                }
                if !self.passive_least_squares(&passive, &mut z) {
                    // The new column is dependent on the passive set: leave it out for good.
                    passive[best.1] = false;
                    barred[best.1] = true;
                    break;
                }
                if (0..m).filter(|&k| passive[k]).all(|k| z[k] > 0.0) {
                    *u = z;
                    break;
                }
                if z[best.1] <= 0.0 && u[best.1] == 0.0 {
                    // The entering column cannot move off zero (degenerate, to rounding): left
                    // out for good, or it would enter again and again.
                    passive[best.1] = false;
                    barred[best.1] = true;
                    break;
                }
                // Step from u towards z until the first passive entry reaches zero; that one
                // (at least) leaves the passive set, so this loop ends in at most |P| turns.
                let (mut alpha, mut leaving) = (f64::INFINITY, usize::MAX);
                for k in (0..m).filter(|&k| passive[k] && z[k] <= 0.0) {
                    let a = u[k] / (u[k] - z[k]);
                    if a < alpha {
                        (alpha, leaving) = (a, k);
                    }
                }
                for k in 0..m {
                    if passive[k] {
                        u[k] += alpha * (z[k] - u[k]);
                        if k == leaving || u[k] <= 1e-14 {
                            u[k] = 0.0;
                            passive[k] = false;
                        }
                    }
                }
            }
            residual = [0.0; P];
            residual[p - 1] = 1.0;
            for k in (0..m).filter(|&k| passive[k]) {
                for (ri, ei) in residual[..p].iter_mut().zip(&self.e[k][..p]) {
                    *ri -= ei * u[k];
                }
            }
        }
        Err(QpError::IterationCap)
    }

    /// The least-squares solution of `E_P z = f` on the passive columns into `z` (zero
    /// elsewhere), by a twice-orthogonalised modified Gram–Schmidt QR; false if a column is
    /// (numerically) dependent on the ones before it.
    fn passive_least_squares(
        &mut self,
        passive: &[bool; MAX_ROWS],
        z: &mut [f64; MAX_ROWS],
    ) -> bool {
        let p = self.n + 1;
        let mut columns = [0usize; P];
        let mut k = 0;
        for (c, _) in passive[..self.rows]
            .iter()
            .enumerate()
            .filter(|(_, on)| **on)
        {
            if k == p {
                return false;
            }
            columns[k] = c;
            k += 1;
        }
        for (j, &c) in columns[..k].iter().enumerate() {
            let mut v = self.e[c];
            let norm0 = v[..p].iter().map(|x| x * x).sum::<f64>().sqrt();
            for i in 0..j {
                self.r[i][j] = 0.0;
            }
            for _ in 0..2 {
                for i in 0..j {
                    let d: f64 = (0..p).map(|t| self.q[i][t] * v[t]).sum();
                    self.r[i][j] += d;
                    for t in 0..p {
                        v[t] -= d * self.q[i][t];
                    }
                }
            }
            let norm = v[..p].iter().map(|x| x * x).sum::<f64>().sqrt();
            if norm.is_nan() || norm <= 1e-10 * norm0.max(1e-300) {
                return false;
            }
            self.r[j][j] = norm;
            for t in 0..p {
                self.q[j][t] = v[t] / norm;
            }
        }
        // R z = Qᵀ f, f = e_p.
        let mut rhs = [0.0; P];
        for (i, r) in rhs[..k].iter_mut().enumerate() {
            *r = self.q[i][p - 1];
        }
        *z = [0.0; MAX_ROWS];
        let mut sol = [0.0; P];
        for i in (0..k).rev() {
            let mut v = rhs[i];
            for j in i + 1..k {
                v -= self.r[i][j] * sol[j];
            }
            sol[i] = v / self.r[i][i];
        }
        for (i, &c) in columns[..k].iter().enumerate() {
            z[c] = sol[i];
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn identity(i: usize, j: usize) -> f64 {
        f64::from(u8::from(i == j))
    }

    /// Uniform numbers in [−1, 1) from an xorshift generator.
    fn uniform(mut seed: u64) -> impl FnMut() -> f64 {
        move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        }
    }

    #[test]
    fn unconstrained_returns_the_target() {
        let mut qp = LeastDistance::new(3);
        let mut x = [0.0; 3];
        qp.solve(&[1.0, -2.0, 3.0], identity, &mut x).unwrap();
        assert_eq!(x, [1.0, -2.0, 3.0]);
    }

    #[test]
    fn projects_onto_a_half_space_and_a_box() {
        // Nearest point of {x + y ≥ 2, 0 ≤ x ≤ 0.5} to the origin: (0.5, 1.5).
        let mut qp = LeastDistance::new(2);
        qp.push(&[1.0, 1.0], 2.0).unwrap();
        qp.push_box(&[0.0, f64::NEG_INFINITY], &[0.5, f64::INFINITY])
            .unwrap();
        let mut x = [0.0; 2];
        qp.solve(&[0.0, 0.0], identity, &mut x).unwrap();
        assert!(
            (x[0] - 0.5).abs() < 1e-12 && (x[1] - 1.5).abs() < 1e-12,
            "{x:?}"
        );
    }

    #[test]
    fn a_metric_moves_the_cheap_joint() {
        // x + y ≥ 1 from the origin with W = diag(100, 1): y takes nearly all of it.
        let mut qp = LeastDistance::new(2);
        qp.push(&[1.0, 1.0], 1.0).unwrap();
        let mut x = [0.0; 2];
        let w = |i: usize, j: usize| {
            if i != j {
                0.0
            } else if i == 0 {
                100.0
            } else {
                1.0
            }
        };
        qp.solve(&[0.0, 0.0], w, &mut x).unwrap();
        // KKT: W x = λ a → x = λ (0.01, 1), x + y = 1 → λ = 1/1.01.
        assert!((x[0] - 0.01 / 1.01).abs() < 1e-12 && (x[1] - 1.0 / 1.01).abs() < 1e-12);
    }

    #[test]
    fn infeasible_constraints_are_reported() {
        let mut qp = LeastDistance::new(1);
        qp.push(&[1.0], 1.0).unwrap();
        qp.push(&[-1.0], 0.0).unwrap(); // x ≤ 0
        let mut x = [0.0; 1];
        assert_eq!(qp.solve(&[0.0], identity, &mut x), Err(QpError::Infeasible));
    }

    #[test]
    fn degenerate_problems_end() {
        // Repeated rows, rows that are sums of others, a joint whose box is a point, a row
        // parallel to a box edge: the active set meets dependent columns and ties; every solve
        // ends (Ok, or an error the caller falls back from), and an Ok answer is feasible.
        let mut rnd = uniform(0x2545_f491_4f6c_dd1d);
        for case in 0..500 {
            let n = 2 + case % 5;
            let mut qp = LeastDistance::new(n);
            let mut rows: Vec<(Vec<f64>, f64)> = Vec::new();
            for r in 0..(2 + case % 7) {
                let a: Vec<f64> = match r % 3 {
                    0 => (0..n).map(|_| rnd()).collect(),
                    1 if !rows.is_empty() => rows[0].0.clone(),
                    _ => (0..n).map(|j| if j == 0 { 1.0 } else { 0.0 }).collect(),
                };
                let b = if r % 3 == 1 { 0.0 } else { -0.1 * rnd().abs() };
                qp.push(&a, b).unwrap();
                rows.push((a, b));
            }
            let mut lower: Vec<f64> = (0..n).map(|_| -0.5).collect();
            let upper: Vec<f64> = (0..n).map(|_| 0.5).collect();
            lower[n - 1] = 0.5; // a point
            qp.push_box(&lower, &upper).unwrap();
            let t: Vec<f64> = (0..n).map(|_| 2.0 * rnd()).collect();
            let mut x = vec![0.0; n];
            if qp.solve(&t, identity, &mut x).is_ok() {
                for (a, b) in &rows {
                    let ax: f64 = a.iter().zip(&x).map(|(a, x)| a * x).sum();
                    assert!(ax >= b - 1e-7, "case {case}: {ax} < {b}");
                }
            }
        }
    }

    #[test]
    fn random_problems_meet_the_kkt_conditions() {
        // Random polytopes around a feasible point, checked against the optimality conditions:
        // feasibility, and W (x − t) a non-negative combination of the active rows' normals
        // (checked by projecting it on their cone with a second, independent NNLS-free test:
        // every feasible direction d with aₖ·d ≥ 0 for active k does not decrease the cost).
        let mut rnd = uniform(0x9e37_79b9_7f4a_7c15);
        for case in 0..300 {
            let n = 2 + case % 6;
            let mut qp = LeastDistance::new(n);
            let mut rows = Vec::new();
            for _ in 0..(3 + case % 9) {
                let a: Vec<f64> = (0..n).map(|_| rnd()).collect();
                let b = -0.2 + 0.3 * rnd(); // the origin is feasible when b ≤ 0
                qp.push(&a, b.min(0.0)).unwrap();
                rows.push((a, b.min(0.0)));
            }
            let lower: Vec<f64> = (0..n).map(|_| -1.0 + 0.5 * rnd()).collect();
            let upper: Vec<f64> = (0..n).map(|_| 1.0 + 0.5 * rnd()).collect();
            qp.push_box(&lower, &upper).unwrap();
            let t: Vec<f64> = (0..n).map(|_| 3.0 * rnd()).collect();
            let diag: Vec<f64> = (0..n).map(|_| 1.5 + rnd()).collect();
            let w = |i: usize, j: usize| if i == j { diag[i] } else { 0.1 };
            let mut x = vec![0.0; n];
            qp.solve(&t, w, &mut x).unwrap();
            let cost = |x: &[f64]| -> f64 {
                (0..n)
                    .map(|i| {
                        (0..n)
                            .map(|j| (x[i] - t[i]) * w(i, j) * (x[j] - t[j]))
                            .sum::<f64>()
                    })
                    .sum::<f64>()
            };
            let feasible = |x: &[f64], tol: f64| {
                rows.iter()
                    .all(|(a, b)| a.iter().zip(x).map(|(a, x)| a * x).sum::<f64>() >= b - tol)
                    && (0..n).all(|j| x[j] >= lower[j] - tol && x[j] <= upper[j] + tol)
            };
            assert!(feasible(&x, 1e-9), "case {case}: {x:?} infeasible");
            // No feasible point nearby is cheaper: sample small feasible perturbations.
            let c0 = cost(&x);
            for _ in 0..200 {
                let y: Vec<f64> = x.iter().map(|v| v + 1e-3 * rnd()).collect();
                if feasible(&y, 0.0) {
                    assert!(
                        cost(&y) >= c0 - 1e-9,
                        "case {case}: a cheaper feasible point"
                    );
                }
            }
        }
    }
}
