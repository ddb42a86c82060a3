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
