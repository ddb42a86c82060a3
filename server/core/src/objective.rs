//! The objective (Eq. 5): `F(q) = Σ w_j f_j(χ_j(q))`, with its analytic gradient and the
//! Gauss–Newton model of its Hessian.
//!
//! One [`Objective`] holds the robot's model and tasks, its scratch space and the current tick's
//! goals and history; it sums what each task of [`crate::tasks`] adds. [`Objective::eval`]
//! allocates nothing.

use std::sync::Arc;

use nalgebra::Isometry3;

use crate::clearance::{sweep, sweep_reach, Below, Clearance, Measure, Near, Placed};
use crate::goals::{Goals, MAX_CHAINS};
use crate::kinematics::{Jacobian, KinematicState};
use crate::model::{RobotModel, MAX_DOF};
use crate::settings::{TaskKind, TaskLosses, TaskSettings};
use crate::tasks::look_at::{self, look_at_angle, Camera};
use crate::tasks::self_collision::{Found, SelfCollision};
use crate::tasks::smoothness::Smoothness;
use crate::tasks::world_collision::{Closest, WorldCollision};
use crate::tasks::{joint_range, manipulability, pose, Hessian, ModelRows, Terms};
use crate::world::World;

/// The weighted-sum objective of one robot.
pub struct Objective {
    model: Arc<RobotModel>,
    kin: KinematicState,
    /// The configuration `kin` holds (NaN before the first).
    kin_q: [f64; MAX_DOF],
    jacobian: Jacobian,
    scratch: [f64; MAX_DOF],
    settings: TaskSettings,
    self_collision: SelfCollision,
    /// What the last evaluation of the self-collision task found (at `kin_q` when
    /// `placed_valid`, at `placed_at` in any case).
    found: Found,
    world: WorldCollision,
    camera: Option<Camera>,
    smoothness: Smoothness,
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
    /// How far any point of the robot can be from a joint axis (m), for [`Terms::reach`].
    reach: f64,
    /// [`Terms::neglected`] of the evaluation at `memo_q` when the memo has its gradient.
    memo_neglected: f64,
    /// Bumped whenever the collision geometry changes (the world, a `min_distance`).
    geometry_epoch: u64,
    /// Whether `found` holds the self-collision capsules at `kin_q` (the
    /// last evaluation ran the self-collision task there).
    placed_valid: bool,
    /// Where `found` was found (NaN: nowhere yet).
    placed_at: [f64; MAX_DOF],
    /// [`sweep_reach`] of the self-collision capsules.
    sweep_reach: [f64; MAX_DOF],
    /// The task rows of the last evaluation with a Hessian model.
    rows: Box<ModelRows>,
    /// Where that evaluation was (NaN: none since the goals or settings changed).
    rows_q: [f64; MAX_DOF],
}

#[derive(Clone, Copy, PartialEq)]
enum Memo {
    Empty,
    /// `memo_value` is the value at `memo_q`.
    Value,
    /// `memo_value` and `memo_grad` are the value and gradient at `memo_q`.
    ValueAndGradient,
}

impl Objective {
    /// The objective of a robot with this model, these acceleration limits per joint (∞ where
    /// unknown; the velocity limits are the model's), self-collision tasks and camera, with no
    /// goals. Its history is the robot at rest at `q0`.
    pub fn new(
        model: Arc<RobotModel>,
        q0: &[f64],
        acceleration_limits: &[f64],
        self_collision: SelfCollision,
        camera: Option<Camera>,
        settings: TaskSettings,
    ) -> Self {
        let velocity_limits: Vec<f64> = model.vars.iter().map(|v| v.velocity).collect();
        // Every link origin is within the sum of the joint offsets of the base; a capsule
        // reaches its endpoints' offsets and radius beyond its link's origin.
        let offsets: f64 = model
            .links
            .iter()
            .map(|l| l.origin.translation.vector.norm())
            .sum();
        let beyond = self_collision
            .capsules
            .iter()
            .map(|c| c.start.coords.norm().max(c.end.coords.norm()) + c.radius)
            .fold(0.0, f64::max);
        let reach = 2.0 * (offsets + beyond).max(0.1);
        let sweep_reach = sweep_reach(&model, &self_collision);
        let mut history = [0.0; MAX_DOF];
        history[..q0.len()].copy_from_slice(q0);
        let smoothness = Smoothness::new(
            &velocity_limits,
            acceleration_limits,
            settings.velocity_scale,
            settings.nominal_dt,
        );
        Self {
            kin: KinematicState::new(&model),
            kin_q: [f64::NAN; MAX_DOF],
            jacobian: Jacobian::zeros(),
            scratch: [0.0; MAX_DOF],
            smoothness,
            settings,
            found: Found::new(&self_collision),
            world: WorldCollision::new(&model, &self_collision.capsules, Isometry3::identity()),
            self_collision,
            camera,
            goals: Goals::default(),
            history: [history; 3],
            dt: settings.nominal_dt,
            memo_q: [f64::NAN; MAX_DOF],
            memo_value: 0.0,
            memo_grad: [0.0; MAX_DOF],
            memo: Memo::Empty,
            evaluations: 0,
            reach,
            memo_neglected: f64::INFINITY,
            geometry_epoch: 0,
            placed_valid: false,
            placed_at: [f64::NAN; MAX_DOF],
            sweep_reach,
            rows: Box::default(),
            rows_q: [f64::NAN; MAX_DOF],
            model,
        }
    }

