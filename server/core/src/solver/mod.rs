//! The motion generator: one box-constrained solve per control tick (§III-B), joint limits as
//! box bounds, warm-started from the last solutions, with the last three solutions kept for the
//! smoothness tasks.
//!
//! Two solvers: projected Gauss–Newton ([`SolverMethod::Newton`], the default) on the losses'
//! curvature model of the Hessian, and PANOC from optimization_engine
//! ([`SolverMethod::Panoc`]), the paper prototype's solver. docs/design.md says why the
//! default changed (measured: PANOC stops far from the optimum on the Swamp's flat floor).
//!
//! It never returns NaN or a configuration outside the joint limits: a solve that fails
//! numerically keeps the previous solution and says so in its status; rejected goals leave the
//! state untouched. Nor one that breaks a distance limit ([`DistanceLimits`]): the answer keeps
//! every checked capsule pair and every capsule–obstacle pair at least their `min_distance`
//! apart, and a pair already closer never closer (`keep_clear`, on [`crate::clearance`] and
//! [`crate::least_distance`]).
//!
//! This file holds the generator, its tick (the motion box, the solve, the answer) and its
//! settings; `newton` the projected Gauss–Newton solve, `linearised` its model with the losses
//! exact along the linearised task functions, `distances` the distance limits of an answer,
//! `panoc` the PANOC solve.

use std::time::{Duration, Instant};

use optimization_engine::core::panoc::PANOCCache;
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::bounds::{MotionBox, MotionState};
use crate::clearance::{Below, Clearance};
use crate::goals::{GoalError, Goals, MAX_CHAINS};
use crate::least_distance::LeastDistance;
use crate::losses::Goal;
use crate::model::MAX_DOF;
use crate::objective::Objective;
use crate::settings::{SettingsError, SolverMethod, SolverSettings, TaskLosses, TaskSettings};
use crate::tasks::pose::{position_error, rotation_error};
use crate::tasks::Hessian;

mod distances;
mod linearised;
mod newton;
mod panoc;

use distances::Distances;
use newton::NewtonScratch;

/// Why a solve stopped without an answer: the tick keeps the previous solution and reports
/// [`Status::NumericalFailure`].
#[derive(Clone, Copy, Debug, Error, PartialEq, Eq)]
pub enum SolveError {
    /// The objective, its gradient or a Newton step was not finite.
    #[error("a non-finite value in the objective, its gradient or the Newton step")]
    NonFinite,
    /// PANOC returned an error (a non-finite cost or gradient).
    #[error("PANOC failed")]
    Panoc,
}

/// How a tick's solve ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// The solver's tolerance was met.
    Converged,
    /// The iteration cap was hit; the best iterate is returned.
    IterationCap,
    /// The time budget was hit; the best iterate found in time is returned.
    TimeBudget,
    /// The input was rejected; the previous solution is returned and the state is unchanged.
    Rejected,
    /// The solve produced a non-finite value; the previous solution is returned.
    NumericalFailure,
}

impl Status {
    /// A short name, as written in CSV output.
    pub fn as_str(&self) -> &'static str {
        match self {
            Self::Converged => "converged",
            Self::IterationCap => "iteration_cap",
            Self::TimeBudget => "budget",
            Self::Rejected => "rejected",
            Self::NumericalFailure => "numerical_failure",
        }
    }
}

