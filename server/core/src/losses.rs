//! The paper's loss functions (§IV-A basic, §IV-B parametric), each returning its value and its
//! derivative with respect to the task value `χ`.
//!
//! | paper | here | goal |
//! | --- | --- | --- |
//! | Eq. 6 Gaussian | [`gaussian`] | `g` |
//! | Eq. 7 Wall | [`wall`] | `[l, u]` |
//! | Eq. 8 Polynomial | [`polynomial`] | `g` |
//! | Eq. 9 Groove | [`groove`] | specific goal `g` |
//! | Eq. 10 Swamp | [`swamp`] | range `[l, u]` of equally valid goals |
//! | Eq. 11 Swamp Groove | [`swamp_groove`] | range `[l, u]` with a preferred goal `g` inside |
//!
//! The range functions use the scaled value `χ' = (2χ − l − u)/(u − l)`. A one-sided range
//! (`u = +∞` or `l = −∞`) has no centre; following the math notes, the wall is given a finite
//! width `2s` (`[l, l + 2s]` or `[u − 2s, u]`) and `χ'` is held at 0 (the swamp floor) beyond the
//! centre. Since the wall term is flat to order `n − 1` at `χ' = 0`, the join is smooth.

use thiserror::Error;

use crate::settings::LossParams;

/// Why a loss cannot be built.
#[derive(Clone, Copy, Debug, Error, PartialEq)]
pub enum LossError {
    /// A bound or goal is NaN.
    #[error("a bound or goal is NaN")]
    NaN,
    /// `l > u`.
    #[error("range lower bound {l} is above upper bound {u}")]
    EmptyRange {
        /// Lower bound.
        l: f64,
        /// Upper bound.
        u: f64,
    },
    /// The preferred goal is outside the range.
    #[error("preferred goal {g} is outside the range [{l}, {u}]")]
    PreferredOutside {
        /// Lower bound.
        l: f64,
        /// Upper bound.
        u: f64,
        /// Preferred goal.
        g: f64,
    },
    /// A specific goal is not finite.
    #[error("goal {0} is not finite")]
    InfiniteGoal(f64),
}

/// Value, first and second derivative of a loss at `χ`.
pub type Jet = (f64, f64, f64);

/// Below this, [`exp_neg`] is its Taylor polynomial.
const EXP_SERIES_BELOW: f64 = 0.0625;

/// `exp(−t)` for `t ≥ 0`. Below 1/16 (where the losses' Gaussians and walls spend most calls:
/// a pose error under 3.5 mm, a joint's per-tick velocity under 0.035 rad) a Taylor polynomial
/// whose remainder is below 1e-18 (under 0.01 ulp of a result near 1): of degree 9 there
/// (`t¹⁰/10!` < 3e-19), 7 below 2⁻⁶ (`t⁸/8!` < 9e-20), 5 below 2⁻¹⁰ (`t⁶/6!` < 2e-21) and 3
/// below 2⁻²⁰ (`t⁴/4!` < 4e-26), at a fifth to a tenth of libm's instructions; above, libm's.
#[inline]
pub fn exp_neg(t: f64) -> f64 {
    /// `Σ_{k ≤ K} (−t)^k / k!` by Horner's rule.
    #[inline(always)]
    fn taylor<const K: usize>(t: f64) -> f64 {
        const INVERSE_FACTORIALS: [f64; 10] = [
            1.0,
            1.0,
            1.0 / 2.0,
            1.0 / 6.0,
            1.0 / 24.0,
            1.0 / 120.0,
            1.0 / 720.0,
            1.0 / 5040.0,
            1.0 / 40320.0,
            1.0 / 362880.0,
        ];
        let x = -t;
        let mut p = INVERSE_FACTORIALS[K];
        for k in (0..K).rev() {
            p = p * x + INVERSE_FACTORIALS[k];
        }
        p
    }
    if t < EXP_SERIES_BELOW {
        if t < 1.0 / 1_048_576.0 {
            taylor::<3>(t)
        } else if t < 1.0 / 1024.0 {
            taylor::<5>(t)
        } else if t < 1.0 / 64.0 {
            taylor::<7>(t)
        } else {
            taylor::<9>(t)
        }
    } else {
        (-t).exp()
    }
}

