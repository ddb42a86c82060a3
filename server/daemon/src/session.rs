//! One session without IPC: its solver state, history, time steps and answer statistics.
//!
//! [`SessionWorker`] applies commands, answers goal updates and builds telemetry, and is tested
//! as it is; a pool worker ([`crate::pool`]) drives many of them from their iceoryx2 ports. The
//! hot path — receive a goal update, solve, answer — takes no lock and allocates nothing of
//! ours: commands from the control thread arrive on a channel read with `try_recv` between two
//! ticks, already validated.

use std::fmt::Display;
use std::sync::mpsc::SyncSender;
use std::time::{Duration, Instant};

use rangedik_client::protocol::{self as wire, ErrorCode, WaitStrategy, PROTOCOL_VERSION};
use rangedik_core::goals::GoalError;
use rangedik_core::robot::Robot;
use rangedik_core::settings::{SettingsError, SolverSettings, TaskSettings};
use rangedik_core::solver::{MotionGenerator, Status};
use thiserror::Error;

use crate::histogram::Histogram;
use crate::wire::{answer_to_wire, goals_from_wire, rejection, Rejection};

/// A change for a session, validated by the control thread. The worker applies it between two
/// ticks and then signals `applied`, so the control thread answers `Done` only once the next
/// goal update will be solved with it.
#[derive(Debug)]
pub enum Command {
    /// New task settings and solver settings and budget, applied together.
    Configure {
        /// Tasks.
        tasks: Box<TaskSettings>,
        /// Solver.
        solver: SolverSettings,
        /// Latency budget (µs).
        budget_us: f64,
        /// Signalled once applied.
        applied: SyncSender<()>,
    },
    /// Restart at rest at this (checked) configuration.
    Reset {
        /// The configuration.
        q0: Vec<f64>,
        /// Whether it may be closer than a distance limit.
        too_close: bool,
        /// Signalled once applied.
        applied: SyncSender<()>,
    },
    /// Use this collision world from the next tick on.
    World {
        /// The whole world (shared by every session).
        world: std::sync::Arc<rangedik_core::world::World>,
        /// Signalled once applied.
        applied: SyncSender<()>,
    },
    /// Stop the session.
    Close,
}

/// What a session worker needs.
pub struct SessionSpec {
    /// Session id.
    pub id: u64,
    /// Request-response service name.
    pub service: String,
    /// Telemetry service name.
    pub telemetry_service: String,
    /// The event service notified after each answer.
    pub answer_service: String,
    /// The robot.
    pub robot: Robot,
    /// Start configuration (checked).
    pub q0: Vec<f64>,
    /// Latency budget (µs).
    pub budget_us: f64,
    /// Answer without solving (IPC measurements).
    pub echo: bool,
    /// The collision world at the session's start.
    pub world: rangedik_core::world::World,
}