/// The result of one tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Answer {
    /// Joint targets; the first `dof` are meaningful.
    pub q: [f64; MAX_DOF],
    /// Number of joints.
    pub dof: usize,
    /// How the solve ended.
    pub status: Status,
    /// PANOC iterations.
    pub iterations: usize,
    /// Objective evaluations (each one FK pass) this tick.
    pub evaluations: u64,
    /// The objective's value at `q`: evaluated there, or, when the Newton solve's last step
    /// (at most `final_step`) was taken on its model's prediction, that prediction (within
    /// 5e-8 of the value on the example circles, whose losses are near −100).
    pub loss: f64,
    /// Wall time of the whole tick (validation, solve, checks).
    pub solve_time: Duration,
    /// Per chain: position (m) and rotation (rad) error in the goal frame at `q`.
    pub pose_errors: [[f64; 6]; MAX_CHAINS],
    /// Per chain: bit `i` set when DoF `i`'s goal holds (within 1e-9 for ranges; 1 mm / 10 mrad
    /// for exact goals).
    pub goals_held: [u8; MAX_CHAINS],
    /// The look-at angle at `q` (rad), when a camera and a target are set.
    pub look_at_angle: Option<f64>,
    /// The smallest distance from a robot capsule to an obstacle at `q` (m), when the world has
    /// obstacles.
    pub world_distance: Option<f64>,
    /// The smallest distance of a checked self-collision pair at `q` (m), when the robot has
    /// checked pairs.
    pub self_distance: Option<f64>,
    /// Whether a distance is below its `min_distance` (the world's, or the self-collision one):
    /// the last answer was already too close, and this one moves the pair apart.
    pub too_close: bool,
    /// Whether the distance limits changed this answer (the solver's answer would have brought
    /// a pair below its limit, or closer while too close).
    pub distance_limited: bool,
    /// Bit `j` set when joint `j` is held at a velocity or acceleration bound this tick.
    pub limited: u32,
    /// Whether the time step was longer than `max_dt`: the stream paused, and this tick
    /// restarted at rest over the nominal time step.
    pub paused: bool,
    /// Which check of the clock (1 for the first of the tick) found the Newton solve's
    /// deadline passed; 0 when it was not cut short, or by PANOC (whose clock is its own). With
    /// it, [`MotionGenerator::replay_step`] repeats a budget-cut tick exactly.
    pub deadline_check: u32,
}

/// When a tick's Newton solve stops for time.
#[derive(Clone, Copy, Debug)]
struct Deadline {
    /// The wall-clock deadline (live ticks with a budget).
    at: Option<Instant>,
    /// Replaying: the check at which the recorded tick stopped (`None`: it did not).
    replay: Option<Option<u32>>,
    /// Checks so far this tick.
    checks: u32,
}

impl Deadline {
    const NONE: Self = Self {
        at: None,
        replay: None,
        checks: 0,
    };

    /// Whether the deadline has passed, counting the check.
    fn passed(&mut self) -> bool {
        self.checks += 1;
        match self.replay {
            Some(cut) => cut == Some(self.checks),
            None => self.at.is_some_and(|d| Instant::now() >= d),
        }
    }
}

impl Answer {
    /// The joint targets as a slice.
    pub fn joints(&self) -> &[f64] {
        &self.q[..self.dof]
    }
}

/// How an answer that would break a distance limit is corrected (see docs/motion-bounds.md).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DistanceLimits {
    /// The point nearest the solver's answer, in the metric of the objective's curvature model
    /// (Gauss–Newton Hessian plus a small joint-space term), among those of the motion box whose
    /// linearised distances keep every limit; then the exact check, and a search along the path
    /// back to staying put if the linearisation was off.
    #[default]
    Qp,
    /// As [`DistanceLimits::Qp`], with the plain joint-space metric.
    QpJointSpace,
    /// No QP: the furthest point along the path from staying put to the solver's answer that
    /// keeps the limits (exact distances, bisection).
    Path,
    /// No hard limit: the distances are only the soft ranged tasks (the behaviour before the
    /// limits; for comparisons).
    Off,
}

/// A stateful RangedIK motion generator for one robot.
pub struct MotionGenerator {
    objective: Objective,
    cache: PANOCCache,
    /// Number of joints.
    dof: usize,
    /// This tick's box: the joint limits, the hard velocity and acceleration bounds, and the
    /// braking caps towards the target.
    motion: MotionBox,
    /// The joint limits as a box.
    joint_box: MotionBox,
    /// The last tick's target (the optimum in the joint limits).
    target: [f64; MAX_DOF],
    /// Whether the last answer fell short of its target (held by the motion bounds).
    transit: bool,
    /// The time step between `history[1]` and `history[0]` (s).
    previous_dt: f64,
    /// The time step between `history[2]` and `history[1]` (s).
    earlier_dt: f64,
    /// How many of the last answers in a row reached their target, unheld by any bound: from
    /// three on, the last three solutions are a free motion to extrapolate.
    free_answers: u8,
    /// Previous solutions, most recent first; `history[0]` is the current configuration.
    history: [[f64; MAX_DOF]; 3],
    settings: SolverSettings,
    chains: usize,
    has_camera: bool,
    /// The Newton solver's matrices (2 KB each), kept here so a tick does not zero them.
    newton: Box<NewtonScratch>,
    /// This tick's deadline.
    deadline: Deadline,
    /// The objective's value at the Newton solve's answer as its model predicted it, when the
    /// last step was taken without evaluating its end (see [`MotionGenerator::solve_newton`]).
    predicted_loss: Option<f64>,
    /// How the distance limits are kept.
    distance_limits: DistanceLimits,
    /// The distance limits' scratch.
    clearance: Clearance,
    /// The QP of the distance limits.
    qp: Box<LeastDistance>,
    /// The pairs below their limit at `history[0]`, with their distances there: their floors.
    floors: Vec<Below>,
    /// The geometry epoch `floors` were measured in (`None`: to be measured).
    floors_epoch: Option<u64>,
}

