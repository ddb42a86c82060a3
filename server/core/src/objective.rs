//! The objective (Eq. 5): `F(q) = Σ w_j f_j(χ_j(q))`, with its analytic gradient.
//!
//! One [`Objective`] holds the robot, its scratch space and the current tick's goals and history;
//! [`Objective::eval`] allocates nothing.

use std::sync::Arc;

use nalgebra::{Point3, Vector3};
use serde::{Deserialize, Serialize};

use crate::goals::{Goals, MAX_CHAINS};
use crate::kinematics::{Jacobian, KinematicState};
use crate::losses::{swamp_jet, Goal, LossParams};
use crate::model::{RobotModel, MAX_DOF};
use crate::robot::Robot;
use crate::tasks::look_at::{look_at_angle, Camera};
use crate::tasks::manipulability::{manipulability, manipulability_and_gradient};
use crate::tasks::pose::{left_jacobian_inverse, position_error, rotation_error};
use crate::tasks::self_collision::{
    add_distance_gradient, capsule_distance, placed_distance, Capsule, PlacedCapsule,
};
use crate::tasks::smoothness::tick_differences;

/// The solver's Gauss–Newton model of `∇²F`: `Σ w f''⁺(χ) ∇χ ∇χᵀ` (only the first `dof` rows
/// and columns are used).
pub type Hessian = nalgebra::SMatrix<f64, MAX_DOF, MAX_DOF>;

/// `H += s · v vᵀ` over the first `n` entries.
#[inline]
fn add_outer(h: &mut Hessian, v: &[f64], s: f64, n: usize) {
    if s <= 0.0 {
        return;
    }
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

/// Task weights `w_j`. Pose weights are per DoF, self-collision per pair.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Weights {
    /// End-effector position, per DoF.
    pub position: f64,
    /// End-effector rotation, per DoF.
    pub rotation: f64,
    /// Joint velocity, per joint.
    pub velocity: f64,
    /// Joint acceleration, per joint.
    pub acceleration: f64,
    /// Joint jerk, per joint.
    pub jerk: f64,
    /// Manipulability, per chain.
    pub manipulability: f64,
    /// Self-collision, per link pair.
    pub self_collision: f64,
    /// Look-at.
    pub look_at: f64,
    /// Joint-space ranges, per joint.
    pub joint: f64,
}

impl Default for Weights {
    fn default() -> Self {
        // The authors' starting values; see README's tuning section for ours.
        Self {
            position: 50.0,
            rotation: 10.0,
            velocity: 0.7,
            acceleration: 0.5,
            jerk: 0.3,
            manipulability: 1.0,
            self_collision: 0.01,
            look_at: 5.0,
            joint: 1.0,
        }
    }
}

/// Loss parameters `Ω` per task kind.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LossSettings {
    /// Position error (m).
    pub position: LossParams,
    /// Rotation error (rad).
    pub rotation: LossParams,
    /// Velocity, as the per-tick difference `v·dt` (rad).
    pub velocity: LossParams,
    /// Acceleration, as `a·dt²` (rad).
    pub acceleration: LossParams,
    /// Jerk, as `j·dt³` (rad).
    pub jerk: LossParams,
    /// Manipulability.
    pub manipulability: LossParams,
    /// Self-collision distance (m).
    pub self_collision: LossParams,
    /// Look-at angle (rad).
    pub look_at: LossParams,
    /// Joint-space ranges (rad or m).
    pub joint: LossParams,
}

impl Default for LossSettings {
    fn default() -> Self {
        let g = LossParams::GROOVE;
        Self {
            position: g,
            rotation: g,
            velocity: g,
            acceleration: g,
            jerk: g,
            // The authors' manipulability Groove is wide and shallow: c = 0.5, a2 = 0.1.
            manipulability: LossParams {
                c: 0.5,
                a2: 0.1,
                ..g
            },
            self_collision: LossParams {
                one_sided_width: 0.05,
                ..g
            },
            look_at: g,
            joint: LossParams {
                one_sided_width: 0.1,
                ..g
            },
        }
    }
}