/// Why a session could not start, or could not apply a change the control thread validated.
#[derive(Debug, Error)]
pub enum SessionError {
    /// iceoryx2 refused a node, service or port.
    #[error("{what}: {message}")]
    Ipc {
        /// What was being created.
        what: &'static str,
        /// iceoryx2's message.
        message: String,
    },
    /// The start configuration does not fit the robot.
    #[error("start configuration: {0}")]
    Start(#[from] GoalError),
    /// Settings the solver refused.
    #[error(transparent)]
    Settings(#[from] SettingsError),
}

pub(crate) fn ipc(what: &'static str, e: impl Display) -> SessionError {
    SessionError::Ipc {
        what,
        message: e.to_string(),
    }
}

/// The solver's share of the latency budget; the rest covers the last iteration, the answer's
/// checks and the send.
pub const SOLVER_SHARE_OF_BUDGET: f64 = 0.7;

/// The solver settings for a budget.
pub fn solver_for_budget(solver: SolverSettings, budget_us: f64) -> SolverSettings {
    SolverSettings {
        time_budget_us: budget_us * SOLVER_SHARE_OF_BUDGET,
        ..solver
    }
}

/// What the worker does after a command.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Flow {
    /// Keep serving.
    Continue,
    /// Close the session.
    Close,
}

/// A session without its ports: the motion generator, the time step from the client's
/// timestamps, the budget, and the answer statistics its telemetry reports.
pub struct SessionWorker {
    id: u64,
    generator: MotionGenerator,
    echo: bool,
    budget: Duration,
    nominal_dt: f64,
    /// Timestamp of the last solved update (0: none since the start or a reset).
    last_timestamp: u64,
    histogram: Histogram,
    status_counts: [u64; 5],
    misses: u64,
    /// The last answer's [`rangedik_core::solver::Answer::deadline_check`].
    deadline_check: u32,
}

impl SessionWorker {
    /// The worker of `spec`'s session, at rest at its start configuration.
    pub fn new(spec: &SessionSpec) -> Result<Self, SessionError> {
        let mut generator = spec.robot.motion_generator();
        generator.set_settings(solver_for_budget(spec.robot.solver, spec.budget_us))?;
        generator.set_world(&spec.world);
        // A session may open too close (a world that came later, a large min_distance): its
        // answers move the pairs apart, flagged, as after a reset asked with too_close.
        generator.reset_too_close(&spec.q0)?;
        Ok(Self {
            id: spec.id,
            generator,
            echo: spec.echo,
            budget: Duration::from_secs_f64(spec.budget_us * 1e-6),
            nominal_dt: spec.robot.tasks.nominal_dt,
            last_timestamp: 0,
            histogram: Histogram::new(),
            status_counts: [0; 5],
            misses: 0,
            deadline_check: 0,
        })
    }

    /// Applies a command between two ticks and acknowledges it. A change the solver refuses
    /// (the control thread runs the same checks, so a bug) is an error and leaves that part as
    /// it was; the acknowledgement is sent all the same, so the control thread does not wait.
    pub fn apply(&mut self, command: Command) -> Result<Flow, SessionError> {
        match command {
            Command::Configure {
                tasks,
                solver,
                budget_us,
                applied,
            } => {
                let result = self.configure(*tasks, solver, budget_us);
                let _ = applied.send(());
                result.map(|()| Flow::Continue)
            }
            Command::Reset {
                q0,
                too_close,
                applied,
            } => {
                let result = if too_close {
                    self.generator.reset_too_close(&q0)
                } else {
                    self.generator.reset(&q0)
                };
                self.last_timestamp = 0;
                let _ = applied.send(());
                result.map(|()| Flow::Continue).map_err(SessionError::from)
            }
            Command::World { world, applied } => {
                self.generator.set_world(&world);
                let _ = applied.send(());
                Ok(Flow::Continue)
            }
            Command::Close => Ok(Flow::Close),
        }
    }

    fn configure(
        &mut self,
        tasks: TaskSettings,
        solver: SolverSettings,
        budget_us: f64,
    ) -> Result<(), SessionError> {
        let nominal_dt = tasks.nominal_dt;
        let tasks = self.generator.set_tasks(tasks);
        let solver = self
            .generator
            .set_settings(solver_for_budget(solver, budget_us));
        // What was refused stays as it was; the time step goes with the tasks, the budget with
        // the solver settings.
        if tasks.is_ok() {
            self.nominal_dt = nominal_dt;
        }
        if solver.is_ok() {
            self.budget = Duration::from_secs_f64(budget_us * 1e-6);
        }
        tasks.and(solver).map_err(SessionError::from)
    }

    /// The answer to one goal update received at `received`: rejected with a code, echoed, or
    /// solved; stamped with the time since `received` and whether that is over the budget.
    pub fn answer(&mut self, update: &wire::GoalUpdate, received: Instant) -> wire::Answer {
        self.answer_until(update, received, None)
    }

    /// [`Self::answer`] as a recorded tick ran: the solve cut short at the recorded deadline
    /// check, not by the clock (`MotionGenerator::replay_step`), so that the answer's solver
    /// fields are the recorded ones bit for bit (its time, deadline flag and CPU are today's).
    pub fn replay_answer(
        &mut self,
        update: &wire::GoalUpdate,
        deadline_check: u32,
    ) -> wire::Answer {
        self.answer_until(update, Instant::now(), Some(deadline_check))
    }

    /// The deadline check that cut the last answer's solve short (0: none).
    pub fn last_deadline_check(&self) -> u32 {
        self.deadline_check
    }