    /// Places the robot's base at `base` in the world frame (identity by default); obstacles
    /// set afterwards are placed relative to it.
    pub fn set_base(&mut self, base: Isometry3<f64>) {
        self.world.base = base;
    }

    /// The obstacles and `min_distance` of the world-collision tasks, from now on.
    pub fn set_world(&mut self, world: &World) {
        self.world.set_world(world);
        self.memo = Memo::Empty;
        self.rows_q[0] = f64::NAN;
        self.geometry_epoch += 1;
    }

    /// A counter bumped whenever the collision geometry changes (the world or a limit): the
    /// distances measured at a configuration hold while it is unchanged.
    pub fn geometry_epoch(&self) -> u64 {
        self.geometry_epoch
    }

    /// The self-collision tasks (capsules, checked pairs, `min_distance`).
    pub fn self_collision(&self) -> &SelfCollision {
        &self.self_collision
    }

    /// The kinematics at `q`: redone only if they are elsewhere.
    fn kinematics_at(&mut self, q: &[f64]) {
        if &self.kin_q[..q.len()] != q {
            self.kin.update(&self.model, q);
            self.kin_q[..q.len()].copy_from_slice(q);
            self.placed_valid = false;
        }
    }

    /// Moves the kinematics (and so [`Self::kinematics`], the look-at angle, the distances) to
    /// `q` without evaluating the objective there: for an answer whose value the solver
    /// predicted.
    pub fn move_to(&mut self, q: &[f64]) {
        self.kinematics_at(q);
    }

    /// The distance limits at `q` ([`Clearance::measure`], with these floors).
    pub fn measure_clearance(
        &mut self,
        q: &[f64],
        clearance: &mut Clearance,
        floors: &[Below],
    ) -> Measure {
        self.kinematics_at(q);
        // The last evaluation's capsules, here or (a step's answer taken on the model's
        // prediction) near here: there, if its nearest pair is still nearest here by the
        // others' margin, that pair alone is measured.
        let placed = if self.placed_valid {
            Placed::Here(&self.found.placed, &self.found.distances)
        } else if self.placed_at[0].is_finite() {
            Placed::Near(self.near(q))
        } else {
            Placed::Nothing
        };
        // The last evaluation's nearest pair (at `q` or near it) is measured first.
        let first = Some(self.found.nearest.pair);
        clearance.measure(
            &self.kin,
            &self.self_collision,
            &self.world,
            floors,
            placed,
            first,
        )
    }

    /// What the last evaluation of the self-collision task found nearest, and how far a
    /// capsule point can be from where it was there at `q`.
    fn near(&self, q: &[f64]) -> Near {
        Near {
            nearest: self.found.nearest,
            sweep: sweep(&self.sweep_reach, &self.placed_at[..q.len()], q),
        }
    }

    /// The distance limits' rows at `q` ([`Clearance::rows`]) for moves of up to `reach`.
    pub fn clearance_rows(&mut self, q: &[f64], clearance: &mut Clearance, reach: f64) {
        self.kinematics_at(q);
        clearance.rows(
            &self.kin,
            &self.model,
            &self.self_collision,
            &self.world,
            reach,
        );
    }

    /// How far a capsule point moves from the last measured configuration to `q`
    /// ([`Clearance::moved_since_measure`]).
    pub fn clearance_moved(&mut self, q: &[f64], clearance: &Clearance) -> f64 {
        self.kinematics_at(q);
        clearance.moved_since_measure(&self.kin, &self.self_collision)
    }

    /// The world-collision tasks (the robot's moving capsules and the placed obstacles).
    pub fn world(&self) -> &WorldCollision {
        &self.world
    }

