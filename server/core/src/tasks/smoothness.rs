//! Smooth motion generation (§IV-C2): joint velocity, acceleration and jerk from the previous
//! three solutions `q₁, q₂, q₃` (most recent first) and the real time step `dt`:
//! `v = (q − q₁)/dt`, `a = (q − 2q₁ + q₂)/dt²`, `j = (q − 3q₁ + 3q₂ − q₃)/dt³`.
//!
//! The tasks are scored on `v·dt`, `a·dt²`, `j·dt³` — the per-tick differences, as in the
//! authors' code — with the velocity and acceleration ranges (the motor limits) scaled by `dt`
//! and `dt²`. So the limits are physical at any rate, and the tasks' stiffness relative to the
//! pose tasks does not grow with the control rate. (Scoring `j` itself would multiply the jerk
//! term's curvature by `dt⁻⁶`: at 1 kHz the greedy, one-tick jerk minimisation is then an
//! unstable recursion, `q` flying off along `3q₁ − 3q₂ + q₃`.)

use super::Terms;
use crate::losses::{Centred, Goal};
use crate::model::MAX_DOF;
use crate::settings::{TaskKind, TaskSettings};

/// Per-tick differences of one joint: `(v·dt, a·dt², j·dt³)`, each with derivative 1 in `q`.
#[inline]
pub fn tick_differences(q: f64, q1: f64, q2: f64, q3: f64) -> (f64, f64, f64) {
    (q - q1, q - 2.0 * q1 + q2, q - 3.0 * q1 + 3.0 * q2 - q3)
}

/// Velocity, acceleration and jerk of one joint in physical units.
#[inline]
pub fn derivatives(q: f64, q1: f64, q2: f64, q3: f64, dt: f64) -> (f64, f64, f64) {
    let (v, a, j) = tick_differences(q, q1, q2, q3);
    (v / dt, a / (dt * dt), j / (dt * dt * dt))
}

/// The shortest time step the soft acceleration task's range is scaled to (s): the authors'
/// 30 Hz (see [`Smoothness::set_time_step`]).
pub const ACCELERATION_TASK_MIN_DT: f64 = 1.0 / 30.0;

/// The smoothness tasks of a robot: per joint, velocity and acceleration within the motor limits
/// preferring 0 (Swamp Groove; a Groove at 0 where a limit is unknown) and jerk at 0 (Groove).
#[derive(Clone, Debug)]
pub struct Smoothness {
    dof: usize,
    /// The URDF's velocity limits times `velocity_scale`.
    velocity_limits: [f64; MAX_DOF],
    urdf_velocity_limits: [f64; MAX_DOF],
    acceleration_limits: [f64; MAX_DOF],
    /// This tick's velocity and acceleration ranges `[−h, h]` in per-tick units, preferring 0,
    /// as `1/h` (0: a Groove at 0, the limit being unknown).
    inverse_velocity_widths: [f64; MAX_DOF],
    inverse_acceleration_widths: [f64; MAX_DOF],
}

impl Smoothness {
    /// The tasks for joints with these URDF velocity limits (used at `velocity_scale` of them)
    /// and acceleration limits (∞ where unknown), at time step `dt`.
    pub fn new(
        velocity_limits: &[f64],
        acceleration_limits: &[f64],
        velocity_scale: f64,
        dt: f64,
    ) -> Self {
        let mut s = Self {
            dof: velocity_limits.len(),
            velocity_limits: [f64::INFINITY; MAX_DOF],
            urdf_velocity_limits: [f64::INFINITY; MAX_DOF],
            acceleration_limits: [f64::INFINITY; MAX_DOF],
            inverse_velocity_widths: [0.0; MAX_DOF],
            inverse_acceleration_widths: [0.0; MAX_DOF],
        };
        s.urdf_velocity_limits[..velocity_limits.len()].copy_from_slice(velocity_limits);
        s.acceleration_limits[..acceleration_limits.len()].copy_from_slice(acceleration_limits);
        s.set_velocity_scale(velocity_scale);
        s.set_time_step(dt);
        s
    }

    /// Scales the velocity limits to `scale` of the URDF's (in (0, 1]); takes effect at the next
    /// [`Self::set_time_step`].
    pub fn set_velocity_scale(&mut self, scale: f64) {
        for (v, urdf) in self
            .velocity_limits
            .iter_mut()
            .zip(&self.urdf_velocity_limits)
        {
            *v = urdf * scale;
        }
    }