/// `x^k` for an even `k ≥ 0` (the losses' exponents are even), by squaring, inline.
#[inline]
pub fn powi_even(x: f64, k: i32) -> f64 {
    debug_assert!(k >= 0 && k % 2 == 0);
    let mut base = x * x;
    let mut e = k / 2;
    let mut r = 1.0;
    while e > 0 {
        if e & 1 == 1 {
            r *= base;
        }
        base *= base;
        e >>= 1;
    }
    r
}

/// Eq. 6: `f = −exp(−(χ − g)²/2c²)`.
#[inline]
pub fn gaussian(chi: f64, g: f64, c: f64) -> (f64, f64) {
    let (f, d, _) = gaussian_jet(chi, g, c);
    (f, d)
}

/// Eq. 6 with its second derivative `e/c² · (1 − d²/c²)`.
#[inline]
pub fn gaussian_jet(chi: f64, g: f64, c: f64) -> Jet {
    let d = chi - g;
    let c2 = c * c;
    let e = exp_neg(d * d / (2.0 * c2));
    (-e, d / c2 * e, e / c2 * (1.0 - d * d / c2))
}

/// Eq. 8: `f = a2 (χ − g)^m`.
#[inline]
pub fn polynomial(chi: f64, g: f64, a2: f64, m: i32) -> (f64, f64) {
    let (f, d, _) = polynomial_jet(chi, g, a2, m);
    (f, d)
}

/// Eq. 8 with its second derivative `a2 m (m − 1) (χ − g)^(m−2)`.
#[inline]
pub fn polynomial_jet(chi: f64, g: f64, a2: f64, m: i32) -> Jet {
    let d = chi - g;
    let dm2 = powi_even(d, m - 2);
    let mf = f64::from(m);
    (
        a2 * dm2 * d * d,
        a2 * mf * dm2 * d,
        a2 * mf * (mf - 1.0) * dm2,
    )
}

/// The scaled value `χ'` of a range and `dχ'/dχ`, with the one-sided rule (see the module doc).
#[inline]
pub fn scaled(chi: f64, l: f64, u: f64, one_sided_width: f64) -> (f64, f64) {
    match (l.is_finite(), u.is_finite()) {
        (true, true) => {
            let k = 2.0 / (u - l);
            ((2.0 * chi - l - u) / (u - l), k)
        }
        (true, false) => {
            let x = (chi - l) / one_sided_width - 1.0;
            if x < 0.0 {
                (x, 1.0 / one_sided_width)
            } else {
                (0.0, 0.0)
            }
        }
        (false, true) => {
            let x = (chi - u) / one_sided_width + 1.0;
            if x > 0.0 {
                (x, 1.0 / one_sided_width)
            } else {
                (0.0, 0.0)
            }
        }
        (false, false) => (0.0, 0.0),
    }
}

/// `x^(n−2)` for an even `n ≥ 2`, with the paper's `n = 20` (every wall's default) unrolled.
#[inline(always)]
fn wall_power(x: f64, n: i32) -> f64 {
    if n == 20 {
        let x2 = x * x;
        let x4 = x2 * x2;
        let x8 = x4 * x4;
        x8 * x8 * x2
    } else {
        powi_even(x, n - 2)
    }
}

/// `1 − exp(−(x/b)ⁿ)` and its first and second derivatives in `x`.
#[inline]
fn wall_unit(x: f64, n: i32, b: f64) -> Jet {
    let xb = x / b;
    let nf = f64::from(n);
    let xbn2 = wall_power(xb, n);
    let xbn1 = xbn2 * xb;
    let t = xbn1 * xb;
    // Deep inside the range `exp(−t) = 1 − t` to within t²/2 < 5e-25: skip the exponential
    // (the common case for the smoothness tasks, evaluated for every joint at every step).
    let e = if t < 1e-12 { 1.0 - t } else { exp_neg(t) };
    let d1 = nf * xbn1 / b;
    (
        1.0 - e,
        e * d1,
        e * (nf * (nf - 1.0) * xbn2 / (b * b) - d1 * d1),
    )
}

/// Eq. 7: `f = a1 (1 − exp(−χ'ⁿ/bⁿ))`.
#[inline]
pub fn wall(chi: f64, l: f64, u: f64, p: &LossParams) -> (f64, f64) {
    let (f, d, _) = wall_jet(chi, l, u, p);
    (f, d)
}