    /// The closest robot capsule and obstacle at `q`; `None` without obstacles. The kinematics
    /// are redone only if the last evaluation was elsewhere (after a step they are at its answer:
    /// the memo's `q` is the last evaluated one, and every other evaluation clears the memo).
    pub fn closest_obstacle(&mut self, q: &[f64]) -> Option<Closest> {
        if self.world.obstacles.is_empty() {
            return None;
        }
        self.kinematics_at(q);
        self.world.closest(&self.kin)
    }

    /// The robot model.
    pub fn model(&self) -> &RobotModel {
        &self.model
    }

    /// The smoothness tasks, with the velocity and acceleration limits in force.
    pub fn smoothness(&self) -> &Smoothness {
        &self.smoothness
    }

    /// Whether the robot has a camera for the look-at task.
    pub fn has_camera(&self) -> bool {
        self.camera.is_some()
    }

    /// The task settings in force.
    pub fn settings(&self) -> &TaskSettings {
        &self.settings
    }

    /// Replaces the task settings (weights, losses, time scale). Validate before calling.
    pub fn set_settings(&mut self, settings: TaskSettings) {
        self.settings = settings;
        self.smoothness.set_velocity_scale(settings.velocity_scale);
        self.smoothness.set_time_step(self.dt);
        self.memo = Memo::Empty;
        self.rows_q[0] = f64::NAN;
    }

    /// Sets this tick's goals, the previous three solutions (most recent first) and `dt`.
    pub fn set_tick(&mut self, goals: &Goals, history: &[[f64; MAX_DOF]; 3], dt: f64) {
        self.goals = *goals;
        self.history = *history;
        self.dt = dt;
        self.smoothness.set_time_step(dt);
        self.memo = Memo::Empty;
        self.rows_q[0] = f64::NAN;
    }