    fn answer_until(
        &mut self,
        update: &wire::GoalUpdate,
        received: Instant,
        replay: Option<u32>,
    ) -> wire::Answer {
        // The update is read in place in shared memory: the scalars used more than once are
        // read once, so a client rewriting its sent sample cannot make them disagree.
        let (sequence, timestamp) = (update.sequence, update.timestamp_ns);
        self.deadline_check = 0;
        let mut answer = match goals_from_wire(update, self.id, self.generator.dof()) {
            Ok(_) if self.echo => {
                let mut a = self.generator.rejected();
                a.status = Status::Converged;
                answer_to_wire(self.id, sequence, &a, None)
            }
            Ok(goals) => {
                let solved = self.time_step(timestamp).and_then(|dt| {
                    match replay {
                        None => self.generator.step(&goals, dt),
                        Some(check) => self.generator.replay_step(&goals, dt, check),
                    }
                    .map_err(|e| rejection(&e))
                });
                match solved {
                    Ok(a) => {
                        self.last_timestamp = timestamp;
                        self.deadline_check = a.deadline_check;
                        answer_to_wire(self.id, sequence, &a, None)
                    }
                    Err(r) => self.rejected(sequence, r),
                }
            }
            Err(r) => self.rejected(sequence, r),
        };
        let elapsed = received.elapsed();
        answer.solve_time_ns = elapsed.as_nanos() as u64;
        answer.deadline_missed = u8::from(elapsed > self.budget);
        answer
    }

    fn rejected(&self, sequence: u64, r: Rejection) -> wire::Answer {
        answer_to_wire(self.id, sequence, &self.generator.rejected(), Some(r))
    }

    /// The time step to this update: from the client's timestamps, or the nominal one for the
    /// first update (or a client that sends none); a timestamp that does not advance is refused.
    fn time_step(&self, timestamp: u64) -> Result<f64, Rejection> {
        if timestamp == 0 || self.last_timestamp == 0 {
            Ok(self.nominal_dt)
        } else if timestamp > self.last_timestamp {
            Ok((timestamp - self.last_timestamp) as f64 * 1e-9)
        } else {
            Err((ErrorCode::BadTimeStep, 0))
        }
    }

    /// Counts a sent answer in the statistics (after the send, off the answer's latency).
    pub fn record(&mut self, answer: &wire::Answer) {
        self.histogram.record(answer.solve_time_ns);
        self.misses += u64::from(answer.deadline_missed);
        if let Some(c) = self.status_counts.get_mut(answer.status as usize) {
            *c += 1;
        }
    }

    /// The session's telemetry: answer statistics and the per-task losses at the last answer.
    pub fn telemetry(&mut self) -> wire::Telemetry {
        let losses = self.generator.task_losses();
        wire::Telemetry {
            protocol_version: PROTOCOL_VERSION,
            record_drops: 0,
            session: self.id,
            answers: self.histogram.count,
            deadline_misses: self.misses,
            status_counts: self.status_counts,
            latency_p50_ns: self.histogram.percentile(0.5),
            latency_p99_ns: self.histogram.percentile(0.99),
            latency_max_ns: self.histogram.max_ns,
            task_losses: losses.0,
        }
    }

    /// Answers counted, and how many of them missed the budget.
    pub fn answers(&self) -> (u64, u64) {
        (self.histogram.count, self.misses)
    }

    /// The current joint configuration.
    pub fn joints(&self) -> &[f64] {
        self.generator.q()
    }
}

/// Hybrid waiting follows the clients' rhythm: a worker polls through the expected gap to the
/// next update of any of its sessions (twice the longest recent gap between two updates, at most
/// 10 ms, at least the configured spin window) and only then blocks, so steady streams are
/// served without an OS wake-up (on this project's VMs a wake-up from idle costs 20–200 µs) and
/// idle sessions cost no CPU. The longest gap, not the mean: sessions ticking together arrive in
/// bursts (four within 30 µs, then nothing for a millisecond), whose mean gap is a quarter of
/// the real one. It decays by 1/64 per update, so a slower rhythm is followed within a few
/// hundred updates. Between two polls a hybrid worker yields its core ([`crate::pool`]).
pub(crate) struct Pacing {
    spin: Duration,
    period: Duration,
    last_arrival: Option<Instant>,
    idle_since: Instant,
}

impl Pacing {
    pub(crate) fn new(spin_us: f64) -> Self {
        Self {
            spin: Duration::from_secs_f64(spin_us * 1e-6),
            period: Duration::ZERO,
            last_arrival: None,
            idle_since: Instant::now(),
        }
    }