/// Eq. 7 with its second derivative.
#[inline]
pub fn wall_jet(chi: f64, l: f64, u: f64, p: &LossParams) -> Jet {
    let (x, dx) = scaled(chi, l, u, p.one_sided_width);
    let (w, dw, d2w) = wall_unit(x, p.n, p.b());
    (p.a1 * w, p.a1 * dw * dx, p.a1 * d2w * dx * dx)
}

/// Eq. 9, the Groove loss for a specific goal: Gaussian plus polynomial.
#[inline]
pub fn groove(chi: f64, g: f64, p: &LossParams) -> (f64, f64) {
    let (f, d, _) = groove_jet(chi, g, p);
    (f, d)
}

/// Eq. 9 with its second derivative.
#[inline]
pub fn groove_jet(chi: f64, g: f64, p: &LossParams) -> Jet {
    let (f1, d1, s1) = gaussian_jet(chi, g, p.c);
    let (f2, d2, s2) = polynomial_jet(chi, g, p.a2, p.m);
    (f1 + f2, d1 + d2, s1 + s2)
}

/// Eq. 10, the Swamp loss for a range of equally valid goals:
/// `(a1 + a2 χ'^m)(1 − exp(−χ'ⁿ/bⁿ)) − 1`.
#[inline]
pub fn swamp(chi: f64, l: f64, u: f64, p: &LossParams) -> (f64, f64) {
    let (f, d, _) = swamp_jet(chi, l, u, p);
    (f, d)
}

/// Eq. 10 with its second derivative.
#[inline]
pub fn swamp_jet(chi: f64, l: f64, u: f64, p: &LossParams) -> Jet {
    let (x, dx) = scaled(chi, l, u, p.one_sided_width);
    let (w, dw, d2w) = wall_unit(x, p.n, p.b());
    let (xm, dxm, d2xm) = polynomial_jet(x, 0.0, p.a2, p.m);
    let poly = p.a1 + xm;
    (
        poly * w - 1.0,
        (dxm * w + poly * dw) * dx,
        (d2xm * w + 2.0 * dxm * dw + poly * d2w) * dx * dx,
    )
}

/// Eq. 11, the Swamp Groove loss for a range with a preferred goal `g` (anywhere in `[l, u]`):
/// Groove around `g` plus the Wall of `[l, u]`.
#[inline]
pub fn swamp_groove(chi: f64, l: f64, u: f64, g: f64, p: &LossParams) -> (f64, f64) {
    let (f, d, _) = swamp_groove_jet(chi, l, u, g, p);
    (f, d)
}

/// Eq. 11 with its second derivative.
#[inline]
pub fn swamp_groove_jet(chi: f64, l: f64, u: f64, g: f64, p: &LossParams) -> Jet {
    let (f1, d1, s1) = groove_jet(chi, g, p);
    let (f2, d2, s2) = wall_jet(chi, l, u, p);
    (f1 + f2, d1 + d2, s1 + s2)
}

/// One weighted loss with the constants its jets need worked out once, for the tasks scored
/// many times an evaluation with one parameter set and a goal centred at 0 (the smoothness
/// tasks: per joint, a Groove at 0 or a Swamp Groove over `[−h, h]` preferring 0).
#[derive(Clone, Copy, Debug)]
pub struct Centred {
    weight: f64,
    inv_c2: f64,
    a1: f64,
    a2: f64,
    m: i32,
    n: i32,
    /// `1/b`.
    inv_b: f64,
}

impl Centred {
    /// `weight` times the losses of `p`.
    pub fn new(p: &LossParams, weight: f64) -> Self {
        Self {
            weight,
            inv_c2: 1.0 / (p.c * p.c),
            a1: p.a1,
            a2: p.a2,
            m: p.m,
            n: p.n,
            inv_b: 1.0 / p.b(),
        }
    }

    /// The weight `w`.
    pub fn weight(&self) -> f64 {
        self.weight
    }

    /// `w f`, `w f'`, `w f''` at `χ` of the Groove at 0 (`h = ∞`) or of the Swamp Groove over
    /// `[−h, h]` preferring 0: [`Goal::Specific`]`(0)` and [`Goal::RangePreferred`]`(−h, h, 0)`.
    ///
    /// `inv_h` is `1/h` (0 for the Groove).
    #[inline]
    pub fn jet(&self, chi: f64, inv_h: f64) -> Jet {
        self.jet_and_wall(chi, inv_h).0
    }

