//! The distance limits of an answer (`DistanceLimits`): the floors of pairs already too close,
//! the exact check at the answer, and the correction of an answer that would break a limit —
//! the QP on the linearised distances, the escape of too-close pairs, and the search along the
//! path back to staying put.

use crate::clearance::{Below, Measure};
use crate::model::MAX_DOF;
use crate::settings::SolverMethod;

use super::{DistanceLimits, MotionGenerator};

/// The distances at a tick's answer, as [`Answer`] reports them.
#[derive(Default)]
pub(super) struct Distances {
    pub(super) self_distance: Option<f64>,
    pub(super) world_distance: Option<f64>,
    pub(super) too_close: bool,
    pub(super) distance_limited: bool,
}

/// How far above its limit the QP keeps a pair's linearised distance (m): the linearisation's
/// error over one tick's move is second order (reach × |Δq|², microns at 1 kHz), so the exact
/// check usually passes the QP's answer as it is. Raised tenfold once if it does not.
pub(super) const LINEARISATION_MARGIN: f64 = 1e-4;

/// The smallest share of the largest joint's, in the direction that moves too-close pairs
/// apart, for which a joint is sent to its edge of the box when escaping.
pub(super) const ESCAPE_SHARE: f64 = 1e-3;

/// Bisections of [`MotionGenerator::search_path`] (the path to 1/256 of its length).
pub(super) const PATH_BISECTIONS: usize = 8;

impl MotionGenerator {
    /// The pairs below their limit at the last measure become the floors (no allocation: the
    /// floors have room for every pair).
    pub(super) fn keep_floors(&mut self) {
        self.floors.clear();
        self.floors.extend_from_slice(self.clearance.below());
    }

    /// The distance limits at `q` with these floors (the kinematics end at `q`).
    pub(super) fn measure_at(&mut self, q: &[f64], floors: &[Below]) -> Measure {
        self.objective
            .measure_clearance(q, &mut self.clearance, floors)
    }

    /// The distance limits: `u` and its `loss` corrected if it would bring a pair below its floor.
    #[inline]
    pub(super) fn hold_distance_limits(
        &mut self,
        u: &mut [f64; MAX_DOF],
        stay: &[f64; MAX_DOF],
        loss: &mut f64,
    ) -> Distances {
        let n = self.dof();
        let mut distance_limited = false;
        let floors = std::mem::take(&mut self.floors);
        let mut m = self.measure_at(&u[..n], &floors);
        if !m.holds {
            *u = self.keep_clear(u, stay, &floors);
            *loss = self.objective.value(&u[..n]);
            m = self.measure_at(&u[..n], &floors);
            debug_assert!(m.holds, "the corrected answer keeps the limits");
            distance_limited = true;
        }
        self.floors = floors;
        self.keep_floors();
        let own = &self.objective.self_collision().pairs;
        Distances {
            self_distance: (!own.is_empty()).then_some(m.own),
            world_distance: m.world.is_finite().then_some(m.world),
            too_close: !self.floors.is_empty(),
            distance_limited,
        }
    }

    /// The answer nearest `u` (in this tick's box, breaking a distance limit) that keeps every
    /// limit, by [`DistanceLimits`]; `stay` is staying put as near as the box allows. Ends at a
    /// point whose exact distances keep every floor: at worst `history[0]`, which does.
    pub(super) fn keep_clear(
        &mut self,
        u: &[f64; MAX_DOF],
        stay: &[f64; MAX_DOF],
        floors: &[Below],
    ) -> [f64; MAX_DOF] {
        let n = self.dof();
        let q1 = self.history[0];
        let mut candidate = *u;
        if matches!(
            self.distance_limits,
            DistanceLimits::Qp | DistanceLimits::QpJointSpace
        ) {
            // Rows at q₁ for every pair that a move as far as the answer's (twice, and 1 cm)
            // could bring below its limit.
            let reach = 2.0 * self.objective.clearance_moved(&q1[..n], &self.clearance) + 0.01;
            self.objective
                .clearance_rows(&q1[..n], &mut self.clearance, reach);
            let mut margin = LINEARISATION_MARGIN;
            for _ in 0..2 {
                match self.project(u, floors, margin) {
                    Some(x) => {
                        if self.measure_at(&x[..n], floors).holds {
                            return x;
                        }
                        candidate = x;
                    }
                    None => break,
                }
                margin *= 10.0;
            }
        }
        self.search_path(&candidate, stay, floors)
    }