    /// An update arrived at `now`.
    pub(crate) fn arrived(&mut self, now: Instant) {
        if let Some(last) = self.last_arrival {
            let gap = now - last;
            self.period = gap.max(self.period - self.period / 64);
        }
        self.last_arrival = Some(now);
    }

    /// An answer went out: the idle stretch starts.
    pub(crate) fn answered(&mut self) {
        self.idle_since = Instant::now();
    }

    /// Whether to block now rather than poll again; `checkpoint` is a poll on which the clock
    /// may be read (every [`crate::pool::POLLS_PER_CHECK`]).
    pub(crate) fn block(&self, wait: WaitStrategy, checkpoint: bool) -> bool {
        match wait {
            WaitStrategy::Spin => false,
            WaitStrategy::Hybrid => {
                let window = self
                    .spin
                    .max((self.period * 2).min(Duration::from_millis(10)));
                checkpoint && self.idle_since.elapsed() >= window
            }
            WaitStrategy::Block => true,
        }
    }
}

/// A session whose clients are all gone (closed without `close`, or killed: the daemon's
/// dead-node cleanup removes their ports) is closed after [`ORPHAN_AFTER`]; one whose client
/// never connected (killed between the open and its first connection) after twice that.
pub(crate) struct Presence {
    had_client: bool,
    clientless_since: Option<Instant>,
    last_check: Instant,
}

/// How long a session without clients stays open.
pub const ORPHAN_AFTER: Duration = Duration::from_secs(2);

impl Presence {
    pub(crate) fn new() -> Self {
        Self {
            had_client: false,
            clientless_since: None,
            last_check: Instant::now(),
        }
    }

    /// Whether the session is orphaned; `clients` is asked for every 250 ms.
    pub(crate) fn orphaned(&mut self, clients: impl FnOnce() -> usize) -> bool {
        if self.last_check.elapsed() < Duration::from_millis(250) {
            return false;
        }
        self.last_check = Instant::now();
        if clients() > 0 {
            self.had_client = true;
            self.clientless_since = None;
            return false;
        }
        let since = *self.clientless_since.get_or_insert_with(Instant::now);
        let limit = if self.had_client {
            ORPHAN_AFTER
        } else {
            ORPHAN_AFTER * 2
        };
        since.elapsed() >= limit
    }
}

#[cfg(test)]
mod tests {
    use std::sync::mpsc;

    use rangedik_core::settings::TaskKind;
    use wire::{ChainGoal, GoalUpdate};

    use super::*;

    const ID: u64 = 7;

    fn spec(echo: bool) -> SessionSpec {
        let robot = Robot::builtin_ur5();
        SessionSpec {
            id: ID,
            service: String::new(),
            telemetry_service: String::new(),
            q0: robot.q0.clone(),
            robot,
            answer_service: String::new(),
            budget_us: 1000.0,
            echo,
            world: Default::default(),
        }
    }

    /// A position goal 5 cm above the UR5's flange at `q0`, any orientation.
    fn update(sequence: u64, timestamp_ns: u64) -> GoalUpdate {
        let robot = Robot::builtin_ur5();
        let mut kin = rangedik_core::kinematics::KinematicState::new(&robot.model);
        kin.update(&robot.model, &robot.q0);
        let p = kin.pose(robot.model.chains[0].ee_link).translation.vector;
        let mut u = GoalUpdate::new(ID, 6);
        u.sequence = sequence;
        u.timestamp_ns = timestamp_ns;
        let inf = f64::INFINITY;
        u.chains[0] = ChainGoal::with_tolerances(
            [p.x, p.y, p.z + 0.05],
            [0.0, 0.0, 0.0, 1.0],
            [0.0, 0.0, 0.0, inf, inf, inf],
        );
        u
    }