/// What a tick's phases share: its clock, its time step and how it began.
struct Tick {
    /// When the tick began.
    start: Instant,
    /// The objective's evaluations before the tick.
    evaluations_before: u64,
    /// The time step solved for (the nominal one after a pause).
    dt: f64,
    /// Whether the tick restarted at rest after a pause.
    paused: bool,
    /// Whether the distance limits apply.
    limits: bool,
}

/// How often a budget-cut answer worse than staying put is halved towards staying.
const STAY_HALVINGS: usize = 3;

/// Tolerance for "an exact goal holds" in the answer's `goals_held`, position (m).
pub const EXACT_POSITION_HOLDS: f64 = 1e-3;
/// Tolerance for "an exact goal holds" in the answer's `goals_held`, rotation (rad).
pub const EXACT_ROTATION_HOLDS: f64 = 1e-2;

impl MotionGenerator {
    /// A motion generator for `objective`'s robot, at rest at `q0` (checked against the
    /// limits). Allocates its solver cache here, once.
    pub fn new(
        objective: Objective,
        q0: &[f64],
        settings: SolverSettings,
    ) -> Result<Self, GoalError> {
        let model = objective.model();
        model.check_configuration(q0)?;
        let n = model.dof();
        let mut q = [0.0; MAX_DOF];
        q[..n].copy_from_slice(q0);
        let clearance = Clearance::new(objective.self_collision(), objective.world());
        Ok(Self {
            distance_limits: DistanceLimits::default(),
            qp: LeastDistance::new(n),
            floors: Vec::with_capacity(Clearance::most_pairs(
                objective.self_collision(),
                objective.world(),
            )),
            floors_epoch: None,
            clearance,
            cache: PANOCCache::new(n, settings.tolerance, settings.lbfgs_memory),
            dof: n,
            motion: MotionBox::joint_limits(&model.lower_limits(), &model.upper_limits()),
            joint_box: MotionBox::joint_limits(&model.lower_limits(), &model.upper_limits()),
            target: q,
            transit: false,
            previous_dt: objective.settings().nominal_dt,
            earlier_dt: objective.settings().nominal_dt,
            free_answers: 0,
            history: [q; 3],
            settings,
            chains: model.chains.len(),
            has_camera: objective.has_camera(),
            objective,
            newton: Box::new(NewtonScratch {
                hess: Hessian::zeros(),
                trial_hess: Hessian::zeros(),
                factor: newton::Factor::new(),
            }),
            deadline: Deadline::NONE,
            predicted_loss: None,
        })
    }

    /// The number of joints.
    pub fn dof(&self) -> usize {
        self.dof
    }

    /// How the distance limits are kept.
    pub fn distance_limits(&self) -> DistanceLimits {
        self.distance_limits
    }

    /// Chooses how the distance limits are kept (from the next tick on).
    pub fn set_distance_limits(&mut self, limits: DistanceLimits) {
        self.distance_limits = limits;
        self.floors_epoch = None;
    }

    /// The current configuration (the last solution).
    pub fn q(&self) -> &[f64] {
        &self.history[0][..self.dof()]
    }

    /// Solver settings in force.
    pub fn settings(&self) -> &SolverSettings {
        &self.settings
    }

    /// Replaces the solver settings (validated first; on error nothing changes).
    pub fn set_settings(&mut self, settings: SolverSettings) -> Result<(), SettingsError> {
        settings.validate()?;
        if settings.lbfgs_memory != self.settings.lbfgs_memory {
            self.cache = PANOCCache::new(self.dof(), settings.tolerance, settings.lbfgs_memory);
        }
        self.settings = settings;
        Ok(())
    }

    /// The velocity bounds `v̄` (the URDF's times `velocity_scale`) and acceleration bounds `ā`
    /// (∞ where unknown) in force.
    pub fn motion_limits(&self) -> (&[f64], &[f64]) {
        let s = self.objective.smoothness();
        (s.velocity_limits(), s.acceleration_limits())
    }

