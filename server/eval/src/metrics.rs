//! The paper's metrics (§V-F) of one run, computed from the joint trajectory alone (forward
//! kinematics and finite differences here, not the solver's own report).

use serde::Serialize;

pub use crate::stream::Bounds;
use crate::stream::GoalRow;
use rangedik_core::kinematics::{Jacobian, KinematicState};
use rangedik_core::model::{RobotModel, MAX_DOF};
use rangedik_core::stats::quantile;
use rangedik_core::tasks::manipulability::manipulability;
use rangedik_core::tasks::pose::{position_error, rotation_error};
use rangedik_core::tasks::smoothness::derivatives;

/// How far outside a tolerance a DoF must be to count as exceeding it (numerical slack).
pub const EXCEED_SLACK: f64 = 1e-9;

/// The metrics of one run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct RunMetrics {
    /// Ticks.
    pub ticks: usize,
    /// Mean position error norm over the DoFs without tolerance (m); NaN if there are none.
    pub position_error: f64,
    /// Mean rotation error norm over the DoFs without tolerance (rad); NaN if there are none.
    pub rotation_error: f64,
    /// Mean |joint velocity| over joints and ticks (rad/s).
    pub velocity: f64,
    /// Mean |joint acceleration| (rad/s²).
    pub acceleration: f64,
    /// Mean |joint jerk| (rad/s³).
    pub jerk: f64,
    /// Mean Yoshikawa manipulability.
    pub manipulability: f64,
    /// Ticks where some DoF with a finite, nonzero tolerance is outside it.
    pub exceeded: usize,
    /// Total joint movement Σ|Δq| over joints and ticks (rad).
    pub movement: f64,
    /// Ticks with a joint outside its limits.
    pub limit_violations: usize,
    /// Ticks with a non-finite joint value.
    pub non_finite: usize,
    /// Largest strict-DoF position error (m).
    pub position_error_max: f64,
    /// Solve time per tick, median (µs).
    pub solve_us_p50: f64,
    /// 99th percentile (µs).
    pub solve_us_p99: f64,
    /// The largest |joint velocity| over its bound `v̄` (by finite differences; at most 1 for
    /// the motion generator).
    pub max_velocity_ratio: f64,
    /// The largest |joint acceleration| over its bound `ā` (0 where no `ā` is known).
    pub max_acceleration_ratio: f64,
    /// Ticks the motion generator reported a joint held at a velocity or acceleration bound.
    pub limited_ticks: usize,
}

/// Computes the metrics of trajectory `qs` (one configuration per goal row, started at rest at
/// `q_start`) with per-tick solve times `solve_us`, and the per-tick joint-jerk norm (rad/s³;
/// NaN at a non-finite tick).
pub fn measure(
    model: &RobotModel,
    rows: &[GoalRow],
    q_start: &[f64],
    qs: &[[f64; MAX_DOF]],
    solve_us: &[f64],
    dt: f64,
    bounds: Bounds,
) -> (RunMetrics, Vec<f64>) {
    let n = model.dof();
    let chain = &model.chains[0];
    let (lower, upper) = (model.lower_limits(), model.upper_limits());
    let mut kin = KinematicState::new(model);
    let mut jacobian = Jacobian::zeros();
    let mut m = RunMetrics {
        ticks: qs.len(),
        ..Default::default()
    };
    let mut history = [padded(q_start); 3];
    let mut sums = Sums::default();
    let mut jerk_trace = Vec::with_capacity(qs.len());
    for (q, row) in qs.iter().zip(rows) {
        let q = &q[..n];
        if q.iter().any(|v| !v.is_finite()) {
            m.non_finite += 1;
            jerk_trace.push(f64::NAN);
            continue;
        }
        if outside_limits(q, &lower, &upper) {
            m.limit_violations += 1;
        }
        jerk_trace.push(add_motion(&mut m, &mut sums, q, &history, dt, bounds));
        history = [padded(q), history[0], history[1]];

        kin.update(model, q);
        kin.jacobian(model, chain.ee_link, &mut jacobian);
        sums.manipulability += manipulability(&jacobian);
        let e = pose_error(&kin, chain.ee_link, row);
        add_pose_error(&mut m, &mut sums, &e, &row.chains[0].2);
    }
    finish(&mut m, &sums, n, solve_us);
    (m, jerk_trace)
}

/// Running sums over a run's finite ticks, from which the means are taken.
#[derive(Default)]
struct Sums {
    position: f64,
    position_ticks: usize,
    rotation: f64,
    rotation_ticks: usize,
    velocity: f64,
    acceleration: f64,
    jerk: f64,
    manipulability: f64,
}

