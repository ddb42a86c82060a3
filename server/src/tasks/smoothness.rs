//! Smooth motion generation (§IV-C2): joint velocity, acceleration and jerk from the previous
//! three solutions `q₁, q₂, q₃` (most recent first) and the real time step `dt`:
//! `v = (q − q₁)/dt`, `a = (q − 2q₁ + q₂)/dt²`, `j = (q − 3q₁ + 3q₂ − q₃)/dt³`;
//! each depends on joint `i` alone, with derivative `1/dt`, `1/dt²`, `1/dt³`.
//!
//! The tasks are scored on the physical values multiplied by a fixed time scale `τ`
//! (`τ v`, `τ² a`, `τ³ j`, i.e. "per reference tick"), so one set of loss parameters serves any
//! control rate: at `dt = τ` this is exactly the finite-difference form of the authors' code.

/// Velocity, acceleration and jerk of one joint.
#[inline]
pub fn derivatives(q: f64, q1: f64, q2: f64, q3: f64, dt: f64) -> (f64, f64, f64) {
    let v = (q - q1) / dt;
    let a = (q - 2.0 * q1 + q2) / (dt * dt);
    let j = (q - 3.0 * q1 + 3.0 * q2 - q3) / (dt * dt * dt);
    (v, a, j)
}