    /// The task settings in force.
    pub fn task_settings(&self) -> &TaskSettings {
        self.objective.settings()
    }

    /// Replaces the task settings (validated first; on error nothing changes).
    pub fn set_tasks(&mut self, tasks: TaskSettings) -> Result<(), SettingsError> {
        tasks.validate()?;
        self.objective.set_settings(tasks);
        Ok(())
    }

    /// Restarts at `q0`: the history is `q0` three times (the robot at rest). Refused
    /// ([`GoalError::TooClose`]) when a checked pair is closer than its limit there; see
    /// [`MotionGenerator::reset_too_close`].
    pub fn reset(&mut self, q0: &[f64]) -> Result<(), GoalError> {
        self.objective.model().check_configuration(q0)?;
        if self.distance_limits != DistanceLimits::Off {
            let m = self.measure_at(q0, &[]);
            if !m.holds {
                return Err(GoalError::TooClose {
                    own: m.own,
                    world: m.world,
                });
            }
        }
        self.reset_too_close(q0)
    }

    /// Restarts at `q0` even where a pair is closer than its limit: the answers from there move
    /// such pairs apart and never closer (flagged `too_close` until they are clear).
    pub fn reset_too_close(&mut self, q0: &[f64]) -> Result<(), GoalError> {
        self.objective.model().check_configuration(q0)?;
        self.floors_epoch = None;
        let mut q = [0.0; MAX_DOF];
        q[..q0.len()].copy_from_slice(q0);
        self.history = [q; 3];
        self.target = q;
        self.transit = false;
        self.previous_dt = self.objective.settings().nominal_dt;
        self.earlier_dt = self.previous_dt;
        self.free_answers = 0;
        Ok(())
    }

    /// One tick: solve for the goals with time step `dt` (s) since the last tick.
    ///
    /// Bad goals are an error and change nothing.
    // Never inlined: tools/instructions.sh counts the instructions executed inside it.
    #[inline(never)]
    pub fn step(&mut self, goals: &Goals, dt: f64) -> Result<Answer, GoalError> {
        self.step_until(goals, dt, None)
    }

    /// [`Self::step`] as a recorded tick ran: with no clock, cut short at the deadline check
    /// `deadline_check` (its answer's [`Answer::deadline_check`]; 0 for a tick that was not cut
    /// short), so that the answer is the recorded one bit for bit. A PANOC tick cut by its own
    /// clock cannot be repeated this way.
    pub fn replay_step(
        &mut self,
        goals: &Goals,
        dt: f64,
        deadline_check: u32,
    ) -> Result<Answer, GoalError> {
        self.step_until(
            goals,
            dt,
            Some((deadline_check != 0).then_some(deadline_check)),
        )
    }

    /// A tick, live or replayed (`replay`: see [`Deadline::replay`]), in its phases.
    // Its phases are inlined: out of line the four cost 101 instructions a tick more (+0.26 %,
    // UR5; the distance limits' alone 35), and callgrind counts their dear parts in functions
    // of their own (the motion box, the evaluations, `Clearance::measure`, the report).
    fn step_until(
        &mut self,
        goals: &Goals,
        dt: f64,
        replay: Option<Option<u32>>,
    ) -> Result<Answer, GoalError> {
        let tick = self.begin_tick(goals, dt, replay)?;
        let (status, iterations, target) = self.solve_target(tick.dt, tick.start);
        let (mut u, stay) = self.approach(&target, tick.dt);
        if status == Status::NumericalFailure {
            u = stay;
        }
        let mut loss = self.answer_loss(status, &mut u, &stay, &target);
        let distances = if tick.limits {
            self.hold_distance_limits(&mut u, &stay, &mut loss)
        } else {
            Distances::default()
        };
        Ok(self.finish_tick(&tick, &u, (status, iterations), loss, distances))
    }