/// Configuration `q` in a full-length array, zero beyond its DoFs.
fn padded(q: &[f64]) -> [f64; MAX_DOF] {
    let mut out = [0.0; MAX_DOF];
    out[..q.len()].copy_from_slice(q);
    out
}

/// Whether some joint of `q` is outside its limits.
fn outside_limits(q: &[f64], lower: &[f64], upper: &[f64]) -> bool {
    q.iter()
        .zip(lower.iter().zip(upper))
        .any(|(v, (l, u))| v < l || v > u)
}

/// Adds tick `q`'s joint velocities, accelerations, jerks and movement (after the last three
/// ticks `history`, newest first) to the sums and maxima; returns its joint-jerk norm.
fn add_motion(
    m: &mut RunMetrics,
    sums: &mut Sums,
    q: &[f64],
    history: &[[f64; MAX_DOF]; 3],
    dt: f64,
    bounds: Bounds,
) -> f64 {
    let mut jerk_sq = 0.0;
    for j in 0..q.len() {
        let (v, a, jk) = derivatives(q[j], history[0][j], history[1][j], history[2][j], dt);
        let (v_ratio, a_ratio) = bounds.ratios(j, v, a);
        m.max_velocity_ratio = m.max_velocity_ratio.max(v_ratio);
        m.max_acceleration_ratio = m.max_acceleration_ratio.max(a_ratio);
        sums.velocity += v.abs();
        sums.acceleration += a.abs();
        sums.jerk += jk.abs();
        jerk_sq += jk * jk;
        m.movement += (q[j] - history[0][j]).abs();
    }
    jerk_sq.sqrt()
}

/// The end effector's position and rotation error against `row`'s first goal, in its frame.
fn pose_error(kin: &KinematicState, ee_link: usize, row: &GoalRow) -> [f64; 6] {
    let (p, quat, _) = row.chains[0];
    let goal_p = nalgebra::Vector3::from(p);
    let goal_r = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
        quat[3], quat[0], quat[1], quat[2],
    ));
    let pose = kin.pose(ee_link);
    let ep = position_error(pose, &goal_p, &goal_r);
    let er = rotation_error(&pose.rotation, &goal_r);
    [ep.x, ep.y, ep.z, er.x, er.y, er.z]
}

/// The norm of error `e` over the DoFs of `range` without tolerance, if there are any.
fn strict_norm(e: &[f64; 6], tol: &[f64; 6], range: std::ops::Range<usize>) -> Option<f64> {
    let mut any = false;
    let sq: f64 = range
        .filter(|&i| tol[i] == 0.0)
        .map(|i| {
            any = true;
            e[i] * e[i]
        })
        .sum();
    any.then(|| sq.sqrt())
}

/// Adds one tick's pose error `e` under tolerances `tol` to the strict-DoF sums, the largest
/// position error and the exceedance count.
fn add_pose_error(m: &mut RunMetrics, sums: &mut Sums, e: &[f64; 6], tol: &[f64; 6]) {
    if let Some(ep) = strict_norm(e, tol, 0..3) {
        sums.position += ep;
        sums.position_ticks += 1;
        m.position_error_max = m.position_error_max.max(ep);
    }
    if let Some(er) = strict_norm(e, tol, 3..6) {
        sums.rotation += er;
        sums.rotation_ticks += 1;
    }
    if (0..6).any(|i| tol[i] > 0.0 && tol[i].is_finite() && e[i].abs() > tol[i] + EXCEED_SLACK) {
        m.exceeded += 1;
    }
}

/// `sum` over `count`, or NaN if the count is 0.
fn mean_or_nan(sum: f64, count: usize) -> f64 {
    if count > 0 {
        sum / count as f64
    } else {
        f64::NAN
    }
}

/// Sets the means from the sums (over the finite ticks of an `n`-DoF robot) and the solve-time
/// quantiles from `solve_us`.
fn finish(m: &mut RunMetrics, sums: &Sums, n: usize, solve_us: &[f64]) {
    let finite_ticks = (m.ticks - m.non_finite).max(1) as f64;
    let per_joint = finite_ticks * n as f64;
    m.position_error = mean_or_nan(sums.position, sums.position_ticks);
    m.rotation_error = mean_or_nan(sums.rotation, sums.rotation_ticks);
    m.velocity = sums.velocity / per_joint;
    m.acceleration = sums.acceleration / per_joint;
    m.jerk = sums.jerk / per_joint;
    m.manipulability = sums.manipulability / finite_ticks;
    let mut times = solve_us.to_vec();
    times.sort_by(f64::total_cmp);
    m.solve_us_p50 = quantile(&times, 0.5);
    m.solve_us_p99 = quantile(&times, 0.99);
}

#[cfg(test)]
mod tests {
    use super::*;