    /// The velocity limits `v̄` in force (the URDF's times the scale; ∞ where unknown).
    pub fn velocity_limits(&self) -> &[f64] {
        &self.velocity_limits[..self.dof]
    }

    /// The acceleration limits `ā` (∞ where unknown).
    pub fn acceleration_limits(&self) -> &[f64] {
        &self.acceleration_limits[..self.dof]
    }

    /// The velocity and acceleration ranges for this tick: the motor limits times `dt` and
    /// `max(dt, ACCELERATION_TASK_MIN_DT)²`. Below 1/30 s the soft acceleration range keeps that
    /// width: a per-tick acceleration wall at a high rate (1.5e-5 rad per tick² for 15 rad/s² at
    /// 1 kHz) makes the greedy one-tick solution oscillate and diverge while the robot catches up
    /// with a moving goal (measured: metres of error at 1 kHz, 35 µm without). The hard bounds
    /// (`crate::bounds`) hold the real acceleration limit.
    pub fn set_time_step(&mut self, dt: f64) {
        let tau_a = dt.max(ACCELERATION_TASK_MIN_DT);
        for i in 0..self.dof {
            let (v, a) = (
                self.velocity_limits[i] * dt,
                self.acceleration_limits[i] * tau_a * tau_a,
            );
            self.inverse_velocity_widths[i] = 1.0 / v;
            self.inverse_acceleration_widths[i] = 1.0 / a;
        }
    }

    /// Adds the velocity, acceleration and jerk tasks of every joint at `q` after `history`
    /// (most recent first). Each per-tick difference has derivative 1 in its joint, so the
    /// gradient is `w f'` and the Hessian model `w f''⁺` on the diagonal.
    pub fn add_terms(
        &self,
        terms: &mut Terms,
        q: &[f64],
        history: &[[f64; MAX_DOF]; 3],
        settings: &TaskSettings,
    ) {
        let [h1, h2, h3] = history;
        let (w, loss) = (&settings.weights, &settings.losses);
        let (kv, ka, kj) = (TaskKind::Velocity, TaskKind::Acceleration, TaskKind::Jerk);
        let on = [w[kv] != 0.0, w[ka] != 0.0, w[kj] != 0.0];
        let losses = [
            Centred::new(&loss[kv], w[kv]),
            Centred::new(&loss[ka], w[ka]),
            Centred::new(&loss[kj], w[kj]),
        ];
        let mut values = [0.0; 3];
        let records = terms.records_rows();
        let kinds = [kv, ka, kj];
        for i in 0..terms.dof() {
            let (v, a, j) = tick_differences(q[i], h1[i], h2[i], h3[i]);
            let (mut slope, mut curvature) = (0.0, 0.0);
            let inverse_widths = [
                self.inverse_velocity_widths[i],
                self.inverse_acceleration_widths[i],
                0.0,
            ];
            for (k, x) in [v, a, j].into_iter().enumerate() {
                if on[k] {
                    let ((f, df, d2f), wall) = losses[k].jet_and_wall(x, inverse_widths[k]);
                    if wall && records {
                        add_wall_row(terms, kinds[k], i, x, inverse_widths[k], (f, df, d2f));
                    }
                    values[k] += f;
                    slope += df;
                    curvature += d2f.max(0.0);
                }
            }
            terms.add_gradient_at(i, slope);
            terms.add_diagonal(i, curvature);
        }
        for (kind, value) in [kv, ka, kj].into_iter().zip(values) {
            terms.add_value(kind, value);
        }
    }
}

/// The row of joint `i`'s velocity or acceleration task (`kind`) in its wall, at the per-tick
/// difference `x` (range `[−h, h]`, `inverse_width` = `1/h`, preferring 0), for the solver's
/// linearised model: exact, the difference being linear in `q`, where the quadratic model is
/// not. Out of line: the tasks' loop stays as tight as without rows.
#[cold]
#[inline(never)]
fn add_wall_row(
    terms: &mut Terms,
    kind: TaskKind,
    i: usize,
    x: f64,
    inverse_width: f64,
    jet: (f64, f64, f64),
) {
    let h = 1.0 / inverse_width;
    let mut unit = [0.0; MAX_DOF];
    unit[i] = 1.0;
    terms.add_row(kind, &Goal::RangePreferred(-h, h, 0.0), x, jet, &unit);
}