/// Which tasks run, with what weights and loss parameters.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TaskSettings {
    /// Weights.
    pub weights: Weights,
    /// Loss parameters.
    pub losses: LossSettings,
    /// The time step (s) assumed when none is known yet (the first tick after a reset).
    pub nominal_dt: f64,
    /// The manipulability task's goal value (the paper's Groove at 1, i.e. "more").
    pub manipulability_goal: f64,
    /// The look-at task's cone half-angle (rad); 0 makes it a specific goal.
    pub look_at_cone: f64,
}

impl Default for TaskSettings {
    fn default() -> Self {
        Self {
            weights: Weights::default(),
            losses: LossSettings::default(),
            nominal_dt: 1.0 / 30.0,
            manipulability_goal: 1.0,
            look_at_cone: 0.2,
        }
    }
}

/// Per-task-kind losses `Σ w f` at a configuration, for telemetry and tests.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct TaskLosses {
    /// Position tasks.
    pub position: f64,
    /// Rotation tasks.
    pub rotation: f64,
    /// Velocity tasks.
    pub velocity: f64,
    /// Acceleration tasks.
    pub acceleration: f64,
    /// Jerk tasks.
    pub jerk: f64,
    /// Manipulability tasks.
    pub manipulability: f64,
    /// Self-collision tasks.
    pub self_collision: f64,
    /// Look-at task.
    pub look_at: f64,
    /// Joint-space tasks.
    pub joint: f64,
}

impl TaskLosses {
    /// The sum over all kinds.
    pub fn total(&self) -> f64 {
        self.position
            + self.rotation
            + self.velocity
            + self.acceleration
            + self.jerk
            + self.manipulability
            + self.self_collision
            + self.look_at
            + self.joint
    }
}

/// The weighted-sum objective of one robot.
pub struct Objective {
    model: Arc<RobotModel>,
    kin: KinematicState,
    jacobian: Jacobian,
    scratch: [f64; MAX_DOF],
    settings: TaskSettings,
    capsules: Vec<Capsule>,
    placed: Vec<PlacedCapsule>,
    pairs: Vec<(usize, usize)>,
    min_distance: f64,
    camera: Option<Camera>,
    /// Per joint: the velocity and acceleration goals in reference-tick units.
    velocity_goals: [Goal; MAX_DOF],
    acceleration_goals: [Goal; MAX_DOF],
    velocity_limits: [f64; MAX_DOF],
    acceleration_limits: [f64; MAX_DOF],
    goals: Goals,
    /// Previous solutions, most recent first.
    history: [[f64; MAX_DOF]; 3],
    dt: f64,
    /// Memo of the last evaluation (PANOC asks for cost and gradient at the same points).
    memo_q: [f64; MAX_DOF],
    memo_value: f64,
    memo_grad: [f64; MAX_DOF],
    memo: Memo,
    evaluations: u64,
}

#[derive(Clone, Copy, PartialEq)]
enum Memo {
    Empty,
    ValueAndGradient,
}