    /// [`Self::jet`], and whether `χ` is in the wall of `[−h, h]`: the wall's exponential
    /// `exp(−(χ/(h b))ⁿ)` below `1 − 1e-12` (beyond a quarter of `h` at the paper's `n = 20`).
    // Always inlined into the smoothness tasks' loop (measured: out of line, the Sawyer's
    // obstacle study cost 0.6 % more instructions).
    #[inline(always)]
    pub fn jet_and_wall(&self, chi: f64, inv_h: f64) -> (Jet, bool) {
        let d2 = chi * chi;
        let inv_c2 = self.inv_c2;
        let e = exp_neg(0.5 * d2 * inv_c2);
        let (dm2, mf) = if self.m == 2 {
            (1.0, 2.0)
        } else {
            (powi_even(chi, self.m - 2), f64::from(self.m))
        };
        let a2 = self.a2;
        let ec = e * inv_c2;
        let mut f = -e + a2 * dm2 * d2;
        let mut df = chi * ec + a2 * mf * dm2 * chi;
        let mut d2f = ec * (1.0 - d2 * inv_c2) + a2 * mf * (mf - 1.0) * dm2;
        let mut wall = false;
        if inv_h != 0.0 {
            // The wall of `[−h, h]`: `a1 (1 − exp(−(χ/(h b))ⁿ))`.
            let k = inv_h * self.inv_b;
            let xb = chi * k;
            let nf = f64::from(self.n);
            let xbn2 = wall_power(xb, self.n);
            let xbn1 = xbn2 * xb;
            let t = xbn1 * xb;
            // Deep inside the range `exp(−t) = 1 − t` to within t²/2 < 5e-25: no exponential
            // (the common case, every joint at every evaluation).
            wall = t >= 1e-12;
            let ew = if wall { exp_neg(t) } else { 1.0 - t };
            let d1 = nf * xbn1;
            let a1 = self.a1 * ew;
            f += self.a1 - a1;
            df += a1 * d1 * k;
            d2f += a1 * (nf * (nf - 1.0) * xbn2 - d1 * d1) * k * k;
        }
        ((self.weight * f, self.weight * df, self.weight * d2f), wall)
    }
}

/// A task's goal, and so the loss it is scored with.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Goal {
    /// No goal: the task is off.
    Free,
    /// A specific goal `g` (Groove).
    Specific(f64),
    /// A range `[l, u]` of equally valid goals (Swamp).
    Range(f64, f64),
    /// A range `[l, u]` with a preferred goal `g` inside it (Swamp Groove).
    RangePreferred(f64, f64, f64),
}

impl Goal {
    /// Builds and checks a goal: `l == u` is a specific goal, `(−∞, ∞)` with no preference is
    /// free, NaN and `l > u` are errors.
    pub fn new(l: f64, u: f64, preferred: Option<f64>) -> Result<Self, LossError> {
        if l.is_nan() || u.is_nan() || preferred.is_some_and(f64::is_nan) {
            return Err(LossError::NaN);
        }
        if l > u {
            return Err(LossError::EmptyRange { l, u });
        }
        if let Some(g) = preferred {
            if !(l..=u).contains(&g) || !g.is_finite() {
                return Err(LossError::PreferredOutside { l, u, g });
            }
        }
        if l == u {
            if !l.is_finite() {
                return Err(LossError::InfiniteGoal(l));
            }
            return Ok(Self::Specific(l));
        }
        Ok(match (preferred, l.is_finite() || u.is_finite()) {
            (None, false) => Self::Free,
            (None, true) => Self::Range(l, u),
            (Some(g), _) => Self::RangePreferred(l, u, g),
        })
    }

    /// A symmetric tolerance `±h` around 0: `h = 0` is exact, `h = ∞` is free.
    pub fn tolerance(h: f64) -> Result<Self, LossError> {
        if h.is_nan() {
            return Err(LossError::NaN);
        }
        let h = h.abs();
        Self::new(-h, h, None)
    }

    /// Value and derivative of this goal's loss at `χ`. `Free` is `(0, 0)`.
    #[inline]
    pub fn eval(&self, chi: f64, p: &LossParams) -> (f64, f64) {
        let (f, d, _) = self.jet(chi, p);
        (f, d)
    }

    /// Value, derivative and second derivative of this goal's loss at `χ`. `Free` is zero.
    #[inline]
    pub fn jet(&self, chi: f64, p: &LossParams) -> Jet {
        match *self {
            Self::Free => (0.0, 0.0, 0.0),
            Self::Specific(g) => groove_jet(chi, g, p),
            Self::Range(l, u) => swamp_jet(chi, l, u, p),
            Self::RangePreferred(l, u, g) => swamp_groove_jet(chi, l, u, g, p),
        }
    }