    /// The QP of the distance limits: the point of this tick's box nearest `u` (in the
    /// objective's curvature metric, or the joint space) whose linearised distances at
    /// `history[0]` keep `margin` above their limits (never decrease, for a pair within it).
    /// With a pair already below its limit, the target is instead the corner of the box that
    /// moves the too-close pairs apart fastest. `None` if infeasible.
    pub(super) fn project(
        &mut self,
        u: &[f64; MAX_DOF],
        floors: &[Below],
        margin: f64,
    ) -> Option<[f64; MAX_DOF]> {
        let n = self.dof();
        let q1 = self.history[0];
        let qp = &mut self.qp;
        qp.clear();
        qp.push_box(&self.motion.lower[..n], &self.motion.upper[..n])
            .ok()?;
        let mut escape = [0.0; MAX_DOF];
        let mut escaping = false;
        for row in self.clearance.row_list() {
            let g = &row.gradient[..n];
            let at_q1: f64 = g.iter().zip(&q1[..n]).map(|(g, q)| g * q).sum();
            let too_close = floors.iter().any(|b| b.pair == row.pair);
            let rhs = if too_close {
                let norm = g.iter().map(|v| v * v).sum::<f64>().sqrt();
                if norm > 1e-12 {
                    for (e, v) in escape[..n].iter_mut().zip(g) {
                        *e += v / norm;
                    }
                    escaping = true;
                }
                0.0
            } else {
                (row.limit + margin - row.distance).min(0.0)
            };
            if qp.push(g, at_q1 + rhs).is_err() {
                // The rows come closest first; the exact check covers the far ones left out.
                break;
            }
        }
        let mut target = *u;
        if escaping {
            // Joints that move the too-close pairs apart go to that edge of the box; a joint
            // whose share is rounding noise (one that moves both capsules of a self pair alike:
            // exactly 0, ±1e-16 in floating point) keeps the solver's answer.
            let largest = escape[..n].iter().fold(0.0_f64, |m, e| m.max(e.abs()));
            for j in 0..n {
                let share = escape[j] / largest;
                target[j] = if share > ESCAPE_SHARE {
                    self.motion.upper[j]
                } else if share < -ESCAPE_SHARE {
                    self.motion.lower[j]
                } else {
                    u[j]
                };
            }
        }
        let mut x = [0.0; MAX_DOF];
        let curvature = self.distance_limits == DistanceLimits::Qp
            && !escaping
            && self.settings.method == SolverMethod::Newton;
        let hess = &self.newton.hess;
        let scale = (0..n).map(|j| hess[(j, j)].abs()).fold(0.0_f64, f64::max);
        let ridge = (1e-3 * scale).max(1e-9);
        let solved = if curvature {
            qp.solve(
                &target[..n],
                |i, j| hess[(i, j)] + if i == j { ridge } else { 0.0 },
                &mut x[..n],
            )
        } else {
            qp.solve(
                &target[..n],
                |i, j| f64::from(u8::from(i == j)),
                &mut x[..n],
            )
        };
        solved.ok()?;
        for (j, v) in x[..n].iter_mut().enumerate() {
            *v = self.motion.clamp(j, *v);
        }
        Some(x)
    }

    /// The furthest point towards `candidate` along the path from staying put (`stay`, or
    /// `history[0]` if staying in the box breaks a limit) that keeps every floor, by bisection
    /// on exact distances.
    pub(super) fn search_path(
        &mut self,
        candidate: &[f64; MAX_DOF],
        stay: &[f64; MAX_DOF],
        floors: &[Below],
    ) -> [f64; MAX_DOF] {
        let n = self.dof();
        let (mut ok, mut bad) = if self.measure_at(&stay[..n], floors).holds {
            (*stay, *candidate)
        } else {
            (self.history[0], *stay)
        };
        for _ in 0..PATH_BISECTIONS {
            let mut mid = [0.0; MAX_DOF];
            for j in 0..n {
                mid[j] = 0.5 * (ok[j] + bad[j]);
            }
            if self.measure_at(&mid[..n], floors).holds {
                ok = mid;
            } else {
                bad = mid;
            }
        }
        ok
    }
}