impl Objective {
    /// An objective for `robot`, with history at `robot.q0` and no goals.
    pub fn new(robot: &Robot) -> Self {
        let model = robot.model.clone();
        let mut velocity_limits = [f64::INFINITY; MAX_DOF];
        let mut acceleration_limits = [f64::INFINITY; MAX_DOF];
        for (i, var) in model.vars.iter().enumerate() {
            velocity_limits[i] = var.velocity;
            acceleration_limits[i] = robot.acceleration_limits[i];
        }
        let mut q0 = [0.0; MAX_DOF];
        q0[..model.dof()].copy_from_slice(&robot.q0);
        let mut objective = Self {
            kin: KinematicState::new(&model),
            model,
            jacobian: Jacobian::zeros(),
            scratch: [0.0; MAX_DOF],
            settings: robot.tasks,
            capsules: robot.capsules.clone(),
            placed: Vec::with_capacity(robot.capsules.len()),
            pairs: robot.collision_pairs.clone(),
            min_distance: robot.min_distance,
            camera: robot.camera,
            velocity_goals: [Goal::Free; MAX_DOF],
            acceleration_goals: [Goal::Free; MAX_DOF],
            velocity_limits,
            acceleration_limits,
            goals: Goals::default(),
            history: [q0; 3],
            dt: robot.tasks.nominal_dt,
            memo_q: [f64::NAN; MAX_DOF],
            memo_value: 0.0,
            memo_grad: [0.0; MAX_DOF],
            memo: Memo::Empty,
            evaluations: 0,
        };
        objective.update_smoothness_goals();
        objective
    }

    /// The velocity and acceleration ranges for this tick: the motor limits times `dt` and
    /// `max(dt, nominal_dt)²`. Below the nominal time step the acceleration range keeps its
    /// nominal width: a per-tick acceleration wall at a high rate (1.5e-5 rad per tick² for
    /// 15 rad/s² at 1 kHz) makes the greedy one-tick solution oscillate and diverge while the
    /// robot catches up with a moving goal (measured: metres of error at 1 kHz, 35 µm without).
    fn update_smoothness_goals(&mut self) {
        let tau_a = self.dt.max(self.settings.nominal_dt);
        for i in 0..self.model.dof() {
            let (v, a) = (
                self.velocity_limits[i] * self.dt,
                self.acceleration_limits[i] * tau_a * tau_a,
            );
            self.velocity_goals[i] = if v.is_finite() {
                Goal::RangePreferred(-v, v, 0.0)
            } else {
                Goal::Specific(0.0)
            };
            self.acceleration_goals[i] = if a.is_finite() {
                Goal::RangePreferred(-a, a, 0.0)
            } else {
                Goal::Specific(0.0)
            };
        }
    }

    /// The robot model.
    pub fn model(&self) -> &RobotModel {
        &self.model
    }

    /// The task settings in force.
    pub fn settings(&self) -> &TaskSettings {
        &self.settings
    }

    /// Replaces the task settings (weights, losses, time scale). Validate before calling.
    pub fn set_settings(&mut self, settings: TaskSettings) {
        self.settings = settings;
        self.update_smoothness_goals();
        self.memo = Memo::Empty;
    }

    /// Sets this tick's goals, the previous three solutions (most recent first) and `dt`.
    pub fn set_tick(&mut self, goals: &Goals, history: &[[f64; MAX_DOF]; 3], dt: f64) {
        self.goals = *goals;
        self.history = *history;
        self.dt = dt;
        self.update_smoothness_goals();
        self.memo = Memo::Empty;
    }

    /// How many full evaluations have run (for benchmarks and tests).
    pub fn evaluations(&self) -> u64 {
        self.evaluations
    }

    /// The kinematic state of the last evaluation.
    pub fn kinematics(&self) -> &KinematicState {
        &self.kin
    }

    /// `F(q)`, and `∇F(q)` into `grad` when given.
    pub fn eval(&mut self, q: &[f64], grad: Option<&mut [f64]>) -> f64 {
        let n = self.model.dof();
        let same = self.memo != Memo::Empty && q == &self.memo_q[..n];
        match grad {
            None if same => self.memo_value,
            Some(g) if same && self.memo == Memo::ValueAndGradient => {
                g.copy_from_slice(&self.memo_grad[..n]);
                self.memo_value
            }
            // PANOC asks for the gradient at most points whose cost it asks for, right after;
            // the gradient costs a fraction of the kinematics, so compute both at once.
            grad => {
                let value = self.evaluate(q, true, None, None);
                if let Some(g) = grad {
                    g.copy_from_slice(&self.memo_grad[..n]);
                }
                self.memo_q[..n].copy_from_slice(q);
                self.memo_value = value;
                self.memo = Memo::ValueAndGradient;
                value
            }
        }
    }