    /// A tick's preparation: clock, goals, a restart after a pause, floors, objective, motion box.
    #[inline]
    fn begin_tick(
        &mut self,
        goals: &Goals,
        dt: f64,
        replay: Option<Option<u32>>,
    ) -> Result<Tick, GoalError> {
        let start = Instant::now();
        self.deadline = Deadline {
            at: self.settings.budget().map(|b| start + b),
            replay,
            checks: 0,
        };
        let evaluations_before = self.objective.evaluations();
        self.predicted_loss = None;
        if !(dt.is_finite() && dt > 0.0) {
            return Err(GoalError::BadTimeStep(dt));
        }
        goals.validate(self.chains, self.dof(), self.has_camera)?;
        let n = self.dof();
        // A time step beyond `max_dt` is a paused stream: restart at rest at the last answer,
        // over the nominal time step, so the first step after a pause starts from zero velocity.
        let settings = self.objective.settings();
        let (dt, paused) = if dt > settings.pause_after() {
            (settings.nominal_dt, true)
        } else {
            (dt, false)
        };
        if paused {
            self.history = [self.history[0]; 3];
            self.target = self.history[0];
            self.transit = false;
            self.previous_dt = dt;
            self.earlier_dt = dt;
            self.free_answers = 0;
        }
        let limits = self.distance_limits != DistanceLimits::Off
            && Clearance::applies(self.objective.self_collision(), self.objective.world());
        if limits && self.floors_epoch != Some(self.objective.geometry_epoch()) {
            // The geometry changed since the last answer (a world update, a reset): the floors
            // of the pairs already too close are their distances at the last answer now.
            let q1 = self.history[0];
            self.measure_at(&q1[..n], &[]);
            self.keep_floors();
            self.floors_epoch = Some(self.objective.geometry_epoch());
        }
        // On the way to a target beyond the bounds, the target is solved as from rest at the
        // last target: its smoothness terms keep it where it was (on a redundant arm, along the
        // null space) instead of tying it to the robot's last step.
        if self.transit {
            self.objective.set_tick(goals, &[self.target; 3], dt);
        } else {
            self.objective.set_tick(goals, &self.history, dt);
        }
        let smoothness = self.objective.smoothness();
        self.motion = MotionBox::new(&MotionState {
            q1: &self.history[0][..n],
            q2: &self.history[1][..n],
            previous_dt: self.previous_dt,
            dt,
            lower: &self.joint_box.lower[..n],
            upper: &self.joint_box.upper[..n],
            velocity: smoothness.velocity_limits(),
            acceleration: smoothness.acceleration_limits(),
        });
        Ok(Tick {
            start,
            evaluations_before,
            dt,
            paused,
            limits,
        })
    }

    /// The answer `u`'s loss, `u` pulled back towards `stay` first if the tick was cut short.
    #[inline]
    fn answer_loss(
        &mut self,
        status: Status,
        u: &mut [f64; MAX_DOF],
        stay: &[f64; MAX_DOF],
        target: &[f64; MAX_DOF],
    ) -> f64 {
        let n = self.dof();
        // Cut short, the answer is the best trial found from the start point, or its way there;
        // if that is worse than staying where the robot is, it is pulled back towards staying,
        // and is the stay point itself if no halving of the move does better. Without this a
        // starved solver (one or two evaluations a tick) whose prediction crosses a steep Swamp
        // wall (a position box, n = 20) returns one improving trial from beyond it — still far
        // worse than staying put — and the velocity that step adds carries the next prediction
        // further out: the robot runs to its joint limits
        // (`a_starved_solver_slows_down_rather_than_drifting` in tests/motion.rs). The halvings
        // keep a starved robot moving when the joint-by-joint approach to a far target strays
        // across a narrow pose Groove (the full move worse than staying, a shorter one better).
        // Every point between the two is in the motion box, which is convex. Staying is
        // evaluated first so that the kinematics end at the answer.
        let mut loss;
        if status == Status::TimeBudget {
            let stay_loss = self.objective.value(&stay[..n]);
            let mut moved = *u;
            loss = self.objective.value(&moved[..n]);
            for _ in 0..STAY_HALVINGS {
                if loss <= stay_loss {
                    break;
                }
                for j in 0..n {
                    moved[j] = 0.5 * (moved[j] + stay[j]);
                }
                loss = self.objective.value(&moved[..n]);
            }
            *u = moved;
            if loss > stay_loss {
                *u = *stay;
                loss = self.objective.value(&u[..n]);
                debug_assert_eq!(loss, stay_loss);
            }
        } else if let Some(predicted) = self
            .predicted_loss
            .filter(|_| status == Status::Converged && u[..n] == target[..n])
        {
            // The solve's last step was taken on its model's prediction: the answer's
            // kinematics are made, not its value.
            self.objective.move_to(&u[..n]);
            loss = predicted;
        } else {
            loss = self.objective.value(&u[..n]);
        }
        loss
    }

