//! The TRAC-IK-style baseline of the comparison (§V-B): a damped-least-squares Newton IK with
//! joint limits, seeded with the previous solution, whose pose errors are mapped through the
//! paper's discontinuous Eq. 13 — zero while a DoF is inside its tolerance, the raw error
//! outside — and which runs to convergence each tick.
//!
//! This is a re-implementation of that error mapping in a plain Levenberg–Marquardt loop, not
//! TRAC-IK itself (which also runs an SQP solver in parallel and restarts randomly).

use std::sync::Arc;
use std::time::{Duration, Instant};

use nalgebra::{Matrix6, SMatrix, Vector6};

use rangedik_core::goals::PoseGoal;
use rangedik_core::kinematics::{Jacobian, KinematicState};
use rangedik_core::model::{RobotModel, MAX_DOF};
use rangedik_core::tasks::pose::{left_jacobian_inverse, position_error, rotation_error};

/// Limits of one solve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DlsSettings {
    /// Converged when the mapped error's norm is below this (TRAC-IK's default `eps` is 1e-5).
    pub tolerance: f64,
    /// Iteration cap per solve.
    pub max_iterations: usize,
    /// Initial Levenberg–Marquardt damping `λ` (on `J Jᵀ + λ I`).
    pub damping: f64,
    /// Largest joint step per iteration (rad or m).
    pub max_step: f64,
}

impl Default for DlsSettings {
    fn default() -> Self {
        Self {
            tolerance: 1e-6,
            max_iterations: 200,
            damping: 1e-4,
            max_step: 0.5,
        }
    }
}

/// How one solve ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DlsOutcome {
    /// Whether the mapped error fell below the tolerance.
    pub converged: bool,
    /// Iterations used.
    pub iterations: usize,
    /// The final mapped error norm.
    pub residual: f64,
    /// Wall time.
    pub time: Duration,
}

/// Eq. 13: `0` when `−h ≤ e ≤ h`, else `e` (`h = 0` exact, `h = ∞` free).
#[inline]
pub fn map_error(e: f64, h: f64) -> f64 {
    if e.abs() <= h {
        0.0
    } else {
        e
    }
}

/// The baseline solver for one chain of a robot.
pub struct DlsIk {
    model: Arc<RobotModel>,
    chain: usize,
    kin: KinematicState,
    jacobian: Jacobian,
    lower: Vec<f64>,
    upper: Vec<f64>,
    settings: DlsSettings,
}

impl DlsIk {
    /// A solver for `model`'s chain `chain`.
    pub fn new(model: Arc<RobotModel>, chain: usize, settings: DlsSettings) -> Self {
        Self {
            kin: KinematicState::new(&model),
            jacobian: Jacobian::zeros(),
            lower: model.lower_limits(),
            upper: model.upper_limits(),
            model,
            chain,
            settings,
        }
    }

    /// The mapped error at `q` and its Jacobian in the goal frame.
    fn error(
        &mut self,
        q: &[f64],
        goal: &PoseGoal,
        tol: &[f64; 6],
        want_jacobian: bool,
    ) -> (Vector6<f64>, SMatrix<f64, 6, MAX_DOF>) {
        self.kin.update(&self.model, q);
        let link = self.model.chains[self.chain].ee_link;
        let pose = *self.kin.pose(link);
        let ep = position_error(&pose, &goal.position, &goal.orientation);
        let er = rotation_error(&pose.rotation, &goal.orientation);
        let mut e = Vector6::zeros();
        for i in 0..3 {
            e[i] = map_error(ep[i], tol[i]);
            e[i + 3] = map_error(er[i], tol[i + 3]);
        }
        let mut je = SMatrix::<f64, 6, MAX_DOF>::zeros();
        if want_jacobian {
            self.kin.jacobian(&self.model, link, &mut self.jacobian);
            let rg = goal.orientation.to_rotation_matrix();
            let jv = rg.transpose() * self.jacobian.fixed_rows::<3>(0);
            let jw =
                left_jacobian_inverse(&er) * (rg.transpose() * self.jacobian.fixed_rows::<3>(3));
            je.fixed_rows_mut::<3>(0).copy_from(&jv);
            je.fixed_rows_mut::<3>(3).copy_from(&jw);
        }
        (e, je)
    }

