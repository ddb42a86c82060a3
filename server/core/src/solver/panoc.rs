//! PANOC from optimization_engine, the paper prototype's solver ([`SolverMethod::Panoc`]): one
//! solve of the joint-limit box problem, restarted when it stops short, and the projected
//! gradient's norm that judges it.

use std::cell::RefCell;
use std::time::{Duration, Instant};

use optimization_engine::constraints::Rectangle;
use optimization_engine::core::panoc::PANOCOptimizer;
use optimization_engine::core::{ExitStatus, Problem};

use crate::model::MAX_DOF;
use crate::settings::MAX_RESTARTS;

use super::{MotionGenerator, SolveError, Status};

impl MotionGenerator {
    /// PANOC with restarts (see [`SolverSettings::gradient_tolerance`]) from `u`, in place.
    pub(super) fn solve_panoc(
        &mut self,
        u: &mut [f64; MAX_DOF],
        start: Instant,
    ) -> (Status, usize) {
        let n = self.dof();
        // PANOC stops on ‖γ·FPR‖, and γ shrinks with the local Lipschitz estimate: on a stiff
        // wall it can stop while the gradient is still large. Restart from its answer (a fresh
        // estimate there) while the unit-step projected gradient says it is not done.
        let mut iterations = 0;
        let mut status = Status::NumericalFailure;
        let mut grad = [0.0; MAX_DOF];
        for restart in 0..MAX_RESTARTS {
            let remaining = self.settings.max_iterations.saturating_sub(iterations);
            if remaining == 0 {
                status = Status::IterationCap;
                break;
            }
            // Replaying, no clock: a tick that PANOC finished live finishes here too.
            let clock = self
                .settings
                .budget()
                .filter(|_| self.deadline.replay.is_none());
            let budget = match clock {
                Some(b) => match b.checked_sub(start.elapsed()) {
                    Some(left) if !left.is_zero() => Some(left),
                    // The first solve always runs (PANOC checks its clock after each
                    // iteration, so it takes at least one step): a budget spent before it
                    // would otherwise never move the robot.
                    _ if iterations == 0 && restart == 0 => Some(Duration::from_nanos(1)),
                    _ => {
                        status = Status::TimeBudget;
                        break;
                    }
                },
                None => None,
            };
            let before = *u;
            match self.solve_once(&mut u[..n], remaining, budget) {
                Ok((s, it)) => {
                    status = s;
                    iterations += it;
                }
                Err(_) => {
                    *u = before;
                    status = Status::NumericalFailure;
                    break;
                }
            }
            if status != Status::Converged {
                break;
            }
            self.objective.eval(&u[..n], Some(&mut grad[..n]));
            if self.projected_gradient_norm(&u[..n], &grad[..n]) <= self.settings.gradient_tolerance
            {
                break;
            }
        }
        (status, iterations)
    }

    /// One PANOC solve from `u`, in place.
    pub(super) fn solve_once(
        &mut self,
        u: &mut [f64],
        max_iterations: usize,
        budget: Option<Duration>,
    ) -> Result<(Status, usize), SolveError> {
        let objective = RefCell::new(&mut self.objective);
        let cost = |x: &[f64], c: &mut f64| {
            *c = objective.borrow_mut().eval(x, None);
            Ok(())
        };
        let gradient = |x: &[f64], g: &mut [f64]| {
            objective.borrow_mut().eval(x, Some(g));
            Ok(())
        };
        let n = u.len();
        let bounds = Rectangle::new(
            Some(&self.joint_box.lower[..n]),
            Some(&self.joint_box.upper[..n]),
        );
        let problem = Problem::new(&bounds, gradient, cost);
        let mut panoc = PANOCOptimizer::new(problem, &mut self.cache)
            .with_tolerance(self.settings.tolerance)
            .with_max_iter(max_iterations);
        if let Some(budget) = budget {
            panoc = panoc.with_max_duration(budget);
        }
        let s = panoc.solve(u).map_err(|_| SolveError::Panoc)?;
        let status = match s.exit_status() {
            ExitStatus::Converged => Status::Converged,
            ExitStatus::NotConvergedIterations => Status::IterationCap,
            ExitStatus::NotConvergedOutOfTime => Status::TimeBudget,
        };
        Ok((status, s.iterations()))
    }

    /// `‖u − Π(u − ∇F(u))‖`: zero exactly at a stationary point of the box-constrained problem.
    pub(super) fn projected_gradient_norm(&self, u: &[f64], grad: &[f64]) -> f64 {
        u.iter()
            .zip(grad)
            .zip(self.joint_box.lower.iter().zip(&self.joint_box.upper))
            .map(|((&x, &g), (&l, &h))| {
                let d = x - (x - g).clamp(l, h);
                d * d
            })
            .sum::<f64>()
            .sqrt()
    }
}