    /// A tick's end: the history moved on to the answer `u`, and the answer's report.
    #[inline]
    fn finish_tick(
        &mut self,
        tick: &Tick,
        u: &[f64; MAX_DOF],
        (status, iterations): (Status, usize),
        loss: f64,
        mut distances: Distances,
    ) -> Answer {
        let n = self.dof();
        let dt = tick.dt;
        self.history = [*u, self.history[0], self.history[1]];
        self.earlier_dt = self.previous_dt;
        self.previous_dt = dt;
        let (pose_errors, goals_held) = self.pose_report();
        let look_at_angle = self.objective.current_look_at_angle();
        if !tick.limits {
            distances.world_distance = self.objective.closest_obstacle(&u[..n]).map(|c| c.distance);
            distances.too_close = distances
                .world_distance
                .is_some_and(|d| d < self.objective.world().min_distance);
        }
        let mut limited = self.motion.limited(&u[..n]);
        for (j, &x) in u[..n].iter().enumerate() {
            // Held by a distance limit to a point outside the box (braking harder than ā to
            // stay clear): that joint is held too.
            if x < self.motion.lower[j] || x > self.motion.upper[j] {
                limited |= 1 << j;
            }
        }
        let free = status == Status::Converged
            && !self.transit
            && limited == 0
            && !distances.distance_limited;
        self.free_answers = if free {
            (self.free_answers + 1).min(3)
        } else {
            0
        };
        Answer {
            q: *u,
            dof: n,
            status,
            iterations,
            evaluations: self.objective.evaluations() - tick.evaluations_before,
            loss,
            solve_time: tick.start.elapsed(),
            pose_errors,
            goals_held,
            look_at_angle,
            world_distance: distances.world_distance,
            self_distance: distances.self_distance,
            too_close: distances.too_close,
            distance_limited: distances.distance_limited,
            limited,
            paused: tick.paused,
            deadline_check: if status == Status::TimeBudget {
                self.deadline.checks
            } else {
                0
            },
        }
    }

    /// This tick's target: the objective's optimum in the joint limits, from the target's last
    /// position while the robot is on its way to it, else (Newton) from the constant-velocity
    /// prediction. A numerical failure leaves the target where the robot is.
    #[inline(never)]
    fn solve_target(&mut self, dt: f64, start: Instant) -> (Status, usize, [f64; MAX_DOF]) {
        let n = self.dof();
        let mut u = self.history[0];
        if self.transit {
            // From where the robot is, the solve may land on another optimum each tick, and
            // the robot would wander between them: the target's own basin is the start.
            u = self.target;
        } else if self.settings.method == SolverMethod::Newton {
            // On a smoothly moving goal a prediction is closer to this tick's optimum than q₁.
            // After three free answers (no bound held them, so the last three solutions are the
            // goal's own motion), the parabola through them at this tick's time: measured on the
            // 30 Hz example circle, its first Newton step is ~1e-5 rad against ~3e-4 from the
            // constant-velocity prediction, so one step usually finishes the solve. Otherwise
            // (starting, braking, held) that constant velocity: a robot accelerating at ā is not
            // extrapolated past where it can go.
            let [q1, q2, q3] = &self.history;
            let (p1, p2) = (self.previous_dt, self.earlier_dt);
            let parabola = self.free_answers >= 3;
            for (j, x) in u[..n].iter_mut().enumerate() {
                let v1 = (q1[j] - q2[j]) / p1;
                let mut predicted = q1[j] + v1 * dt;
                if parabola {
                    let v2 = (q2[j] - q3[j]) / p2;
                    predicted += (v1 - v2) / (p1 + p2) * dt * (dt + p1);
                }
                *x = self.joint_box.clamp(j, predicted);
            }
        }
        let (mut status, iterations) = self.solve(&mut u, start);
        if status == Status::NumericalFailure || !u[..n].iter().all(|v| v.is_finite()) {
            status = Status::NumericalFailure;
            u = self.history[0];
        }
        (status, iterations, u)
    }