    fn configure(worker: &mut SessionWorker, budget_us: f64, jerk: f64) -> Flow {
        let (applied, done) = mpsc::sync_channel(1);
        let mut tasks = Robot::builtin_ur5().tasks;
        tasks.weights[TaskKind::Jerk] = jerk;
        let flow = worker.apply(Command::Configure {
            tasks: Box::new(tasks),
            solver: SolverSettings::default(),
            budget_us,
            applied,
        });
        done.try_recv().expect("acknowledged");
        flow.unwrap()
    }

    #[test]
    fn solves_an_update_and_answers_its_sequence() {
        let mut worker = SessionWorker::new(&spec(false)).unwrap();
        let q0 = worker.joints().to_vec();
        let a = worker.answer(&update(3, 1), Instant::now());
        assert_eq!((a.session, a.sequence), (ID, 3));
        assert_eq!(a.error(), Some(ErrorCode::None));
        assert_ne!(a.status(), Some(wire::Status::Rejected));
        assert_ne!(worker.joints(), &q0[..], "a goal 5 cm away moves the robot");
        assert_eq!(a.joints(), worker.joints());
    }

    #[test]
    fn a_rejected_update_leaves_the_joints_and_says_why() {
        let mut worker = SessionWorker::new(&spec(false)).unwrap();
        let q0 = worker.joints().to_vec();
        let mut bad = update(1, 1);
        bad.chains[0].position[1] = f64::NAN;
        let a = worker.answer(&bad, Instant::now());
        assert_eq!(a.status(), Some(wire::Status::Rejected));
        assert_eq!(a.error(), Some(ErrorCode::NonFinitePose));
        assert_eq!(worker.joints(), &q0[..]);
        let mut other = update(2, 1);
        other.session = ID + 1;
        let a = worker.answer(&other, Instant::now());
        assert_eq!(a.error(), Some(ErrorCode::UnknownSession));
        assert_eq!(worker.joints(), &q0[..]);
    }

    #[test]
    fn a_timestamp_that_does_not_advance_is_refused_until_a_reset() {
        let mut worker = SessionWorker::new(&spec(false)).unwrap();
        assert_eq!(
            worker.answer(&update(1, 5_000_000), Instant::now()).error(),
            Some(ErrorCode::None)
        );
        let stale = worker.answer(&update(2, 5_000_000), Instant::now());
        assert_eq!(stale.error(), Some(ErrorCode::BadTimeStep));
        let (applied, done) = mpsc::sync_channel(1);
        let q0 = Robot::builtin_ur5().q0;
        let flow = worker.apply(Command::Reset {
            q0: q0.clone(),
            too_close: false,
            applied,
        });
        assert_eq!(flow.unwrap(), Flow::Continue);
        done.try_recv().expect("acknowledged");
        assert_eq!(worker.joints(), &q0[..]);
        // After a reset the next update is the first again: the nominal time step.
        let a = worker.answer(&update(3, 1_000_000), Instant::now());
        assert_eq!(a.error(), Some(ErrorCode::None));
    }

    #[test]
    fn answers_past_the_budget_are_flagged_and_counted() {
        let mut worker = SessionWorker::new(&spec(false)).unwrap();
        // Stamped as received in the future, the answer's elapsed time is 0 (no clock race with
        // a slow debug solve); received 2 ms ago, it is over the 1 ms budget.
        let future = || Instant::now() + Duration::from_secs(3600);
        let on_time = worker.answer(&update(1, 1), future());
        assert_eq!((on_time.deadline_missed, on_time.solve_time_ns), (0, 0));
        worker.record(&on_time);
        // Received 2 ms ago: over the 1 ms budget whatever the solve takes.
        let late = worker.answer(&update(2, 2), Instant::now() - Duration::from_millis(2));
        assert_eq!(late.deadline_missed, 1);
        assert!(late.solve_time_ns >= 2_000_000);
        worker.record(&late);
        assert_eq!(worker.answers(), (2, 1));
        // A larger budget from a reconfiguration takes effect at once.
        assert_eq!(configure(&mut worker, 10_000.0, 0.3), Flow::Continue);
        let a = worker.answer(&update(3, 3), Instant::now() - Duration::from_millis(2));
        assert_eq!(a.deadline_missed, u8::from(a.solve_time_ns > 10_000_000));
        let t = worker.telemetry();
        assert_eq!((t.answers, t.deadline_misses), (2, 1));
        assert_eq!(t.status_counts.iter().sum::<u64>(), 2);
        assert!(t.latency_max_ns >= 2_000_000);
    }