    /// Whether `χ` satisfies the goal: inside the range (with `tol` slack), or within `tol` of a
    /// specific goal.
    pub fn holds(&self, chi: f64, tol: f64) -> bool {
        match *self {
            Self::Free => true,
            Self::Specific(g) => (chi - g).abs() <= tol,
            Self::Range(l, u) | Self::RangePreferred(l, u, _) => chi >= l - tol && chi <= u + tol,
        }
    }

    /// Whether this is a task at all.
    pub fn is_active(&self) -> bool {
        !matches!(self, Self::Free)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::settings::wall_location;
    use proptest::prelude::*;

    const P: LossParams = LossParams::GROOVE;

    /// Five-point central difference (error O(h⁴)): the narrow walls (a range 0.05 wide,
    /// n = 4) have third derivatives large enough that the three-point one's O(h²) error
    /// exceeds the check's tolerance (a proptest case found it).
    fn fd(f: impl Fn(f64) -> f64, x: f64) -> f64 {
        let h = 1e-5 * (1.0 + x.abs());
        (f(x - 2.0 * h) - 8.0 * f(x - h) + 8.0 * f(x + h) - f(x + 2.0 * h)) / (12.0 * h)
    }

    fn check_derivative(f: impl Fn(f64) -> (f64, f64), x: f64) {
        let (_, d) = f(x);
        let numeric = fd(|x| f(x).0, x);
        let scale = 1.0 + d.abs().max(numeric.abs());
        assert!(
            (d - numeric).abs() <= 1e-5 * scale,
            "derivative at {x}: analytic {d}, numeric {numeric}"
        );
    }

    #[test]
    fn exp_neg_matches_libm_to_an_ulp_and_powi_even_matches_powi() {
        let mut worst: f64 = 0.0;
        // Evenly over the series' range and beyond, then log-spaced down to 2⁻⁶⁰ (each tier's
        // polynomial, on both sides of its bound).
        let even = (0..=200_000).map(|k| 0.07 * f64::from(k) / 200_000.0);
        let logs = (0..=120_000).map(|k| 0.07 * (-f64::from(k) / 2_000.0).exp2());
        for t in even.chain(logs) {
            let (got, want) = (exp_neg(t), (-t).exp());
            worst = worst.max((got - want).abs() / want);
        }
        assert!(worst <= 2.3e-16, "relative error {worst:e}");
        for x in [-1.7, -0.3, 0.0, 1e-3, 0.9, 1.05, 2.5] {
            for k in [0, 2, 4, 10, 18, 20, 38, 64] {
                let (got, want) = (powi_even(x, k), x.powi(k));
                assert!(
                    (got - want).abs() <= 1e-14 * want.abs().max(1e-300),
                    "{x}^{k}"
                );
            }
        }
    }

    proptest! {
        #[test]
        fn centred_jets_are_the_goals_jets(
            chi in -0.3f64..0.3, h in 1e-4f64..0.5, w in 0.1f64..5.0,
            c in 0.05f64..1.0, m in prop::sample::select(vec![2, 4]),
            n in prop::sample::select(vec![2, 4, 10, 20]),
        ) {
            let p = LossParams { c, m, n, ..P };
            let centred = Centred::new(&p, w);
            for (goal, h) in [(Goal::RangePreferred(-h, h, 0.0), h), (Goal::Specific(0.0), f64::INFINITY)] {
                let (f, d, s) = goal.jet(chi, &p);
                let (cf, cd, cs) = centred.jet(chi, if h.is_finite() { 1.0 / h } else { 0.0 });
                for (got, want) in [(cf, w * f), (cd, w * d), (cs, w * s)] {
                    prop_assert!((got - want).abs() <= 1e-12 * want.abs().max(1.0), "{got} vs {want}");
                }
            }
        }
    }

    #[test]
    fn b_puts_95_percent_of_the_wall_at_the_bounds() {
        for n in [2, 4, 10, 20, 40] {
            let b = wall_location(n);
            assert!((1.0 - (-1.0 / b.powi(n)).exp() - 0.95).abs() < 1e-12);
        }
        let p = LossParams { a1: 3.0, ..P };
        for (l, u) in [(-1.0, 1.0), (0.02, 0.3), (-5.0, -4.5)] {
            assert!((wall(l, l, u, &p).0 - 0.95 * 3.0).abs() < 1e-12);
            assert!((wall(u, l, u, &p).0 - 0.95 * 3.0).abs() < 1e-12);
            // Swamp at the bounds: (a1 + a2) · 0.95 − 1.
            let s = swamp(u, l, u, &p).0;
            assert!((s - ((3.0 + p.a2) * 0.95 - 1.0)).abs() < 1e-10, "{s}");
        }
    }

    #[test]
    fn shapes_match_the_equations_at_sample_points() {
        // Printed by tools/loss_reference.py, which evaluates Eqs. 6-11 from the paper in
        // 50-digit decimal arithmetic, with b found by bisection on 1 − exp(−1/bⁿ) = 0.95.
        let close = |got: f64, want: f64, what: &str| {
            assert!(
                (got - want).abs() <= 1e-13 * want.abs().max(1.0),
                "{what}: {got} vs the equations' {want}"
            );
        };
        let (l, u) = (-0.2, 0.6);
        close(P.b(), 9.466181999720432e-1, "b(n = 20)");
        close(
            gaussian(0.05, 0.0, P.c).0,
            -8.824969025845954e-1,
            "gaussian",
        );
        close(groove(0.05, 0.0, &P).0, -8.574969025845954e-1, "groove");
        close(wall(0.55, l, u, &P).0, 1.872493436826156e+0, "wall");
        close(swamp(0.55, l, u, &P).0, 2.306121224396182e+0, "swamp");
        close(
            swamp(0.59, l, u, &P).0,
            1.529954480012223e+1,
            "swamp near u",
        );
        close(swamp(0.2, l, u, &P).0, -1.0, "swamp floor");
        let sg = swamp_groove(0.55, l, u, 0.1, &P).0;
        close(sg, 3.897453371528763e+0, "swamp groove");
    }

    #[test]
    fn goal_construction_rejects_bad_input() {
        assert_eq!(Goal::new(f64::NAN, 1.0, None), Err(LossError::NaN));
        assert_eq!(
            Goal::new(1.0, 0.0, None),
            Err(LossError::EmptyRange { l: 1.0, u: 0.0 })
        );
        assert!(matches!(
            Goal::new(0.0, 1.0, Some(2.0)),
            Err(LossError::PreferredOutside { .. })
        ));
        assert_eq!(Goal::new(0.5, 0.5, None), Ok(Goal::Specific(0.5)));
        assert_eq!(Goal::tolerance(f64::INFINITY), Ok(Goal::Free));
        assert_eq!(Goal::tolerance(0.0), Ok(Goal::Specific(0.0)));
        assert_eq!(Goal::tolerance(0.1), Ok(Goal::Range(-0.1, 0.1)));
        assert_eq!(
            Goal::new(0.02, f64::INFINITY, None),
            Ok(Goal::Range(0.02, f64::INFINITY))
        );
        assert!(P.validate().is_ok());
        assert!(LossParams { n: 3, ..P }.validate().is_err());
        assert!(LossParams { c: 0.0, ..P }.validate().is_err());
    }

    #[test]
    fn one_sided_range_is_flat_beyond_its_centre_and_walls_below() {
        let p = LossParams {
            one_sided_width: 0.05,
            ..P
        };
        for chi in [0.07, 0.1, 1.0, 1e6] {
            assert_eq!(swamp(chi, 0.02, f64::INFINITY, &p), (-1.0, 0.0));
        }
        assert!((swamp(0.02, 0.02, f64::INFINITY, &p).0 - (0.95 * 20.0 - 1.0)).abs() < 1e-10);
        assert!(swamp(0.0, 0.02, f64::INFINITY, &p).1 < 0.0);
        // Mirror image for an upper bound only.
        assert_eq!(swamp(-3.0, f64::NEG_INFINITY, 1.0, &p), (-1.0, 0.0));
        assert!(swamp(1.1, f64::NEG_INFINITY, 1.0, &p).1 > 0.0);
        // Smooth at the join.
        check_derivative(|x| swamp(x, 0.02, f64::INFINITY, &p), 0.07);
        check_derivative(|x| swamp(x, 0.02, f64::INFINITY, &p), 0.0699);
    }

    proptest! {
        #[test]
        fn derivatives_match_finite_differences(
            x in -3.0f64..3.0, l in -2.0f64..0.0, w in 0.05f64..3.0, t in 0.0f64..1.0,
            c in 0.05f64..1.0, m in prop::sample::select(vec![2, 4]),
            n in prop::sample::select(vec![2, 4, 10, 20]),
        ) {
            let u = l + w;
            let g = l + t * w;
            let p = LossParams { c, m, n, ..P };
            check_derivative(|x| gaussian(x, g, c), x);
            check_derivative(|x| polynomial(x, g, 10.0, m), x);
            check_derivative(|x| groove(x, g, &p), x);
            check_derivative(|x| wall(x, l, u, &p), x);
            check_derivative(|x| swamp(x, l, u, &p), x);
            check_derivative(|x| swamp_groove(x, l, u, g, &p), x);
            check_derivative(|x| swamp(x, l, f64::INFINITY, &p), x);
            check_derivative(|x| swamp(x, f64::NEG_INFINITY, u, &p), x);
            // Second derivatives against finite differences of the analytic slopes.
            let second = |jet: &dyn Fn(f64) -> Jet| check_derivative(|x| (jet(x).1, jet(x).2), x);
            second(&|x| gaussian_jet(x, g, c));
            second(&|x| polynomial_jet(x, g, 10.0, m));
            second(&|x| groove_jet(x, g, &p));
            second(&|x| wall_jet(x, l, u, &p));
            second(&|x| swamp_jet(x, l, u, &p));
            second(&|x| swamp_groove_jet(x, l, u, g, &p));
            second(&|x| swamp_jet(x, l, f64::INFINITY, &p));
            second(&|x| swamp_jet(x, f64::NEG_INFINITY, u, &p));
            for goal in [Goal::Specific(g), Goal::Range(l, u), Goal::RangePreferred(l, u, g)] {
                second(&|x| goal.jet(x, &p));
            }
        }

        #[test]
        fn swamp_is_flat_inside_and_points_back_from_outside(
            l in -2.0f64..1.0, w in 0.01f64..3.0, t in 0.0f64..1.0, out in 0.0f64..5.0,
        ) {
            let u = l + w;
            // Deep inside (the inner half), the swamp is at its floor −1 to within 1e-4.
            let inside = l + w * (0.25 + 0.5 * t);
            let (f, _) = swamp(inside, l, u, &P);
            prop_assert!((f + 1.0).abs() < 1e-4, "f = {f} at {inside} in [{l}, {u}]");
            // Outside, the gradient points back into the range.
            let above = u + out * w + 1e-9;
            let below = l - out * w - 1e-9;
            prop_assert!(swamp(above, l, u, &P).1 > 0.0);
            prop_assert!(swamp(below, l, u, &P).1 < 0.0);
            prop_assert!(swamp_groove(above, l, u, l + t * w, &P).1 > 0.0);
            prop_assert!(swamp_groove(below, l, u, l + t * w, &P).1 < 0.0);
            // And the loss grows monotonically going out.
            prop_assert!(swamp(above + w, l, u, &P).0 > swamp(above, l, u, &P).0);
        }

        #[test]
        fn swamp_groove_is_minimal_at_its_preferred_goal(
            l in -2.0f64..1.0, w in 0.5f64..3.0, t in 0.2f64..0.8,
        ) {
            let u = l + w;
            let g = l + t * w;
            let p = LossParams { c: 0.1 * w, ..P };
            // Grid search for the minimiser over a range wider than [l, u].
            let steps = 20_000;
            let (mut best_x, mut best_f) = (f64::NAN, f64::INFINITY);
            for k in 0..=steps {
                let x = l - w + 3.0 * w * f64::from(k) / f64::from(steps);
                let f = swamp_groove(x, l, u, g, &p).0;
                if f < best_f {
                    best_f = f;
                    best_x = x;
                }
            }
            // The wall adds a slight tilt off-centre: the minimiser stays within 1 % of the
            // range width of g.
            prop_assert!((best_x - g).abs() <= 0.01 * w, "min at {best_x}, g = {g}");
            // With g at the centre the minimum is exactly at g (derivative zero there).
            let centre = 0.5 * (l + u);
            prop_assert!(swamp_groove(centre, l, u, centre, &p).1.abs() < 1e-12);
            // Groove: global minimum −1 exactly at g.
            prop_assert!((groove(g, g, &p).0 + 1.0).abs() < 1e-15);
            prop_assert!(groove(g + 0.3 * w, g, &p).0 > -1.0);
        }
    }
}