    /// Solves in place from the seed `q` for `goal` with half-width tolerances `tol` mapped
    /// through Eq. 13. `q` always ends within the joint limits; on non-convergence it is the
    /// best iterate found.
    pub fn solve(&mut self, q: &mut [f64], goal: &PoseGoal, tol: &[f64; 6]) -> DlsOutcome {
        let start = Instant::now();
        let n = self.model.dof();
        for ((x, &l), &u) in q.iter_mut().zip(&self.lower).zip(&self.upper) {
            *x = x.clamp(l, u);
        }
        let (mut e, mut je) = self.error(q, goal, tol, true);
        let mut residual = e.norm();
        let mut lambda = self.settings.damping;
        let mut iterations = 0;
        let mut trial = [0.0; MAX_DOF];
        while residual > self.settings.tolerance && iterations < self.settings.max_iterations {
            iterations += 1;
            // Δq = −Jᵀ (J Jᵀ + λ I)⁻¹ e
            let a: Matrix6<f64> = je * je.transpose() + Matrix6::identity() * lambda;
            let Some(y) = a.cholesky().map(|c| c.solve(&e)) else {
                lambda *= 10.0;
                continue;
            };
            let mut dq = -(je.transpose() * y);
            let largest = dq.iter().take(n).fold(0.0_f64, |m, v| m.max(v.abs()));
            if largest > self.settings.max_step {
                dq *= self.settings.max_step / largest;
            }
            for j in 0..n {
                trial[j] = (q[j] + dq[j]).clamp(self.lower[j], self.upper[j]);
            }
            let (e_new, _) = self.error(&trial[..n], goal, tol, false);
            let r_new = e_new.norm();
            if r_new.is_finite() && r_new < residual {
                q.copy_from_slice(&trial[..n]);
                (e, je) = self.error(q, goal, tol, true);
                residual = e.norm();
                lambda = (lambda * 0.3).max(1e-12);
            } else {
                lambda *= 10.0;
                if lambda > 1e6 {
                    break;
                }
            }
        }
        DlsOutcome {
            converged: residual <= self.settings.tolerance,
            iterations,
            residual,
            time: start.elapsed(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rangedik_core::robot::Robot;

    #[test]
    fn eq13_is_zero_inside_and_raw_outside() {
        assert_eq!(map_error(0.03, 0.05), 0.0);
        assert_eq!(map_error(-0.05, 0.05), 0.0);
        assert_eq!(map_error(0.0500001, 0.05), 0.0500001);
        assert_eq!(map_error(-0.2, 0.05), -0.2);
        assert_eq!(map_error(1e-9, 0.0), 1e-9);
        assert_eq!(map_error(3.0, f64::INFINITY), 0.0);
    }

    #[test]
    fn it_reaches_a_reachable_pose_exactly_and_respects_tolerances() {
        let robot = Robot::builtin_ur5();
        let model = robot.model.clone();
        let mut kin = KinematicState::new(&model);
        let target_q = [0.3, -1.2, 1.4, -1.6, -1.4, 0.5];
        kin.update(&model, &target_q);
        let pose = *kin.pose(model.chains[0].ee_link);
        let q = pose.rotation.as_ref();
        let quat = [q.i, q.j, q.k, q.w];
        let p = pose.translation.vector;
        let goal = PoseGoal::with_tolerances(0, [p.x, p.y, p.z], quat, [0.0; 6]).unwrap();
        let mut ik = DlsIk::new(model.clone(), 0, DlsSettings::default());
        let mut q = robot.q0.clone();
        let out = ik.solve(&mut q, &goal, &[0.0; 6]);
        assert!(out.converged, "{out:?}");
        kin.update(&model, &q);
        let reached = kin.pose(model.chains[0].ee_link);
        assert!((reached.translation.vector - p).norm() < 1e-6);

        // With a ±5 cm tolerance in the goal frame's x the solver stops as soon as x is inside
        // it: 3 cm off along that axis, it does not move at all.
        let p_off = p + pose.rotation * nalgebra::Vector3::new(0.03, 0.0, 0.0);
        let off =
            PoseGoal::with_tolerances(0, [p_off.x, p_off.y, p_off.z], quat, [0.0; 6]).unwrap();
        let tol = [0.05, 0.0, 0.0, 0.0, 0.0, 0.0];
        let mut q2 = q.clone();
        let before = q2.clone();
        let out = ik.solve(&mut q2, &off, &tol);
        assert!(
            out.converged && out.iterations == 0 && q2 == before,
            "{out:?}"
        );
    }
}