    /// The last tick's goals.
    pub fn goals(&self) -> &Goals {
        &self.goals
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
                self.remember(q, value);
                value
            }
        }
    }

    /// `F(q)` alone: the kinematics and each task's value, without the Jacobians, the
    /// manipulability gradient or the losses' derivatives (a Newton solver's final check).
    pub fn value(&mut self, q: &[f64]) -> f64 {
        let n = self.model.dof();
        if self.memo != Memo::Empty && q == &self.memo_q[..n] {
            return self.memo_value;
        }
        let value = self.evaluate(q, false, None, None);
        self.memo_q[..n].copy_from_slice(q);
        self.memo_value = value;
        self.memo = Memo::Value;
        value
    }

    /// `F(q)`, `∇F(q)` into `grad`, and the Gauss–Newton model of the Hessian into `hess`:
    /// `Σ w max(f''(χ), 0) ∇χ ∇χᵀ` — exact for the curvature of each loss, without the
    /// second derivatives of the task functions (small near the optimum, where the pose tasks'
    /// slopes vanish), and positive semi-definite.
    pub fn eval_with_hessian(&mut self, q: &[f64], grad: &mut [f64], hess: &mut Hessian) -> f64 {
        let n = self.model.dof();
        let value = self.evaluate(q, true, Some(hess), None);
        grad.copy_from_slice(&self.memo_grad[..n]);
        self.remember(q, value);
        value
    }

    /// A bound on the error of the Gauss–Newton model of the last evaluation, at `q`, over a
    /// step of 1-norm `step_l1` (to second order in it): `½ Σ |w f'| κ ‖d‖₁²` over the tasks
    /// whose functions curve (see [`Terms::add_neglected`]). `None` unless the last evaluation
    /// was at `q`, with its derivatives.
    pub fn model_error_bound(&self, q: &[f64], step_l1: f64) -> Option<f64> {
        (self.memo == Memo::ValueAndGradient && q == &self.memo_q[..q.len()])
            .then_some(0.5 * self.memo_neglected * step_l1 * step_l1)
    }

    /// The modelled tasks of the last evaluation with a Hessian model along their linearised
    /// functions, less their Gauss–Newton terms, at a step `d` from `q`
    /// ([`ModelRows::correction`]; with `derivatives`, its gradient and Hessian-model change
    /// added to them). `None` unless that evaluation was at `q` and recorded every row.
    pub fn linearised(
        &self,
        q: &[f64],
        d: &[f64; MAX_DOF],
        derivatives: Option<(&mut [f64; MAX_DOF], &mut Hessian)>,
    ) -> Option<f64> {
        let n = q.len();
        (q == &self.rows_q[..n] && self.rows.is_complete())
            .then(|| self.rows.correction(n, d, &self.settings, derivatives))
    }

    /// Per-task-kind losses at `q`.
    pub fn breakdown(&mut self, q: &[f64]) -> TaskLosses {
        let mut losses = TaskLosses::default();
        self.evaluate(q, false, None, Some(&mut losses));
        losses
    }

    fn remember(&mut self, q: &[f64], value: f64) {
        self.memo_q[..q.len()].copy_from_slice(q);
        self.memo_value = value;
        self.memo = Memo::ValueAndGradient;
    }

    /// One evaluation: the kinematics at `q`, then each task's terms. The gradient, when asked
    /// for (a Hessian implies it), goes to `self.memo_grad`.
    fn evaluate(
        &mut self,
        q: &[f64],
        with_grad: bool,
        hess: Option<&mut Hessian>,
        parts: Option<&mut TaskLosses>,
    ) -> f64 {
        self.evaluations += 1;
        self.kinematics_at(q);
        self.placed_valid = self.settings.weights[TaskKind::SelfCollision] != 0.0
            && !self.self_collision.pairs.is_empty();
        if self.placed_valid {
            self.placed_at[..q.len()].copy_from_slice(q);
        }
        // Disjoint borrows of the fields: the model is read through its `Arc`, never cloned.
        let Self {
            model,
            kin,
            jacobian,
            scratch,
            settings,
            self_collision,
            found,
            world,
            camera,
            smoothness,
            goals,
            history,
            memo_grad,
            memo_neglected,
            reach,
            rows,
            rows_q,
            ..
        } = self;
        let model: &RobotModel = model;
        let n = model.dof();
        let with_hess = hess.is_some();
        let with_grad = with_grad || with_hess;
        let mut terms =
            Terms::new(n, with_grad.then_some(&mut memo_grad[..n]), hess, parts).with_reach(*reach);
        if with_hess {
            rows_q[..n].copy_from_slice(q);
            terms = terms.with_rows(rows);
        }

        for (c, chain) in model.chains.iter().enumerate().take(MAX_CHAINS) {
            let pose_goal = goals.poses[c].as_ref();
            let manip = manipulability::applies(chain, settings);
            if pose_goal.is_none() && !manip {
                continue;
            }
            if manip || with_grad {
                kin.jacobian(model, chain.ee_link, jacobian);
            }
            if let Some(goal) = pose_goal {
                let ee = kin.pose(chain.ee_link);
                pose::add_terms(&mut terms, ee, jacobian, chain, goal, settings);
            }
            if manip {
                manipulability::add_terms(&mut terms, kin, chain, jacobian, settings, scratch);
            }
        }
        smoothness.add_terms(&mut terms, q, history, settings);
        joint_range::add_terms(&mut terms, q, &goals.joints, settings);
        self_collision.add_terms(&mut terms, kin, model, settings, found);
        world.add_terms(&mut terms, kin, model, settings);
        if let (Some(camera), Some(target)) = (camera.as_ref(), goals.look_at.as_ref()) {
            look_at::add_terms(&mut terms, kin, model, camera, target, settings, scratch);
        }
        *memo_neglected = if with_grad {
            terms.neglected()
        } else {
            f64::INFINITY
        };
        terms.total()
    }

    /// The distance of every checked capsule pair at `q` (for tests and telemetry).
    pub fn pair_distances(&mut self, q: &[f64], out: &mut Vec<f64>) {
        self.kinematics_at(q);
        self.self_collision.pair_distances(&self.kin, out);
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
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::Robot;

    /// SplitMix64, for reproducible configurations.
    struct Rng(u64);

    impl Rng {
        fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
            self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^= z >> 31;
            lo + (hi - lo) * ((z >> 11) as f64 / (1u64 << 53) as f64)
        }
    }

    /// A configuration `scale` away from `x` (each joint uniformly within it), in the limits.
    fn near(rng: &mut Rng, model: &RobotModel, x: &[f64], scale: f64) -> Vec<f64> {
        x.iter()
            .zip(&model.vars)
            .map(|(&x, v)| (x + rng.uniform(-scale, scale)).clamp(v.lower, v.upper))
            .collect()
    }

    /// A configuration within the joint limits (and ±3 rad).
    fn configuration(rng: &mut Rng, model: &RobotModel) -> Vec<f64> {
        model
            .vars
            .iter()
            .map(|v| rng.uniform(v.lower.max(-3.0), v.upper.min(3.0)))
            .collect()
    }

    /// Every shipped robot at random configurations, its limit as shipped and raised until
    /// pairs are below it (and so floors broken), with moves from a tick's to a jump's: the
    /// measure near the last evaluation (the nearest pair alone, where it can be) is the full
    /// measure's to the bit, and the nearest pair alone is measured in most short moves.
    #[test]
    fn a_measure_near_the_last_evaluation_is_the_full_measure() {
        let mut rng = Rng(7);
        for name in ["ur5", "sawyer", "panda"] {
            let shipped = Robot::builtin(name).expect("shipped robot");
            let model = shipped.model.clone();
            let mut kin = KinematicState::new(&model);
            for min_distance in [shipped.self_collision.min_distance, 0.08] {
                let mut robot = shipped.clone();
                robot.self_collision.min_distance = min_distance;
                let mut objective = robot.objective();
                let (mut full, mut measured) = (
                    Clearance::new(objective.self_collision(), objective.world()),
                    Clearance::new(objective.self_collision(), objective.world()),
                );
                let (mut short_moves, mut alone, mut broken) = (0, 0, 0);
                for case in 0..400 {
                    let x = configuration(&mut rng, &model);
                    let scale = [1e-5, 1e-3, 1e-2, 0.3][case % 4];
                    let q = near(&mut rng, &model, &x, scale);
                    // The floors: the pairs below the limit at x.
                    kin.update(&model, &x);
                    full.measure(
                        &kin,
                        &robot.self_collision,
                        objective.world(),
                        &[],
                        Placed::Nothing,
                        None,
                    );
                    let floors = full.below().to_vec();
                    objective.value(&x);
                    kin.update(&model, &q);
                    let want = full.measure(
                        &kin,
                        &robot.self_collision,
                        objective.world(),
                        &floors,
                        Placed::Nothing,
                        None,
                    );
                    let got = objective.measure_clearance(&q, &mut measured, &floors);
                    assert_eq!(got, want, "{name} at {q:?}");
                    // The same pairs below (in the order each measured them).
                    let sorted = |c: &Clearance| {
                        let mut below = c.below().to_vec();
                        below.sort_by(|a, b| a.distance.total_cmp(&b.distance));
                        below
                    };
                    assert_eq!(sorted(&measured), sorted(&full), "{name} at {q:?}");
                    broken += usize::from(!want.holds);
                    if scale <= 1e-3 {
                        short_moves += 1;
                        objective.value(&x);
                        let near = objective.near(&q);
                        let mut scratch =
                            Clearance::new(objective.self_collision(), objective.world());
                        let self_collision = objective.self_collision.clone();
                        alone += usize::from(
                            scratch
                                .measure_nearest(
                                    &kin,
                                    &self_collision,
                                    &objective.world,
                                    &floors,
                                    &near,
                                )
                                .is_some(),
                        );
                    }
                }
                assert!(
                    2 * alone > short_moves,
                    "{name}, limit {min_distance}: the nearest pair alone in {alone} of {short_moves} short moves"
                );
                if min_distance == 0.08 {
                    assert!(broken > 0, "{name}: no floor broken");
                }
            }
        }
    }

    /// The sweep bounds how far every capsule end moves, and is not vacuous: the largest share
    /// of it a move uses is above a tenth.
    #[test]
    fn the_sweep_bounds_every_capsule_points_move() {
        let mut rng = Rng(11);
        for name in ["ur5", "sawyer", "panda"] {
            let robot = Robot::builtin(name).expect("shipped robot");
            let model = robot.model.clone();
            let reach = sweep_reach(&model, &robot.self_collision);
            assert!(reach[..model.dof()]
                .iter()
                .all(|r| r.is_finite() && *r > 0.0));
            let (mut kx, mut kq) = (KinematicState::new(&model), KinematicState::new(&model));
            let mut largest_share = 0.0_f64;
            for case in 0..2000 {
                let x = configuration(&mut rng, &model);
                let q = near(&mut rng, &model, &x, [1e-4, 1e-2, 0.5][case % 3]);
                kx.update(&model, &x);
                kq.update(&model, &q);
                let bound = sweep(&reach, &x, &q);
                for capsule in &robot.self_collision.capsules {
                    let (a, b) = (capsule.place(&kx), capsule.place(&kq));
                    let moved = (a.start - b.start).norm().max((a.end - b.end).norm());
                    assert!(
                        moved <= bound * (1.0 + 1e-12) + 1e-15,
                        "{name}: {moved} > {bound}"
                    );
                    largest_share = largest_share.max(moved / bound);
                }
            }
            assert!(
                largest_share > 0.1,
                "{name}: at most {largest_share} of the sweep used"
            );
        }
    }
}