    const NO_BOUND: [f64; MAX_DOF] = [f64::INFINITY; MAX_DOF];

    fn unbounded(_: &RobotModel) -> Bounds<'static> {
        Bounds {
            velocity: &NO_BOUND,
            acceleration: &NO_BOUND,
        }
    }
    use rangedik_core::robot::Robot;

    fn row_at(model: &RobotModel, q: &[f64], tol: [f64; 6]) -> GoalRow {
        let mut kin = KinematicState::new(model);
        kin.update(model, q);
        let pose = kin.pose(model.chains[0].ee_link);
        let r = pose.rotation.as_ref();
        let p = pose.translation.vector;
        let mut chains =
            [([0.0; 3], [0.0, 0.0, 0.0, 1.0], [0.0; 6]); rangedik_core::goals::MAX_CHAINS];
        chains[0] = ([p.x, p.y, p.z], [r.i, r.j, r.k, r.w], tol);
        GoalRow {
            t: 0.0,
            chains,
            count: 1,
        }
    }

    #[test]
    fn a_constant_velocity_ramp_has_the_expected_derivatives() {
        let robot = Robot::builtin_ur5();
        let model = &robot.model;
        let dt = 1.0 / 30.0;
        let q0 = robot.q0.clone();
        // Joint 0 moves at 0.3 rad/s from rest: one acceleration jump, then constant velocity.
        let qs: Vec<[f64; MAX_DOF]> = (1..=10)
            .map(|k| {
                let mut q = [0.0; MAX_DOF];
                q[..6].copy_from_slice(&q0);
                q[0] += 0.3 * dt * k as f64;
                q
            })
            .collect();
        let rows: Vec<GoalRow> = qs
            .iter()
            .map(|q| row_at(model, &q[..6], [0.0; 6]))
            .collect();
        let (m, trace) = measure(model, &rows, &q0, &qs, &[1.0; 10], dt, unbounded(model));
        // The one jerk pulse: up at the first tick, down at the second, zero after.
        assert!((trace[0] - 0.3 / dt / dt).abs() < 1e-6 && (trace[1] - 0.3 / dt / dt).abs() < 1e-6);
        assert!(trace[2..].iter().all(|j| j.abs() < 1e-6));
        assert!((m.velocity - 0.3 / 6.0).abs() < 1e-9, "{}", m.velocity);
        assert!((m.movement - 0.3 * dt * 10.0).abs() < 1e-12);
        // Σ|a| = 0.3/dt (the one jump), Σ|j| = 0.3/dt² + 0.3/dt² (up, then down).
        assert!((m.acceleration - 0.3 / dt / 60.0).abs() < 1e-9);
        assert!((m.jerk - 2.0 * 0.3 / dt / dt / 60.0).abs() < 1e-6);
        assert!(m.position_error < 1e-12 && m.rotation_error < 1e-12);
        assert_eq!((m.exceeded, m.limit_violations, m.non_finite), (0, 0, 0));
        assert!(m.manipulability > 0.0);
    }

    #[test]
    fn exceedances_strict_errors_and_bad_outputs_are_counted() {
        let robot = Robot::builtin_ur5();
        let model = &robot.model;
        let q0 = robot.q0.clone();
        let mut moved = q0.clone();
        moved[0] += 0.2; // the tool swings ~0.1 m sideways
                         // Goal at q0, x/y ±1 cm, the rest free: `moved` exceeds, q0 does not.
        let inf = f64::INFINITY;
        let row = row_at(model, &q0, [0.01, 0.01, inf, inf, inf, inf]);
        let mut a = [0.0; MAX_DOF];
        a[..6].copy_from_slice(&q0);
        let mut b = [0.0; MAX_DOF];
        b[..6].copy_from_slice(&moved);
        let mut nan = a;
        nan[2] = f64::NAN;
        let mut out = a;
        out[1] = 100.0;
        let (m, _) = measure(
            model,
            &[row; 2],
            &q0,
            &[a, b],
            &[1.0; 2],
            1.0 / 30.0,
            unbounded(model),
        );
        assert_eq!(m.exceeded, 1, "b exceeds, a does not");
        assert_eq!((m.non_finite, m.limit_violations), (0, 0));
        let (bad, trace) = measure(
            model,
            &[row; 2],
            &q0,
            &[nan, out],
            &[1.0; 2],
            1.0 / 30.0,
            unbounded(model),
        );
        assert!(trace[0].is_nan() && trace[1].is_finite());
        assert_eq!((bad.non_finite, bad.limit_violations), (1, 1));
        assert!(
            m.position_error.is_nan() && m.rotation_error.is_nan(),
            "no strict DoF"
        );
    }
}