    /// `F(q)`, `∇F(q)` into `grad`, and the Gauss–Newton model of the Hessian into `hess`:
    /// `Σ w max(f''(χ), 0) ∇χ ∇χᵀ` — exact for the curvature of each loss, without the
    /// second derivatives of the task functions (small near the optimum, where the pose tasks'
    /// slopes vanish), and positive semi-definite.
    pub fn eval_with_hessian(&mut self, q: &[f64], grad: &mut [f64], hess: &mut Hessian) -> f64 {
        let n = self.model.dof();
        let value = self.evaluate(q, true, None, Some(hess));
        grad.copy_from_slice(&self.memo_grad[..n]);
        self.memo_q[..n].copy_from_slice(q);
        self.memo_value = value;
        self.memo = Memo::ValueAndGradient;
        value
    }

    /// Per-task-kind losses at `q`.
    pub fn breakdown(&mut self, q: &[f64]) -> TaskLosses {
        let mut losses = TaskLosses::default();
        self.evaluate(q, false, Some(&mut losses), None);
        self.memo = Memo::Empty;
        losses
    }

    /// The full evaluation; the gradient, when asked for, goes to `self.memo_grad`, and the
    /// Gauss–Newton Hessian into `hess` when given (which implies the gradient).
    fn evaluate(
        &mut self,
        q: &[f64],
        with_grad: bool,
        mut parts: Option<&mut TaskLosses>,
        mut hess: Option<&mut Hessian>,
    ) -> f64 {
        self.evaluations += 1;
        let n = self.model.dof();
        let with_grad = with_grad || hess.is_some();
        if let Some(h) = hess.as_deref_mut() {
            h.view_mut((0, 0), (n, n)).fill(0.0);
        }
        let model = self.model.clone();
        let model: &RobotModel = &model;
        self.kin.update(model, q);
        let grad = &mut self.memo_grad[..n];
        grad.iter_mut().for_each(|g| *g = 0.0);
        let s = self.settings;
        let w = s.weights;
        let mut add = |kind: fn(&mut TaskLosses) -> &mut f64, value: f64| {
            if let Some(p) = parts.as_deref_mut() {
                *kind(p) += value;
            }
            value
        };
        let mut total = 0.0;

        for (c, chain) in model.chains.iter().enumerate().take(MAX_CHAINS) {
            let pose_goal = self.goals.poses[c];
            let manip = w.manipulability != 0.0 && chain.vars.len() >= 6;
            if pose_goal.is_none() && !manip {
                continue;
            }
            self.kin.jacobian(model, chain.ee_link, &mut self.jacobian);
            if let Some(goal) = pose_goal {
                let pose = self.kin.pose(chain.ee_link);
                let ep = position_error(pose, &goal.position, &goal.orientation);
                let er = rotation_error(&pose.rotation, &goal.orientation);
                // Loss slopes per DoF, then one pass over the chain's columns:
                // ∂/∂q_j Σ_i w f_i(e_i) = (R_g · w f'_p) · Jv_j + (R_g J_l⁻ᵀ(e_r) · w f'_r) · Jω_j.
                let mut dp = Vector3::zeros();
                let mut dr = Vector3::zeros();
                let mut curv = [0.0; 6];
                for i in 0..3 {
                    if goal.position_goals[i].is_active() {
                        let (f, df, d2f) = goal.position_goals[i].jet(ep[i], &s.losses.position);
                        total += add(|p| &mut p.position, w.position * f);
                        dp[i] = w.position * df;
                        curv[i] = w.position * d2f;
                    }
                    if goal.rotation_goals[i].is_active() {
                        let (f, df, d2f) = goal.rotation_goals[i].jet(er[i], &s.losses.rotation);
                        total += add(|p| &mut p.rotation, w.rotation * f);
                        dr[i] = w.rotation * df;
                        curv[i + 3] = w.rotation * d2f;
                    }
                }
                let jl_inv = left_jacobian_inverse(&er);
                if let Some(h) = hess.as_deref_mut() {
                    // Rows of ∂χ/∂q: R_gᵀ J_v and J_l⁻¹(e_r) R_gᵀ J_ω.
                    let rgt = goal
                        .orientation
                        .to_rotation_matrix()
                        .transpose()
                        .into_inner();
                    let rows_p = rgt * self.jacobian.fixed_rows::<3>(0);
                    let rows_r = (jl_inv * rgt) * self.jacobian.fixed_rows::<3>(3);
                    let mut row = [0.0; MAX_DOF];
                    for (i, &k) in curv.iter().enumerate() {
                        if k > 0.0 {
                            let m = if i < 3 { &rows_p } else { &rows_r };
                            for (j, r) in row.iter_mut().enumerate().take(n) {
                                *r = m[(i % 3, j)];
                            }
                            add_outer(h, &row, k, n);
                        }
                    }
                }
                if with_grad {
                    let a = goal.orientation * dp;
                    let b = goal.orientation * (jl_inv.transpose() * dr);
                    for &j in &chain.vars {
                        let lin = self.jacobian.fixed_view::<3, 1>(0, j);
                        let ang = self.jacobian.fixed_view::<3, 1>(3, j);
                        grad[j] += a.dot(&lin) + b.dot(&ang);
                    }
                }
            }
            if manip {
                let goal = Goal::Specific(s.manipulability_goal);
                let m = if with_grad {
                    manipulability_and_gradient(&self.kin, chain, &self.jacobian, &mut self.scratch)
                } else {
                    manipulability(&self.jacobian)
                };
                let (f, df, d2f) = goal.jet(m, &s.losses.manipulability);
                total += add(|p| &mut p.manipulability, w.manipulability * f);
                if with_grad {
                    for (g, dm) in grad.iter_mut().zip(&self.scratch) {
                        *g += w.manipulability * df * dm;
                    }
                }
                if let Some(h) = hess.as_deref_mut() {
                    add_outer(h, &self.scratch, w.manipulability * d2f, n);
                }
            }
        }

        // Smoothness and joint-space tasks, joint by joint, on per-tick differences (see
        // `tasks::smoothness`): d(Δq)/dq = 1.
        let [h1, h2, h3] = &self.history;
        for i in 0..n {
            let (v, a, j) = tick_differences(q[i], h1[i], h2[i], h3[i]);
            let mut dqi = 0.0;
            let mut curv = 0.0;
            let mut term = |goal: &Goal, x: f64, weight: f64, p: &LossParams| {
                let (f, df, d2f) = goal.jet(x, p);
                dqi += weight * df;
                curv += weight * d2f.max(0.0);
                weight * f
            };
            if w.velocity != 0.0 {
                let f = term(&self.velocity_goals[i], v, w.velocity, &s.losses.velocity);
                total += add(|p| &mut p.velocity, f);
            }
            if w.acceleration != 0.0 {
                let f = term(
                    &self.acceleration_goals[i],
                    a,
                    w.acceleration,
                    &s.losses.acceleration,
                );
                total += add(|p| &mut p.acceleration, f);
            }
            if w.jerk != 0.0 {
                let f = term(&Goal::Specific(0.0), j, w.jerk, &s.losses.jerk);
                total += add(|p| &mut p.jerk, f);
            }
            let joint_goal = self.goals.joints[i];
            if joint_goal.is_active() {
                let f = term(&joint_goal, q[i], w.joint, &s.losses.joint);
                total += add(|p| &mut p.joint, f);
            }
            grad[i] += dqi;
            if let Some(h) = hess.as_deref_mut() {
                h[(i, i)] += curv;
            }
        }

        if w.self_collision != 0.0 && !self.pairs.is_empty() {
            self.placed.clear();
            for capsule in &self.capsules {
                self.placed.push(capsule.place(&self.kin));
            }
            // Beyond the one-sided wall region the Swamp is exactly −1 with zero slope, so
            // pairs whose bounding spheres are that far apart need no closest points.
            let flat_beyond = self.min_distance + s.losses.self_collision.one_sided_width;
            for &(a, b) in &self.pairs {
                let (pa, pb) = (&self.placed[a], &self.placed[b]);
                if pa.distance_lower_bound(pb) > flat_beyond {
                    total += add(|p| &mut p.self_collision, -w.self_collision);
                    continue;
                }
                let (ca, cb) = (&self.capsules[a], &self.capsules[b]);
                let d = placed_distance(pa, pb);
                let (f, df, d2f) = swamp_jet(
                    d.distance,
                    self.min_distance,
                    f64::INFINITY,
                    &s.losses.self_collision,
                );
                total += add(|p| &mut p.self_collision, w.self_collision * f);
                if with_grad && df != 0.0 {
                    // ∇d once: the gradient's term, and the Hessian model's when asked for.
                    let mut dd = [0.0; MAX_DOF];
                    add_distance_gradient(&self.kin, model, ca, cb, &d, 1.0, &mut dd[..n]);
                    for (g, x) in grad.iter_mut().zip(&dd) {
                        *g += w.self_collision * df * x;
                    }
                    if let Some(h) = hess.as_deref_mut() {
                        add_outer(h, &dd, w.self_collision * d2f, n);
                    }
                }
            }
        }

        if let (Some(camera), Some(target)) = (&self.camera, &self.goals.look_at) {
            let theta = look_at_angle(
                &self.kin,
                model,
                camera,
                target,
                with_grad.then_some(&mut self.scratch[..n]),
            );
            let cone = s.look_at_cone;
            let goal = if cone > 0.0 {
                Goal::RangePreferred(-cone, cone, 0.0)
            } else {
                Goal::Specific(0.0)
            };
            let (f, df, d2f) = goal.jet(theta, &s.losses.look_at);
            total += add(|p| &mut p.look_at, w.look_at * f);
            if with_grad {
                for (g, dt) in grad.iter_mut().zip(&self.scratch[..n]) {
                    *g += w.look_at * df * dt;
                }
            }
            if let Some(h) = hess {
                add_outer(h, &self.scratch, w.look_at * d2f, n);
            }
        }
        total
    }