    #[test]
    fn a_refused_change_is_an_error_and_still_acknowledged() {
        let mut worker = SessionWorker::new(&spec(false)).unwrap();
        let (applied, done) = mpsc::sync_channel(1);
        let mut tasks = Robot::builtin_ur5().tasks;
        tasks.weights[TaskKind::Jerk] = -1.0;
        let result = worker.apply(Command::Configure {
            tasks: Box::new(tasks),
            solver: SolverSettings::default(),
            budget_us: 1000.0,
            applied,
        });
        assert!(matches!(result, Err(SessionError::Settings(e)) if e.key == "tasks.weights.jerk"));
        done.try_recv().expect("acknowledged all the same");
        assert_eq!(worker.apply(Command::Close).unwrap(), Flow::Close);
    }

    #[test]
    fn telemetry_breaks_the_loss_down_by_task() {
        let mut worker = SessionWorker::new(&spec(false)).unwrap();
        worker.answer(&update(1, 1), Instant::now());
        let t = worker.telemetry();
        // A position goal and the smoothness tasks ran; no look-at target was given.
        assert!(t.task_losses[TaskKind::Position.index()] < 0.0);
        assert!(t.task_losses[TaskKind::Velocity.index()] < 0.0);
        assert_eq!(t.task_losses[TaskKind::LookAt.index()], 0.0);
        assert_eq!(t.task_losses[TaskKind::Joint.index()], 0.0);
    }

    #[test]
    fn echo_answers_without_moving() {
        let mut worker = SessionWorker::new(&spec(true)).unwrap();
        let q0 = worker.joints().to_vec();
        let a = worker.answer(&update(1, 1), Instant::now());
        assert_eq!(a.status(), Some(wire::Status::Converged));
        assert_eq!(a.joints(), &q0[..]);
    }

    #[test]
    fn hybrid_blocks_after_twice_the_longest_gap() {
        let mut pacing = Pacing::new(0.0);
        let t0 = Instant::now() - Duration::from_millis(50);
        pacing.arrived(t0);
        pacing.arrived(t0 + Duration::from_millis(40));
        // A burst does not shorten it.
        pacing.arrived(t0 + Duration::from_millis(40) + Duration::from_micros(10));
        pacing.arrived(t0 + Duration::from_millis(40) + Duration::from_micros(20));
        assert!(
            pacing.period > Duration::from_millis(38),
            "{:?}",
            pacing.period
        );
        pacing.answered();
        // Period 40 ms: the window is capped at 10 ms, not yet passed.
        assert!(!pacing.block(WaitStrategy::Hybrid, true));
        assert!(!pacing.block(WaitStrategy::Spin, true));
        assert!(pacing.block(WaitStrategy::Block, false));
        pacing.idle_since = Instant::now() - Duration::from_millis(11);
        assert!(pacing.block(WaitStrategy::Hybrid, true));
        assert!(
            !pacing.block(WaitStrategy::Hybrid, false),
            "only at a checkpoint"
        );
    }

    #[test]
    fn a_session_is_orphaned_only_after_its_clients_left() {
        let mut presence = Presence::new();
        presence.last_check = Instant::now() - Duration::from_secs(1);
        assert!(!presence.orphaned(|| 1));
        presence.last_check = Instant::now() - Duration::from_secs(1);
        assert!(!presence.orphaned(|| 0), "just left");
        presence.clientless_since = Some(Instant::now() - ORPHAN_AFTER);
        presence.last_check = Instant::now() - Duration::from_secs(1);
        assert!(presence.orphaned(|| 0));
        let mut never = Presence::new();
        never.clientless_since = Some(Instant::now() - ORPHAN_AFTER * 3 / 2);
        never.last_check = Instant::now() - Duration::from_secs(1);
        assert!(
            !never.orphaned(|| 0),
            "a client that never came gets twice as long"
        );
    }
}