    /// The answer towards `target` within this tick's box, and staying put as near as the box
    /// allows (braking at ā where the robot moves). The box gets each joint's approach to the
    /// target capped so it can brake there; a target outside it is clamped into it joint by
    /// joint, each joint heading for its target as a trapezoid profile would (re-solving the
    /// objective inside the box instead is greedy again, and overshot: joints pushed to their
    /// bounds to make up for others that were held).
    #[inline(never)]
    fn approach(&mut self, target: &[f64; MAX_DOF], dt: f64) -> ([f64; MAX_DOF], [f64; MAX_DOF]) {
        let n = self.dof();
        let (velocity, acceleration) = self.motion_limits();
        // The target's velocity, from the last tick's target (a jump counts at most v̄).
        let mut target_velocity = [0.0; MAX_DOF];
        for (j, v) in target_velocity[..n].iter_mut().enumerate() {
            let limit = velocity[j];
            *v = ((target[j] - self.target[j]) / dt).clamp(-limit, limit);
        }
        self.motion = self.motion.towards(
            &self.history[0][..n],
            &target[..n],
            &target_velocity[..n],
            dt,
            acceleration,
        );
        self.target = *target;
        self.transit = !self.motion.contains(&target[..n]);
        let (mut u, mut stay) = (*target, self.history[0]);
        for j in 0..n {
            u[j] = self.motion.clamp(j, u[j]);
            stay[j] = self.motion.clamp(j, stay[j]);
        }
        (u, stay)
    }

    /// One solve from `u`, in place, in the joint limits, with the tick's budget from `start`.
    fn solve(&mut self, u: &mut [f64; MAX_DOF], start: Instant) -> (Status, usize) {
        let n = self.dof();
        match self.settings.method {
            SolverMethod::Newton => {
                let before = *u;
                match self.solve_newton(&mut u[..n]) {
                    Ok(r) => r,
                    Err(_) => {
                        *u = before;
                        (Status::NumericalFailure, 0)
                    }
                }
            }
            SolverMethod::Panoc => self.solve_panoc(u, start),
        }
    }

    /// The answer for a rejected input: the current configuration, unchanged.
    pub fn rejected(&self) -> Answer {
        Answer {
            q: self.history[0],
            dof: self.dof(),
            status: Status::Rejected,
            iterations: 0,
            evaluations: 0,
            loss: f64::NAN,
            solve_time: Duration::ZERO,
            pose_errors: [[f64::NAN; 6]; MAX_CHAINS],
            goals_held: [0; MAX_CHAINS],
            look_at_angle: None,
            world_distance: None,
            self_distance: None,
            too_close: false,
            distance_limited: false,
            limited: 0,
            paused: false,
            deadline_check: 0,
        }
    }

    /// The obstacles and `min_distance` of the world-collision tasks, from the next tick on.
    pub fn set_world(&mut self, world: &crate::world::World) {
        self.objective.set_world(world);
    }

    /// The objective (its world, its kinematics).
    pub fn objective(&self) -> &Objective {
        &self.objective
    }

    /// Per-task-kind losses at the current configuration for the last tick's goals.
    pub fn task_losses(&mut self) -> TaskLosses {
        let q = self.history[0];
        self.objective.breakdown(&q[..self.dof()])
    }

    /// Pose errors in each goal frame at the final `q`, and which DoF goals hold. Reads the
    /// kinematic state of the last evaluation, which `step` makes the final `q`'s.
    #[inline(never)]
    fn pose_report(&self) -> ([[f64; 6]; MAX_CHAINS], [u8; MAX_CHAINS]) {
        let kin = self.objective.kinematics();
        let model = self.objective.model();
        let mut errors = [[f64::NAN; 6]; MAX_CHAINS];
        let mut held = [0u8; MAX_CHAINS];
        for (c, chain) in model.chains.iter().enumerate().take(MAX_CHAINS) {
            let Some(goal) = self.objective.goals().poses[c] else {
                continue;
            };
            let pose = kin.pose(chain.ee_link);
            let ep = position_error(pose, &goal.position, &goal.orientation);
            let er = rotation_error(&pose.rotation, &goal.orientation);
            for (i, g) in goal.dof_goals().iter().enumerate() {
                let e = if i < 3 { ep[i] } else { er[i - 3] };
                errors[c][i] = e;
                let tol = match g {
                    Goal::Specific(_) if i < 3 => EXACT_POSITION_HOLDS,
                    Goal::Specific(_) => EXACT_ROTATION_HOLDS,
                    _ => 1e-9,
                };
                if g.holds(e, tol) {
                    held[c] |= 1 << i;
                }
            }
        }
        (errors, held)
    }
}