    /// The distance of every checked capsule pair at `q` (for tests and telemetry).
    pub fn pair_distances(&mut self, q: &[f64], out: &mut Vec<f64>) {
        self.kin.update(&self.model, q);
        self.memo = Memo::Empty;
        out.clear();
        for &(a, b) in &self.pairs {
            out.push(capsule_distance(&self.kin, &self.capsules[a], &self.capsules[b]).distance);
        }
    }

    /// The look-at angle at `q`, if a camera and a target are set.
    pub fn look_at_angle(&mut self, q: &[f64]) -> Option<f64> {
        self.kin.update(&self.model, q);
        self.memo = Memo::Empty;
        self.current_look_at_angle()
    }

    /// The look-at angle at the configuration of the last evaluation, if a camera and a target
    /// are set.
    pub fn current_look_at_angle(&self) -> Option<f64> {
        match (&self.camera, &self.goals.look_at) {
            (Some(camera), Some(target)) => {
                Some(look_at_angle(&self.kin, &self.model, camera, target, None))
            }
            _ => None,
        }
    }

    /// The camera, if any.
    pub fn camera(&self) -> Option<&Camera> {
        self.camera.as_ref()
    }

    /// The world position of the camera target, if set.
    pub fn look_at_target(&self) -> Option<Point3<f64>> {
        self.goals.look_at
    }
}
